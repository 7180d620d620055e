// Workspace::bind (core/workspace): a workspace rebound from model to model, as a sweep's
// thread does, gives the same bits as a fresh workspace for every model, whether it keeps its
// CVODE memory (same structure) or has to make a new one (other coordinates, guards or method).
#include "support.hpp"

#include "core/simulate.hpp"

#include <gtest/gtest.h>

namespace jumpsim {
namespace {

using nlohmann::json;
using test::model_from;
using test::prototype_document;
using test::with;

void expect_same_bits(const Result& a, const Result& b, const std::string& what) {
  EXPECT_EQ(a.status, b.status) << what;
  EXPECT_EQ(a.steps, b.steps) << what;
  EXPECT_EQ(a.rhs_evaluations, b.rhs_evaluations) << what;
  // Bitwise: the same operations in the same order, or NaN in both.
  auto same = [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); };
  EXPECT_TRUE(same(a.omega_final, b.omega_final)) << what << ": " << a.omega_final << " vs " << b.omega_final;
  EXPECT_TRUE(same(a.jump_height, b.jump_height)) << what;
  EXPECT_TRUE(same(a.jump_distance, b.jump_distance)) << what;
  EXPECT_TRUE(same(a.landing_pitch, b.landing_pitch)) << what;
  EXPECT_TRUE(same(a.energy_drift, b.energy_drift)) << what;
  ASSERT_EQ(a.events.size(), b.events.size()) << what;
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].name, b.events[i].name) << what;
    EXPECT_EQ(a.events[i].t, b.events[i].t) << what;
  }
}

TEST(Workspace, ReboundToOtherModelsGivesTheBitsOfAFreshOne) {
  const json doc = prototype_document();
  struct Case {
    std::string name;
    json document;
  };
  const std::vector<Case> cases = {
      {"prototype", doc},
      {"softer spring", with(doc, "/epj/stiffness", 800.0)},
      {"rigid", with(doc, "/epj/enabled", false)},
      {"fewer outline vertices (other guards)", with(doc, "/bodies/0/outline", json::parse("[[0,0],[0.1,0],[0.1,0.03]]"))},
      {"bdf (other method)", with(doc, "/solver/method", "bdf")},
      {"prototype again", with(doc, "/epj/stiffness", 1566.0)},
  };
  std::vector<Model> models;
  for (const Case& c : cases) models.push_back(model_from(c.document));

  Workspace rebound(models.front());
  for (int pass = 0; pass < 2; ++pass)  // the second pass starts from the last model's workspace
    for (std::size_t i = 0; i < models.size(); ++i) {
      rebound.bind(models[i]);
      const Result reused = simulate(models[i], rebound);
      Workspace fresh_ws(models[i]);
      const Result fresh = simulate(models[i], fresh_ws);
      ASSERT_EQ(fresh.status, Status::ok) << cases[i].name;
      expect_same_bits(reused, fresh, cases[i].name + ", pass " + std::to_string(pass));
    }
}

TEST(Workspace, SimulatingAModelItWasNotBoundToIsABug) {
  const Model a = model_from(prototype_document());
  const Model b = model_from(with(prototype_document(), "/epj/stiffness", 900.0));
  Workspace ws(a);
  EXPECT_THROW(simulate(b, ws), std::logic_error);
  ws.bind(b);
  EXPECT_NO_THROW(simulate(b, ws));
}

}  // namespace
}  // namespace jumpsim
