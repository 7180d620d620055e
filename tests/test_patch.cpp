// Patching a sweep's values into a loaded model (core/patch.hpp): a patched model is the
// model load_model gives for the document with the same values, field for field and jump for
// jump, and a value the loader would refuse is refused, so that the caller loads the document
// and reports it as before.
#include "core/patch.hpp"

#include "core/load.hpp"
#include "core/simulate.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace jumpsim {
namespace {

using nlohmann::json;
using test::model_from;
using test::prototype_document;
using test::with;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void expect_same_model(const Model& a, const Model& b) {
  EXPECT_EQ(a.gravity, b.gravity);
  EXPECT_EQ(a.foot.mu, b.foot.mu);
  ASSERT_EQ(a.bodies.size(), b.bodies.size());
  for (std::size_t i = 0; i < a.bodies.size(); ++i) {
    EXPECT_EQ(a.bodies[i].mass, b.bodies[i].mass) << a.bodies[i].name;
    EXPECT_EQ(a.bodies[i].inertia, b.bodies[i].inertia) << a.bodies[i].name;
  }
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    EXPECT_EQ(a.joints[i].parent_point, b.joints[i].parent_point) << a.joints[i].name;
    EXPECT_EQ(a.joints[i].child_point, b.joints[i].child_point) << a.joints[i].name;
    EXPECT_EQ(a.joints[i].initial_angle, b.joints[i].initial_angle) << a.joints[i].name;
    EXPECT_EQ(a.joints[i].angle_guess, b.joints[i].angle_guess) << a.joints[i].name;
  }
  EXPECT_EQ(a.epj.enabled, b.epj.enabled);
  EXPECT_EQ(a.epj.joint_x, b.epj.joint_x);
  EXPECT_EQ(a.epj.joint_y, b.epj.joint_y);
  for (const auto* s : {&a.epj_spring, &b.epj_spring}) EXPECT_EQ(s->name, "epj_spring");
  EXPECT_EQ(a.epj_spring.point_a, b.epj_spring.point_a);
  EXPECT_EQ(a.epj_spring.point_b, b.epj_spring.point_b);
  EXPECT_EQ(a.epj_spring.stiffness, b.epj_spring.stiffness);
  EXPECT_EQ(a.epj_spring.natural_length, b.epj_spring.natural_length);
  EXPECT_EQ(a.epj_spring.damping, b.epj_spring.damping);
  EXPECT_EQ(a.epj.stiffness, b.epj.stiffness);
  EXPECT_EQ(a.epj.natural_length, b.epj.natural_length);
  EXPECT_EQ(a.epj.damping, b.epj.damping);
  ASSERT_EQ(a.torsion_springs.size(), b.torsion_springs.size());
  for (std::size_t i = 0; i < a.torsion_springs.size(); ++i) {
    EXPECT_EQ(a.torsion_springs[i].stiffness, b.torsion_springs[i].stiffness);
    EXPECT_EQ(a.torsion_springs[i].rest_angle, b.torsion_springs[i].rest_angle);
    EXPECT_EQ(a.torsion_springs[i].preload, b.torsion_springs[i].preload);
    EXPECT_EQ(a.torsion_springs[i].damping, b.torsion_springs[i].damping);
  }
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (std::size_t i = 0; i < a.contacts.size(); ++i) EXPECT_EQ(a.contacts[i].local, b.contacts[i].local);
  EXPECT_EQ(a.initial_contacts, b.initial_contacts);
  ASSERT_EQ(a.initial_q.size(), b.initial_q.size());
  for (Eigen::Index i = 0; i < a.initial_q.size(); ++i) EXPECT_EQ(a.initial_q[i], b.initial_q[i]) << "initial_q[" << i << "]";
  // The jump itself, bit for bit.
  const Result ra = simulate(a), rb = simulate(b);
  EXPECT_EQ(ra.status, rb.status);
  EXPECT_EQ(ra.steps, rb.steps);
  EXPECT_EQ(ra.rhs_evaluations, rb.rhs_evaluations);
  EXPECT_EQ(ra.events.size(), rb.events.size());
  if (std::isfinite(ra.omega_final) || std::isfinite(rb.omega_final)) {
    EXPECT_EQ(ra.omega_final, rb.omega_final);
  }
  EXPECT_EQ(ra.jump_distance, rb.jump_distance);
  EXPECT_EQ(ra.t_takeoff, rb.t_takeoff);
}

