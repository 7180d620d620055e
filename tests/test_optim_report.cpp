// optim/report: the answer a person reads at the end of jumpsim optimize (answer_lines).
#include "optim/report.hpp"

#include <gtest/gtest.h>

namespace jumpsim::optim {
namespace {

using nlohmann::json;
using Lines = std::vector<std::string>;

TEST(OptimReport, EachRootWithItsKind) {
  const json r = {{"mode", "zero_crossing"}, {"name", "stiffness"}, {"output", "omega_final"}, {"bounds", {300, 3000}},
                  {"roots", json::array({{{"value", 1566.2501}, {"kind", "crossing"}, {"output", 1.5e-9}},
                                         {{"value", 2400}, {"kind", "discontinuity"}, {"output", nullptr}}})}};
  EXPECT_EQ(answer_lines(r), (Lines{"root 0: stiffness = 1566.25 (crossing), omega_final = 1.5e-09",
                                    "root 1: stiffness = 2400 (discontinuity), omega_final = nan"}));
}

TEST(OptimReport, NoRootSaysWhereItLookedAndWhy) {
  const json r = {{"mode", "zero_crossing"}, {"name", "k"}, {"output", "omega_final"}, {"bounds", {300, 3000}},
                  {"roots", json::array()}, {"message", "no zero crossing; 3 of 8 scanned points failed"}};
  EXPECT_EQ(answer_lines(r), (Lines{"no root of omega_final in k = 300 .. 3000; no zero crossing; 3 of 8 scanned points failed"}));
}

TEST(OptimReport, ATraceGivesTheRootsOfEachValue) {
  const json r = {{"mode", "zero_crossing"}, {"name", "k"}, {"output", "omega_final"}, {"bounds", {300, 3000}},
                  {"trace", {{"name", "x"}}},
                  {"curve", json::array({{{"x", 0.03}, {"roots", json::array({{{"value", 1500}, {"kind", "crossing"}, {"output", 0}}})}},
                                         {{"x", 0.02}, {"roots", json::array()}}})}};
  EXPECT_EQ(answer_lines(r), (Lines{"x = 0.03: root 0: k = 1500 (crossing), omega_final = 0", "x = 0.02: no root of omega_final in k = 300 .. 3000"}));
}

TEST(OptimReport, TheBestPointWithItsObjectiveAndConstraints) {
  const json r = {{"mode", "maximize"},
                  {"objective", "jump_distance"},
                  {"best",
                   {{"feasible", true},
                    {"parameters", {{"k", 1520.5}, {"x", 0.031}}},
                    {"jump_distance", 1.4885},
                    {"constraints", json::array({{{"constraint", "omega_final <= 0.05"}, {"value", 0.0499}, {"satisfied", true}},
                                                 {{"constraint", "omega_final >= -0.05"}, {"value", 0.0499}, {"satisfied", true}}})}}}};
  EXPECT_EQ(answer_lines(r), (Lines{"best: jump_distance = 1.4885 at k = 1520.5, x = 0.031", "  omega_final <= 0.05: 0.0499 (met)",
                                    "  omega_final >= -0.05: 0.0499 (met)"}));
  json infeasible = r;
  infeasible["best"]["feasible"] = false;
  infeasible["best"]["constraints"][0]["satisfied"] = false;
  EXPECT_EQ(answer_lines(infeasible)[0], "best (infeasible): jump_distance = 1.4885 at k = 1520.5, x = 0.031");
  EXPECT_EQ(answer_lines(infeasible)[1], "  omega_final <= 0.05: 0.0499 (violated)");
  EXPECT_EQ(answer_lines({{"mode", "minimize"}, {"best", nullptr}, {"message", "every evaluation failed"}}),
            (Lines{"no best point: every evaluation failed"}));
}

TEST(OptimReport, TheFitAndItsWorstResiduals) {
  auto row = [](const char* c, double value, double target, double residual, double square) {
    return json{{"case", c}, {"output", "omega_final"}, {"side", "value"}, {"value", value}, {"target", target},
                {"residual", residual}, {"weighted_square", square}, {"status", "ok"}};
  };
  const json r = {{"mode", "calibrate"},
                  {"fitted", {{"k", 1393.3}, {"drive", 0.021}}},
                  {"objective", 0.66},
                  {"residuals", json::array({row("a", 1, 1, 0, 0), row("b", 2, 1, 1, 4), row("c", 1.5, 1, 0.5, 0.25)})}};
  EXPECT_EQ(answer_lines(r, 2), (Lines{"fitted: objective 0.66 (sum of weighted squares)", "  drive = 0.021", "  k = 1393.3",
                                       "worst residuals:",
                                       "  b omega_final = 2, target value 1, residual 1, weighted square 4, ok",
                                       "  c omega_final = 1.5, target value 1, residual 0.5, weighted square 0.25, ok"}));
  EXPECT_EQ(answer_lines({{"mode", "calibrate"}, {"fitted", nullptr}, {"message", "nothing"}}), (Lines{"nothing fitted: nothing"}));
}

}  // namespace
}  // namespace jumpsim::optim
