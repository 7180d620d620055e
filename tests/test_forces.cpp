// The EPJ spring's geometry (core/forces.cpp): where its end C sits against its module's outline.
#include "support.hpp"

#include "core/forces.hpp"
#include "core/load.hpp"

#include <gtest/gtest.h>

namespace jumpsim {
namespace {

using nlohmann::json;

// The prototype with its module's outline replaced by the square [x0, x1] x [y0, y1], given
// relative to C (module frame).
Model with_module_square(double x0, double x1, double y0, double y1) {
  json doc = test::prototype_document();
  const Model m = load_model(doc, "prototype.json");
  const Vec2 c = epj_point_c(m) + m.bodies[m.epj.module].com;
  json& outline = doc["bodies"][static_cast<std::size_t>(m.epj.module)]["outline"];
  outline = json::array({{c.x() + x0, c.y() + y0}, {c.x() + x1, c.y() + y0}, {c.x() + x1, c.y() + y1}, {c.x() + x0, c.y() + y1}});
  return load_model(doc, "prototype.json");
}

TEST(Forces, SpringEndInsideItsModuleNeedsNoArm) {
  EXPECT_EQ(epj_c_outside_module(with_module_square(-0.001, 0.001, -0.002, 0.002)), 0.0);
}

TEST(Forces, SpringEndOutsideItsModuleIsTheDistanceToTheOutline) {
  // C 5 mm left of the square's left edge, level with it: the arm is 5 mm.
  EXPECT_NEAR(epj_c_outside_module(with_module_square(0.005, 0.015, -0.004, 0.004)), 0.005, 1e-15);
  // C beyond a corner: the distance to the corner, 3-4-5.
  EXPECT_NEAR(epj_c_outside_module(with_module_square(0.003, 0.010, 0.004, 0.010)), 0.005, 1e-15);
}

}  // namespace
}  // namespace jumpsim