struct PatchCase {
  const char* name;
  std::vector<PatchTarget> targets;
  std::vector<json> values;  // as a study's point would set them in the document
};

std::vector<double> numbers_of(const std::vector<json>& values) {
  std::vector<double> out;
  for (const json& v : values) out.push_back(v.is_boolean() ? double(v.get<bool>()) : v.get<double>());
  return out;
}

json document_with(const std::vector<PatchTarget>& targets, const std::vector<json>& values) {
  json doc = prototype_document();
  for (std::size_t i = 0; i < targets.size(); ++i) doc[json::json_pointer(targets[i].pointer)] = values[i];
  return doc;
}

// The prototype patched with the case's values.
class PatchedModel : public ::testing::TestWithParam<PatchCase> {
 protected:
  void SetUp() override {
    const PatchCase& c = GetParam();
    ASSERT_TRUE(patch.patchable()) << patch.unpatchable();
    ASSERT_TRUE(patch.apply(patched, numbers_of(c.values).data()));
  }
  const Model base = model_from(prototype_document());
  const ModelPatch patch{base, GetParam().targets};
  Model patched = base;
};

TEST_P(PatchedModel, IsTheModelTheLoaderGivesForTheSameValues) {
  expect_same_model(patched, model_from(document_with(GetParam().targets, GetParam().values)));
}

// A model patched point after point, through a refused point, is each point's own model:
// nothing of one point's values stays behind in the next.
TEST_P(PatchedModel, CarriesNothingFromOnePointToTheNext) {
  const PatchCase& c = GetParam();
  if (!c.targets[0].boolean) {  // NaN: refused at the first value, the others still the last point's
    const std::vector<double> refused(c.targets.size(), kNaN);
    EXPECT_FALSE(patch.apply(patched, refused.data()));
  }
  // The base model's values (a preload or damping the document leaves out is 0).
  std::vector<json> base_values;
  const json doc = prototype_document();
  for (const PatchTarget& t : c.targets) base_values.push_back(doc.value(json::json_pointer(t.pointer), json(0.0)));
  ASSERT_TRUE(patch.apply(patched, numbers_of(base_values).data()));
  expect_same_model(patched, base);
}

INSTANTIATE_TEST_SUITE_P(
    Patch, PatchedModel,
    ::testing::Values(
        PatchCase{"epj_stiffness", {{"/epj/stiffness"}}, {1566.0}},
        PatchCase{"epj_spring", {{"/epj/natural_length"}, {"/epj/damping"}}, {0.04, 0.01}},
        PatchCase{"epj_disabled", {{"/epj/enabled", true}}, {false}},
        PatchCase{"epj_joint_xyk", {{"/epj/joint_x"}, {"/epj/joint_y"}, {"/epj/stiffness"}}, {0.034, 0.006, 2000.0}},
        PatchCase{"torsion_spring",
                  {{"/torsion_springs/0/stiffness"}, {"/torsion_springs/0/rest_angle"}, {"/torsion_springs/0/preload"},
                   {"/torsion_springs/0/damping"}},
                  {0.42, -1.0, 0.001, 1e-5}},
        PatchCase{"bodies", {{"/bodies/0/mass"}, {"/bodies/1/inertia"}}, {0.03, 2e-6}},
        PatchCase{"gravity_friction", {{"/gravity"}, {"/ground/mu"}}, {9.0, 0.9}},
        PatchCase{"knee_angle", {{"/joints/1/angle"}}, {2.2}}),
    [](const ::testing::TestParamInfo<PatchCase>& info) { return std::string(info.param.name); });

// Each refused value is one the loader refuses too (so the caller's load reports it).
TEST(ModelPatch, RefusesWhatTheLoaderRefuses) {
  const Model base = model_from(prototype_document());
  const struct {
    const char* pointer;
    double value;
  } refused[] = {{"/epj/stiffness", -1.0},       {"/epj/stiffness", 0.0},     {"/epj/natural_length", kNaN},
                 {"/epj/damping", -1e-3},         {"/epj/joint_x", kNaN},      {"/bodies/2/mass", 0.0},
                 {"/bodies/0/inertia", -1.0},     {"/gravity", -9.81},         {"/ground/mu", 0.0},
                 {"/torsion_springs/0/stiffness", 0.0}, {"/torsion_springs/0/damping", -1.0},
                 {"/joints/1/angle", std::numeric_limits<double>::infinity()}};
  for (const auto& r : refused) {
    const ModelPatch patch(base, {{r.pointer}});
    ASSERT_TRUE(patch.patchable()) << r.pointer;
    Model m = base;
    EXPECT_FALSE(patch.apply(m, &r.value)) << r.pointer << " = " << r.value;
    if (std::isfinite(r.value)) {  // JSON holds no NaN or infinity: the loader sees these only from a library caller
      EXPECT_THROW(model_from(with(prototype_document(), r.pointer, r.value)), InputError) << r.pointer << " = " << r.value;
    }
  }
}

