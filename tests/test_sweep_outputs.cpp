// The outputs a study can ask for (sweep/outputs.cpp): the derived EPJ timings are the
// differences and ratios of the result's event times, and undefined (NaN) without their events.
#include "sweep/outputs.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace jumpsim {
namespace {

double get(const char* name, const Result& r) {
  const sweep::OutputField* f = sweep::find_output(name);
  if (!f) throw std::runtime_error(std::string("unknown output ") + name);
  return f->get(r);
}

Result timed_jump() {
  Result r;
  r.t_release = 0.001;
  r.t_takeoff = 0.010;
  r.t_epj_max_opening = 0.025;
  r.t_relock = 0.040;
  return r;
}

TEST(SweepOutputs, EpjTimingsAreMeasuredFromTakeOff) {
  const Result r = timed_jump();
  EXPECT_DOUBLE_EQ(get("epj_air_time", r), 0.030);
  EXPECT_DOUBLE_EQ(get("epj_widest_after_takeoff", r), 0.015);
  EXPECT_DOUBLE_EQ(get("epj_release_fraction", r), 0.1);
}

TEST(SweepOutputs, EpjTimingsWithoutTheirEventsAreUndefined) {
  Result never_released = timed_jump();
  never_released.t_release = kNaN;
  EXPECT_TRUE(std::isnan(get("epj_release_fraction", never_released)));
  Result never_relocked = timed_jump();
  never_relocked.t_relock = kNaN;
  EXPECT_TRUE(std::isnan(get("epj_air_time", never_relocked)));
  Result never_opened = timed_jump();
  never_opened.t_epj_max_opening = kNaN;
  EXPECT_TRUE(std::isnan(get("epj_widest_after_takeoff", never_opened)));
}

TEST(SweepOutputs, EveryNameIsFoundAndUnknownNamesAreNot) {
  for (const sweep::OutputField& f : sweep::output_fields()) EXPECT_EQ(sweep::find_output(f.name), &f) << f.name;
  EXPECT_EQ(sweep::find_output("epj_release_fractoin"), nullptr);
}

}  // namespace
}  // namespace jumpsim