// A grid's points in the order a thread takes them: the pin kept while the stiffness changes
// (the pose not derived again), moved, and half set by a refused point. Each is the model
// the loader gives for its values.
TEST(ModelPatch, DerivesThePoseAgainOnlyWhenThePinMoves) {
  const Model base = model_from(prototype_document());
  const std::vector<PatchTarget> targets = {{"/epj/joint_x"}, {"/epj/joint_y"}, {"/epj/stiffness"}};
  const ModelPatch patch(base, targets);
  ASSERT_TRUE(patch.patchable());
  Model m = base;
  const auto expect_point = [&](double x, double y, double k) {
    SCOPED_TRACE(::testing::Message() << "x " << x << " y " << y << " k " << k);
    const double values[] = {x, y, k};
    ASSERT_TRUE(patch.apply(m, values));
    expect_same_model(m, model_from(document_with(targets, {x, y, k})));
  };
  expect_point(0.034, 0.006, 1500.0);
  expect_point(0.034, 0.006, 2500.0);  // the pin where it was
  expect_point(0.040, 0.006, 2500.0);  // moved
  const double half_set[] = {0.046, kNaN, 2500.0};  // x set, then y refused
  EXPECT_FALSE(patch.apply(m, half_set));
  expect_point(0.046, 0.006, 2500.0);  // x as the refused point left it: the pose still derived
}

// A joint position or angle whose pose does not assemble: the loader refuses it, so the patch does.
TEST(ModelPatch, RefusesAPoseThatDoesNotAssemble) {
  const Model base = model_from(prototype_document());
  const ModelPatch patch(base, {{"/joints/1/angle"}});
  const double folded = 0.2;  // the knee shut: the foot's tibia through the ground
  EXPECT_THROW(model_from(with(prototype_document(), "/joints/1/angle", folded)), InputError);
  Model m = base;
  EXPECT_FALSE(patch.apply(m, &folded));
}

// The loader merges a contact with the points a joint pins to it, so a pin moved onto a
// contact may change the contacts: the patch leaves that to the loader.
TEST(ModelPatch, LeavesAnEpjPinOnAContactToTheLoader) {
  const Model base = model_from(prototype_document());
  const ModelPatch patch(base, {{"/epj/joint_x"}, {"/epj/joint_y"}});
  ASSERT_TRUE(patch.patchable());
  Model m = base;
  const double nose[] = {0.1, 0.0};  // the body's front lower corner, the initial contact
  EXPECT_FALSE(patch.apply(m, nose));
  const json on_nose = with(with(prototype_document(), "/epj/joint_x", 0.1), "/epj/joint_y", 0.0);
  const Model pinned = model_from(with(on_nose, "/epj/joint_x", 0.1));
  EXPECT_FALSE(ModelPatch(pinned, {{"/epj/joint_x"}}).patchable()) << "a base whose pin is on a contact";
}

TEST(ModelPatch, SetsOnlyTheValuesItKnowsAndOfTheirType) {
  const Model base = model_from(prototype_document());
  for (const char* pointer : {"/epj/phi0", "/bodies/0/com/0", "/solver/rtol", "/epj/release/angle", "/stops/0/min",
                              "/couplings/0/offset", "/bodies/9/mass", "/torsion_springs/01/stiffness",
                              "/joints/0/angle", "/bodies/body/mass", "/epj", ""}) {
    const ModelPatch patch(base, {{"/epj/stiffness"}, {pointer}});
    EXPECT_FALSE(patch.patchable()) << pointer;
    EXPECT_EQ(patch.unpatchable(), pointer);
  }
  EXPECT_FALSE(ModelPatch(base, {{"/epj/enabled", false}}).patchable()) << "a number for a boolean";
  EXPECT_FALSE(ModelPatch(base, {{"/epj/stiffness", true}}).patchable()) << "a boolean for a number";
  EXPECT_TRUE(ModelPatch(base, {}).patchable());
}

}  // namespace
}  // namespace jumpsim
