// Loading a model (core/load.hpp): every user error is a jumpsim::InputError that names the
// file and the JSON pointer of the offending value and says what is wrong. The cases start
// from configs/prototype.json and rely only on its structure, never on its numbers.
#include "core/load.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace jumpsim {
namespace {

using test::TempFile;
using test::prototype_text_with_literal;
using test::with;
using test::without;
using nlohmann::json;
using test::model_from;
using test::prototype_document;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const std::string kFile = "model_under_test.json";

int joint_named(const json& doc, const std::string& name) {
  for (std::size_t i = 0; i < doc.at("joints").size(); ++i)
    if (doc["joints"][i].at("name") == name) return static_cast<int>(i);
  ADD_FAILURE() << "the prototype has no joint '" << name << "'";
  return 0;
}

// Runs f, which must throw an InputError for `file` at `pointer` whose detail mentions `words`.
template <class F>
::testing::AssertionResult throws_input_error(F&& f, const std::string& file, const std::string& pointer,
                                              const std::string& words) {
  try {
    f();
  } catch (const InputError& e) {
    if (e.file() != file) return ::testing::AssertionFailure() << "file() is '" << e.file() << "', expected '" << file << "'";
    if (e.pointer() != pointer)
      return ::testing::AssertionFailure() << "pointer() is '" << e.pointer() << "', expected '" << pointer << "' (" << e.what() << ")";
    if (e.detail().find(words) == std::string::npos)
      return ::testing::AssertionFailure() << "detail '" << e.detail() << "' does not say '" << words << "'";
    const std::string what = e.what();
    if (what.find(file) == std::string::npos || what.find(pointer) == std::string::npos || what.find(words) == std::string::npos)
      return ::testing::AssertionFailure() << "what() '" << what << "' lacks the file, the pointer or the reason";
    if (what.find('\n') != std::string::npos) return ::testing::AssertionFailure() << "what() has a line break: " << what;
    return ::testing::AssertionSuccess();
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw a non-InputError: " << e.what();
  } catch (...) {
    return ::testing::AssertionFailure() << "threw something that is not a std::exception";
  }
  return ::testing::AssertionFailure() << "did not throw (expected " << pointer << ": " << words << ")";
}

::testing::AssertionResult rejects(const json& doc, const std::string& pointer, const std::string& words) {
  return throws_input_error([&] { model_from(doc, kFile); }, kFile, pointer, words);
}

// --- The reference model loads. ---------------------------------------------------------

TEST(Load, PrototypeLoadsAndAssembles) {
  const json doc = prototype_document();
  const Model m = model_from(doc, kFile);
  EXPECT_EQ(m.source, kFile);
  ASSERT_EQ(m.bodies.size(), doc["bodies"].size());
  for (std::size_t b = 0; b < m.bodies.size(); ++b) EXPECT_EQ(m.bodies[b].name, doc["bodies"][b]["name"]);
  EXPECT_TRUE(m.has_epj());
  EXPECT_EQ(m.initial_q.size(), m.dof_coordinates());
  EXPECT_TRUE(m.initial_q.allFinite());
}

TEST(Load, PrototypeFileLoads) {
  const std::string path = test::source_path("configs/prototype.json");
  const Model m = load_model_file(path);
  EXPECT_EQ(m.source, path);
  EXPECT_TRUE(m.epj.enabled);
}

// --- Messages name an element by its name. ---------------------------------------------

// Whatever the loader reports inside a named element of an array is written by that name, as
// a pointer may be given; an element whose name is not its own alone keeps its index.
TEST(Load, MessagesNameElementsByName) {
  const json doc = prototype_document();
  EXPECT_TRUE(rejects(with(doc, "/bodies/1/mass", -1), "/bodies/rear_frame/mass", "must be positive"));
  EXPECT_TRUE(rejects(with(doc, "/joints/0/parent", "thorax"), "/joints/hip/parent", "no body named 'thorax'"));
  EXPECT_TRUE(rejects(with(doc, "/couplings/0/driver", "ankle"), "/couplings/six_bar/driver", "no joint named"));
  EXPECT_TRUE(rejects(with(doc, "/torsion_springs/0/stiffness", 0), "/torsion_springs/drive/stiffness", "must be positive"));
  EXPECT_TRUE(rejects(with(doc, "/stops/0/lock", 1), "/stops/leg_extension/lock", "expected a boolean"));
  EXPECT_TRUE(rejects(with(doc, "/bodies/0/outline/0", "nowhere"), "/bodies/body/outline/0", "no point named 'nowhere'"));
  json springs = with(doc, "/springs", json::array({{{"name", "tendon"}, {"a", "body.nose"}, {"b", "tibia.foot"}, {"stiffness", -1}}}));
  EXPECT_TRUE(rejects(springs, "/springs/tendon/stiffness", "must be positive"));
  // Not by name: a name two bodies share, one that reads as an index, one that is not a string.
  EXPECT_TRUE(rejects(with(doc, "/bodies/1/name", "body"), "/bodies/1/name", "duplicate body name"));
  EXPECT_TRUE(rejects(with(with(doc, "/joints/0/name", "7"), "/joints/0/parent", "thorax"), "/joints/0/parent", "no body named"));
  EXPECT_TRUE(rejects(with(doc, "/bodies/0/name", 5), "/bodies/0/name", "expected a string"));
}

// --- Unknown keys, at every level. ------------------------------------------------------

class UnknownKey : public ::testing::TestWithParam<const char*> {};

TEST_P(UnknownKey, IsRejectedWhereItIs) {
  const std::string pointer = GetParam();
  EXPECT_TRUE(rejects(with(prototype_document(), pointer, 1.0), pointer, "unknown key"));
}

INSTANTIATE_TEST_SUITE_P(Load, UnknownKey,
                         ::testing::Values("/bogus", "/epj/stiffnes", "/epj/release/angel", "/bodies/body/mas",
                                           "/bodies/tibia/colour", "/joints/hip/axis", "/couplings/six_bar/gain",
                                           "/torsion_springs/drive/preload_x", "/stops/leg_extension/locked", "/ground/friction",
                                           "/solver/rtoll", "/outputs/bdy"));

TEST(Load, KeyWithSlashIsEscapedInThePointer) {
  EXPECT_TRUE(rejects(with(prototype_document(), "/epj/a~1b", 1.0), "/epj/a~1b", "unknown key"));
}

// Named points are a map from names to [x, y]: any name is a point, any other value is wrong.
TEST(Load, NamedPointMustBeTwoNumbers) {
  const json doc = prototype_document();
  EXPECT_TRUE(rejects(with(doc, "/bodies/body/points/nose", {{"x", 0.1}, {"y", 0.0}}), "/bodies/body/points/nose", "expected [x, y]"));
  EXPECT_TRUE(rejects(with(doc, "/bodies/body/points/extra", json::array({0.1, 0.0, 0.0})), "/bodies/body/points/extra", "expected [x, y]"));
  EXPECT_TRUE(rejects(with(doc, "/bodies/rear_frame/points", json::array({1, 2})), "/bodies/rear_frame/points", "expected an object"));
  EXPECT_NO_THROW(model_from(with(doc, "/bodies/body/points/extra", json::array({0.1, 0.0})), kFile));
}

// --- Wrong types. -----------------------------------------------------------------------

struct Case {
  const char* pointer;  // where the value goes
  json value;
  const char* words;                // what the message must say
  const char* reported = nullptr;   // the pointer reported, if not `pointer`
};
std::ostream& operator<<(std::ostream& o, const Case& c) { return o << c.pointer << " = " << c.value.dump(); }

class WrongType : public ::testing::TestWithParam<Case> {};

TEST_P(WrongType, IsRejected) {
  const Case& c = GetParam();
  EXPECT_TRUE(rejects(with(prototype_document(), c.pointer, c.value), c.reported ? c.reported : c.pointer, c.words));
}

INSTANTIATE_TEST_SUITE_P(
    Load, WrongType,
    ::testing::Values(Case{"/bodies/body/mass", "heavy", "expected a number"}, Case{"/bodies/body/inertia", nullptr, "expected a number"},
                      Case{"/gravity", json::array({9.81}), "expected a number"}, Case{"/bodies/0/name", 5, "expected a string"},
                      Case{"/name", false, "expected a string"}, Case{"/epj/enabled", "yes", "expected a boolean"},
                      Case{"/stops/leg_extension/lock", 1, "expected a boolean"}, Case{"/bodies", json::object(), "expected an array"},
                      Case{"/bodies/0", 5, "expected an object"}, Case{"/epj", json::array(), "expected an object"},
                      Case{"/epj/release", 3, "expected an object"}, Case{"/solver", "fast", "expected an object"},
                      Case{"/bodies/body/com", json::array({1.0}), "expected [x, y]"},
                      Case{"/bodies/body/com", json::array({"a", "b"}), "expected [x, y]"},
                      Case{"/bodies/rear_frame/outline/0", json::array({0.0, "a"}), "expected [x, y]"},
                      Case{"/bodies/rear_frame/outline/0", 5, "expected [x, y] (two numbers) or the name of a point"},
                      Case{"/joints/hip/parent_point", 3, "expected [x, y]"},
                      Case{"/ground/initial_contacts/0", 1, "expected \"body.point\""},
                      Case{"/ground/foot", "tibia", "expected \"body.point\""}));

// --- Missing required values. -----------------------------------------------------------

class MissingValue : public ::testing::TestWithParam<const char*> {};

TEST_P(MissingValue, IsRejected) {
  const std::string pointer = GetParam();
  EXPECT_TRUE(rejects(without(prototype_document(), pointer), pointer, "missing required value"));
}

INSTANTIATE_TEST_SUITE_P(Load, MissingValue,
                         ::testing::Values("/bodies", "/ground", "/ground/foot", "/bodies/0/name", "/bodies/body/mass",
                                           "/bodies/rear_frame/inertia", "/bodies/femur/com", "/epj/body", "/epj/stiffness",
                                           "/epj/phi0", "/epj/release", "/joints/hip/parent", "/joints/hip/child_point",
                                           "/couplings/six_bar/ratio", "/torsion_springs/drive/rest_angle"));

// --- Non-positive physical constants. ---------------------------------------------------

class NotPositive : public ::testing::TestWithParam<Case> {};

TEST_P(NotPositive, IsRejected) {
  const Case& c = GetParam();
  EXPECT_TRUE(rejects(with(prototype_document(), c.pointer, c.value), c.reported ? c.reported : c.pointer, c.words));
}

INSTANTIATE_TEST_SUITE_P(
    Load, NotPositive,
    ::testing::Values(Case{"/bodies/body/mass", 0, "must be positive"}, Case{"/bodies/femur/mass", -0.01, "must be positive"},
                      Case{"/bodies/body/inertia", 0.0, "must be positive"}, Case{"/bodies/tibia/inertia", -1e-6, "must be positive"},
                      Case{"/epj/stiffness", 0, "must be positive"}, Case{"/epj/stiffness", -1566, "must be positive"},
                      Case{"/torsion_springs/drive/stiffness", 0.0, "must be positive"},
                      Case{"/epj/natural_length", 0.0, "must be positive"}, Case{"/ground/mu", 0.0, "must be positive"},
                      Case{"/epj/damping", -1.0, "must not be negative"}, Case{"/gravity", -9.81, "must not be negative"},
                      Case{"/solver/rtol", 0.0, "must be positive"}, Case{"/outputs/trajectory_step", -0.001, "must be positive"},
                      Case{"/solver/nonlinear_convergence_coefficient", 0.0, "must be positive"},
                      // max_steps is cast to a long: it must be a whole number in range
                      Case{"/solver/max_steps", 0.5, "whole number"}, Case{"/solver/max_steps", 1e300, "whole number"}));

// --- NaN and infinity. ------------------------------------------------------------------

class NotFinite : public ::testing::TestWithParam<Case> {};

TEST_P(NotFinite, IsRejected) {  // as a library caller can hand them over
  const Case& c = GetParam();
  EXPECT_TRUE(rejects(with(prototype_document(), c.pointer, c.value), c.reported ? c.reported : c.pointer, c.words));
}

INSTANTIATE_TEST_SUITE_P(Load, NotFinite,
                         ::testing::Values(Case{"/epj/stiffness", kInf, "must be finite"}, Case{"/epj/stiffness", -kInf, "must be finite"},
                                           Case{"/bodies/body/mass", kNaN, "must be finite"}, Case{"/bodies/rear_frame/inertia", kInf, "must be finite"},
                                           Case{"/gravity", kNaN, "must be finite"}, Case{"/joints/knee/angle", kInf, "must be finite"},
                                           // a point is reported as the pair it belongs to
                                           Case{"/bodies/body/com/1", kNaN, "must be finite", "/bodies/body/com"},
                                           Case{"/bodies/rear_frame/outline/2/0", kInf, "must be finite", "/bodies/rear_frame/outline/2"}));

class LiteralInFile : public ::testing::TestWithParam<const char*> {};

// Named as every other message names elements (/bodies/0/mass is /bodies/body/mass), although
// the body's name comes after its mass in the file.
TEST_P(LiteralInFile, OverflowingNumberIsNotFinite) {
  const std::string pointer = GetParam();
  const std::string named = name_pointer(prototype_document(), pointer);
  const TempFile f(prototype_text_with_literal(pointer, "1e999"));
  EXPECT_TRUE(throws_input_error([&] { load_model_file(f.path); }, f.path, named, "must be finite"));
  const TempFile g(prototype_text_with_literal(pointer, "-1e999"));
  EXPECT_TRUE(throws_input_error([&] { load_model_file(g.path); }, g.path, named, "must be finite"));
}

// The pointer follows the parser through objects and arrays, before and after other arrays.
INSTANTIATE_TEST_SUITE_P(Load, LiteralInFile,
                         ::testing::Values("/epj/stiffness", "/gravity", "/bodies/0/mass", "/bodies/3/inertia",
                                           "/bodies/2/com/1", "/bodies/1/outline/3/0", "/bodies/0/points/nose/0",
                                           "/joints/1/parent_point", "/solver/rtol"));

TEST(Load, NanLiteralIsInvalidJsonAtItsValue) {
  const TempFile f(prototype_text_with_literal("/epj/stiffness", "NaN"));
  EXPECT_TRUE(throws_input_error([&] { load_model_file(f.path); }, f.path, "/epj/stiffness", "invalid JSON"));
  const TempFile g(prototype_text_with_literal("/bodies/1/mass", "Infinity"));
  EXPECT_TRUE(throws_input_error([&] { load_model_file(g.path); }, g.path, "/bodies/1/mass", "invalid JSON"));
}

TEST(Load, SyntaxErrorNamesTheFile) {
  const TempFile f(R"({ "bodies": [ { "name": "a", )");
  EXPECT_TRUE(throws_input_error([&] { load_model_file(f.path); }, f.path, "/bodies/0/name", "invalid JSON"));
  const TempFile empty("");
  EXPECT_TRUE(throws_input_error([&] { load_model_file(empty.path); }, empty.path, "", "invalid JSON"));
}

TEST(Load, CommentsAreAllowedSoThatAFileCanExplainItself) {
  const std::string text = "// a model that explains itself\n" +
                           prototype_text_with_literal("/epj/stiffness", "1500 /* N/m: the EPJ spring */");
  const TempFile f(text);
  const Model m = load_model_file(f.path);
  EXPECT_EQ(m.epj.stiffness, 1500.0);
  // A comment left open is a syntax error at its value, like any other.
  const TempFile g(prototype_text_with_literal("/epj/stiffness", "1500 /* never closed"));
  EXPECT_TRUE(throws_input_error([&] { load_model_file(g.path); }, g.path, "/epj/stiffness", "invalid JSON"));
}

TEST(Load, ADuplicateKeyIsAnErrorAtItsPointer) {
  // "mass": 0.1188, "mass": -5 would otherwise load as -5 without a word.
  std::string text = prototype_text_with_literal("/bodies/0/mass", "0.1188, \"mass\": -5");
  const TempFile f(text);
  EXPECT_TRUE(throws_input_error([&] { load_model_file(f.path); }, f.path, "/bodies/0/mass", "duplicate key 'mass'"));
  // The same key in two objects is no duplicate, and a study is read the same way.
  const TempFile g(R"({"a": {"k": 1}, "b": {"k": 2}, "c": [{"k": 1}, {"k": 2, "j": {"k": 3}}]})");
  EXPECT_NO_THROW(read_json_file(g.path));
  const TempFile h(R"({"c": [{"k": 1}, {"k": 2, "j": 3, "j": 4}]})");
  EXPECT_TRUE(throws_input_error([&] { read_json_file(h.path); }, h.path, "/c/1/j", "duplicate key 'j'"));
}

TEST(Load, AnOutlineOfTooManyVerticesIsRefusedAtOnce) {
  // 10^5 vertices (validation was quadratic in them: 11.6 s) are refused before any is read.
  json doc = test::prototype_document();
  json outline = json::array();
  for (int i = 0; i < 100000; ++i) outline.push_back({0.1 * std::cos(i * 2 * M_PI / 100000), 0.015 + 0.01 * std::sin(i * 2 * M_PI / 100000)});
  doc["bodies"][0]["outline"] = outline;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(throws_input_error([&] { load_model(doc, "big.json"); }, "big.json", "/bodies/body/outline", "has 100000 vertices; at most 1000"));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  // One vertex over the limit is refused too.
  doc["bodies"][0]["outline"] = json::array();
  for (int i = 0; i < 1000; ++i) doc["bodies"][0]["outline"].push_back({0.1 * i / 999.0, 0.03});
  doc["bodies"][0]["outline"].push_back({0.1, 0.0});
  EXPECT_TRUE(throws_input_error([&] { load_model(doc, "big.json"); }, "big.json", "/bodies/body/outline", "has 1001 vertices"));
}

TEST(Load, DocumentMustBeAnObject) {
  const TempFile f("[1, 2]");
  EXPECT_TRUE(throws_input_error([&] { load_model_file(f.path); }, f.path, "", "expected an object"));
}

TEST(Load, MissingFile) {
  const std::string path = "/nonexistent/jumpsim/model.json";
  EXPECT_TRUE(throws_input_error([&] { load_model_file(path); }, path, "", "cannot open file"));
  EXPECT_TRUE(throws_input_error([&] { read_json_file(path); }, path, "", "cannot open file"));
}

TEST(Load, DirectoryIsNotAModel) {
  const std::string dir = test::source_path("configs");
  EXPECT_TRUE(throws_input_error([&] { load_model_file(dir); }, dir, "", "cannot read file"));
}

// --- Poses that cannot be assembled. ----------------------------------------------------

TEST(Load, PoseWithoutTheKneeAngleCannotBeAssembled) {
  const json doc = prototype_document();
  const std::string knee = "/joints/" + std::to_string(joint_named(doc, "knee")) + "/angle";
  EXPECT_TRUE(rejects(without(doc, knee), "/joints", "cannot be assembled"));
}

TEST(Load, TooManyInitialContactsCannotBeAssembled) {
  EXPECT_TRUE(rejects(with(prototype_document(), "/ground/initial_contacts", {"body.nose", "body.tail"}), "/joints",
                      "cannot be assembled"));
}

// As many conditions as coordinates, but dependent: the base is held by its pinned foot, a
// second point on the ground and an imposed pitch (four conditions on three coordinates),
// while nothing sets the arm's hinge angle.
TEST(Load, DependentConditionsCannotBeAssembled) {
  const json doc = {
      {"bodies", json::array({{{"name", "base"}, {"mass", 1.0}, {"inertia", 0.01}, {"com", {0.05, 0.01}}, {"angle", 0.0},
                               {"points", {{"P", {0.0, 0.0}}, {"Q", {0.1, 0.0}}, {"pivot", {0.05, 0.02}}}}},
                              {{"name", "arm"}, {"mass", 0.1}, {"inertia", 1e-4}, {"com", {0.05, 0.0}},
                               {"points", {{"pivot", {0.0, 0.0}}}}}})},
      {"joints", json::array({{{"name", "hinge"}, {"parent", "base"}, {"child", "arm"}, {"parent_point", "pivot"},
                               {"child_point", "pivot"}, {"guess", 0.3}}})},
      {"ground", {{"foot", "base.P"}, {"initial_contacts", {"base.Q"}}}}};
  EXPECT_TRUE(rejects(doc, "/joints", "the conditions are dependent (1 degree(s) of freedom left undetermined)"));
}

// Putting the top of the body on the ground turns the robot over: some outline vertex ends
// up below the ground, reported at that body's outline.
TEST(Load, InitialContactThatBuriesTheRobot) {
  const json doc = with(prototype_document(), "/ground/initial_contacts", {"body.top_front"});
  try {
    model_from(doc, kFile);
    ADD_FAILURE() << "a pose with the body's top on the ground was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), kFile);
    EXPECT_TRUE(e.pointer().rfind("/bodies/", 0) == 0 && e.pointer().ends_with("/outline")) << e.what();
    EXPECT_NE(e.detail().find("below the ground"), std::string::npos) << e.what();
  }
}

TEST(Load, InitialContactListedTwiceOrOnTheFoot) {
  const json doc = prototype_document();
  const std::string foot = doc["ground"]["foot"];
  EXPECT_TRUE(rejects(with(doc, "/ground/initial_contacts", {"body.nose", "body.nose"}), "/ground/initial_contacts/1", "listed twice"));
  EXPECT_TRUE(rejects(with(doc, "/ground/initial_contacts", {foot}), "/ground/initial_contacts/0", "foot"));
}

// --- References to bodies, joints and points by name. -----------------------------------

TEST(Load, UnknownBodyName) {
  const json doc = prototype_document();
  EXPECT_TRUE(rejects(with(doc, "/joints/hip/parent", "thorax"), "/joints/hip/parent", "no body named 'thorax'"));
  EXPECT_TRUE(rejects(with(doc, "/joints/knee/child", "thorax"), "/joints/knee/child", "no body named 'thorax'"));
  EXPECT_TRUE(rejects(with(doc, "/epj/module", "thorax"), "/epj/module", "no body named 'thorax'"));
  EXPECT_TRUE(rejects(with(doc, "/outputs/body", "thorax"), "/outputs/body", "no body named 'thorax'"));
  EXPECT_TRUE(rejects(with(doc, "/ground/foot", "leg.foot"), "/ground/foot", "no body named 'leg'"));
  EXPECT_TRUE(rejects(with(doc, "/ground/initial_contacts/0", "head.nose"), "/ground/initial_contacts/0", "no body named 'head'"));
}

TEST(Load, EpjModuleOriginIsAPointOfTheBodyFrame) {
  const json doc = prototype_document();
  EXPECT_TRUE(rejects(with(doc, "/epj/module_origin", 0.05), "/epj/module_origin", "expected [x, y]"));
  EXPECT_TRUE(rejects(with(doc, "/epj/module_origin", json::array({0.05})), "/epj/module_origin", "expected [x, y]"));
  // Another origin moves the module (its points are given from it), which a calibrated crouch
  // resting close to the ground may not survive: the prototype's own, written out.
  const Vec2 origin(doc["epj"]["module_origin"][0].get<double>(), doc["epj"]["module_origin"][1].get<double>());
  const Model m = model_from(with(doc, "/epj/module_origin", json::array({origin.x(), origin.y()})), kFile);
  EXPECT_TRUE(m.epj.has_module_origin);
  EXPECT_EQ(m.epj.module_origin, origin);
  // O seen from the module's frame, which sits at module_origin while shut.
  EXPECT_TRUE(m.epj.module_joint_point().isApprox(m.epj.joint_point() - origin));
  // Without the key (the calibrated prototype has one) the module's frame origin is O: the same
  // module with its points re-expressed from that origin.
  const json without = test::without_module_origin(doc);
  EXPECT_FALSE(model_from(without, kFile).epj.has_module_origin);
}

TEST(Load, UnknownJointName) {
  const json doc = prototype_document();
  EXPECT_TRUE(rejects(with(doc, "/couplings/six_bar/driver", "ankle"), "/couplings/six_bar/driver", "no joint named 'ankle'"));
  EXPECT_TRUE(rejects(with(doc, "/couplings/six_bar/joint", "ankle"), "/couplings/six_bar/joint", "no joint named 'ankle'"));
  EXPECT_TRUE(rejects(with(doc, "/epj/release/joint", "ankle"), "/epj/release/joint", "no joint named 'ankle'"));
  EXPECT_TRUE(rejects(with(doc, "/torsion_springs/drive/joint", "ankle"), "/torsion_springs/drive/joint", "no joint named 'ankle'"));
  EXPECT_TRUE(rejects(with(doc, "/stops/leg_extension/joint", "ankle"), "/stops/leg_extension/joint", "no joint named 'ankle'"));
}

// A stop on the EPJ's joint (named "epj": 0 while shut, growing in its opening sense) may only
// limit the opening; the switch at phi0 is its stop on the other side.
TEST(Load, AStopOnTheEpjOnlyLimitsItsOpening) {
  json doc = test::without_opening_stops(prototype_document());  // in place of the prototype's own
  const bool clockwise = doc["epj"]["opens"] == "clockwise";
  const std::string open_side = clockwise ? "min" : "max", switch_side = clockwise ? "max" : "min";
  const double opening = clockwise ? -0.5 : 0.5;
  const std::size_t s = doc["stops"].size();
  const std::string at = "/stops/epj_opening";
  doc["stops"].push_back({{"name", "epj_opening"}, {"joint", "epj"}, {open_side, opening}, {"lock", false}});
  const Model m = model_from(doc, kFile);
  ASSERT_EQ(m.stops.size(), s + 1);
  EXPECT_EQ(m.stops[s].joint, m.epj_joint);
  EXPECT_EQ(m.stops[s].side, m.epj.sense);
  EXPECT_FALSE(m.stops[s].lock);

  json wrong_sign = doc;
  wrong_sign["stops"][s][open_side] = -opening;
  EXPECT_TRUE(rejects(wrong_sign, at + "/" + open_side, "must open the EPJ beyond phi0"));
  json switch_stop = doc;
  switch_stop["stops"][s].erase(open_side);
  switch_stop["stops"][s][switch_side] = -opening;
  EXPECT_TRUE(rejects(switch_stop, at + "/" + switch_side, "limits its opening"));
}

TEST(Load, StopNamesAreUnique) {
  json doc = prototype_document();
  json twin = doc["stops"][0];
  doc["stops"].push_back(twin);
  const std::string at = "/stops/" + std::to_string(doc["stops"].size() - 1) + "/name";
  EXPECT_TRUE(rejects(doc, at, "duplicate stop name '" + twin["name"].get<std::string>() + "'"));
}

TEST(Load, UnknownPointName) {
  const json doc = prototype_document();
  EXPECT_TRUE(rejects(with(doc, "/joints/hip/parent_point", "elbow"), "/joints/hip/parent_point", "no point named 'elbow'"));
  EXPECT_TRUE(rejects(with(doc, "/ground/foot", "tibia.toe"), "/ground/foot", "no point named 'toe'"));
}

// An outline vertex may name one of its body's points: it is that point, wherever a --set,
// a sweep or a calibration moves it.
TEST(Load, OutlineVertexCanNameAPointOfItsBody) {
  const json doc = prototype_document();
  const json corner = doc["bodies"][0]["outline"][2];
  json named = with(doc, "/bodies/0/points/corner", corner);
  named = with(named, "/bodies/0/outline/2", "corner");
  const Model by_value = model_from(doc, kFile), by_name = model_from(named, kFile);
  EXPECT_EQ(by_name.bodies[0].outline, by_value.bodies[0].outline);
  ASSERT_EQ(by_name.contacts.size(), by_value.contacts.size());
  for (std::size_t c = 0; c < by_value.contacts.size(); ++c) EXPECT_EQ(by_name.contacts[c].local, by_value.contacts[c].local);

  const double raised = corner[1].get<double>() + 0.004;
  const Model moved = model_from(with(named, "/bodies/0/points/corner/1", raised), kFile);
  EXPECT_EQ(moved.bodies[0].outline[2], Vec2(corner[0].get<double>(), raised));
  EXPECT_EQ(moved.bodies[0].outline[1], by_value.bodies[0].outline[1]);
}

TEST(Load, OutlineVertexNamesAPointOfItsOwnBody) {
  const json doc = prototype_document();
  EXPECT_TRUE(rejects(with(doc, "/bodies/rear_frame/outline/0", "elbow"), "/bodies/rear_frame/outline/0", "has no point named 'elbow'"));
  const std::string other = doc["bodies"][0]["points"].begin().key();  // another body's point
  ASSERT_FALSE(doc["bodies"][1]["points"].contains(other));
  EXPECT_TRUE(rejects(with(doc, "/bodies/rear_frame/outline/0", other), "/bodies/rear_frame/outline/0", "has no point named '" + other + "'"));
}

int body_named(const json& doc, const std::string& name) {
  for (std::size_t i = 0; i < doc.at("bodies").size(); ++i)
    if (doc["bodies"][i].at("name") == name) return static_cast<int>(i);
  ADD_FAILURE() << "the prototype has no body '" << name << "'";
  return 0;
}

// The contacts on `body` at `local` (relative to the body's CoM, as contacts are stored).
int contacts_at(const Model& m, int body, const Vec2& local) {
  int n = 0;
  for (const BodyPoint& c : m.contacts) n += c.body == body && (c.local - local).norm() < 1e-12;
  return n;
}

// Two links drawn to the knee from both sides: one point of two bodies, so one contact (a
// second would be a dependent row in any impact on it).
TEST(Load, AVertexAtAJointIsOneContactForBothBodies) {
  json doc = prototype_document();
  const json& knee_joint = doc["joints"][joint_named(doc, "knee")];
  const int parent = body_named(doc, knee_joint["parent"]), child = body_named(doc, knee_joint["child"]);
  doc["bodies"][parent]["outline"] = json::array({knee_joint["parent_point"]});
  doc["bodies"][child]["outline"] = json::array({knee_joint["child_point"]});
  const Model m = model_from(doc, kFile);
  const Joint& knee = m.joints[joint_named(doc, "knee")];
  EXPECT_EQ(contacts_at(m, knee.parent, knee.parent_point) + contacts_at(m, knee.child, knee.child_point), 1);
}

// A pin joining three bodies (the box's corner, arm a and arm b) and an arm pinned at the
// foot: every vertex at the pin is one contact, whichever body's vertex comes first, and a
// vertex pinned at the foot is none (the foot is its own contact).
TEST(Load, APinOfSeveralBodiesIsOneContactAndOneAtTheFootIsNone) {
  const auto arm = [](const std::string& name, double length) {
    return json{{"name", name}, {"mass", 0.01}, {"inertia", 1e-5}, {"com", {length / 2, 0.0}},
                {"points", {{"pin", {0.0, 0.0}}}}, {"outline", {"pin", {length, 0.0}}}};
  };
  const auto joint = [](const std::string& parent, const std::string& parent_point, const std::string& child, double angle) {
    return json{{"name", parent + "_" + child}, {"parent", parent}, {"child", child}, {"parent_point", parent_point},
                {"child_point", "pin"}, {"angle", angle}};
  };
  // b before a, its parent: a's vertex finds b's contact through a joint of which a is the parent.
  json doc = test::box_document();
  doc["bodies"][0]["points"]["corner"] = {0.1, 0.05};
  doc["bodies"].push_back(arm("b", 0.05));
  doc["bodies"].push_back(arm("a", 0.1));
  doc["bodies"].push_back(arm("c", 0.04));
  doc["joints"] = {joint("box", "corner", "a", 0.0), joint("a", "pin", "b", 0.3), joint("box", "foot", "c", 1.5)};
  const auto count_at = [](const Model& m, int body, const Vec2& body_frame) {
    return contacts_at(m, body, body_frame - m.bodies[body].com);
  };
  for (const bool corner_is_a_vertex : {true, false}) {
    SCOPED_TRACE(corner_is_a_vertex ? "the box's corner is a vertex" : "only the arms have a vertex at the pin");
    if (!corner_is_a_vertex) doc["bodies"][0]["outline"][2] = {0.1, 0.049};
    const Model m = model_from(doc, kFile);
    EXPECT_EQ(count_at(m, 0, Vec2(0.1, 0.05)) + count_at(m, 1, Vec2::Zero()) + count_at(m, 2, Vec2::Zero()), 1);
    EXPECT_EQ(count_at(m, 3, Vec2::Zero()), 0);
    // The box's corners, the pin when it is not one of them, each arm's free end.
    EXPECT_EQ(m.contacts.size(), 4u + (corner_is_a_vertex ? 0 : 1) + 3);
  }
  // The pin under two names is one initial contact, listed twice; c's pin is the foot.
  doc["ground"]["initial_contacts"] = {"a.pin", "b.pin"};
  EXPECT_TRUE(rejects(doc, "/ground/initial_contacts/1", "the same point as /ground/initial_contacts/0"));
  doc["ground"]["initial_contacts"] = {"c.pin"};
  EXPECT_TRUE(rejects(doc, "/ground/initial_contacts/0", "the foot is always on the ground"));
}

TEST(Load, DuplicateBodyName) {
  const json doc = prototype_document();
  EXPECT_TRUE(rejects(with(doc, "/bodies/1/name", doc["bodies"][0]["name"]), "/bodies/1/name", "duplicate body name"));
}

// --- --set: parse_override and apply_override. ------------------------------------------

TEST(Override, ParsesPointerAndJsonValue) {
  Override o = parse_override("/epj/stiffness=1566", kFile);
  EXPECT_EQ(o.pointer, "/epj/stiffness");
  EXPECT_EQ(o.value, json(1566));
  o = parse_override("/epj/enabled=false", kFile);
  EXPECT_EQ(o.value, json(false));
  o = parse_override(R"(/name="a=b")", kFile);  // split at the first '='
  EXPECT_EQ(o.pointer, "/name");
  EXPECT_EQ(o.value, json("a=b"));
}

TEST(Override, MalformedAssignment) {
  for (const std::string bad : {"/epj/stiffness", "epj/stiffness=1", "=1566", ""})
    EXPECT_TRUE(throws_input_error([&] { parse_override(bad, kFile); }, kFile, "", "--set expects /json/pointer=VALUE")) << bad;
}

TEST(Override, ValueIsNotJson) {
  for (const std::string bad : {"/epj/stiffness=abc", "/epj/stiffness=", "/epj/stiffness=1 2", "/name='x'"}) {
    const std::string pointer = bad.substr(0, bad.find('='));
    EXPECT_TRUE(throws_input_error([&] { parse_override(bad, kFile); }, kFile, pointer, "not JSON")) << bad;
  }
}

TEST(Override, OverflowingNumberIsNotFinite) {
  EXPECT_TRUE(throws_input_error([&] { parse_override("/epj/stiffness=1e999", kFile); }, kFile, "/epj/stiffness", "must be finite"));
  EXPECT_TRUE(throws_input_error([&] { parse_override("/bodies/0/mass=-1e999", kFile); }, kFile, "/bodies/0/mass", "must be finite"));
}

TEST(Override, PointerMustNameAnExistingValue) {
  const json original = prototype_document();
  for (const std::string pointer : {"/epj/stiff", "/bodies/9/mass", "/bodies/-/mass", "/bodies/x/mass", "/bodies/01/mass",
                                    "/epj/stiffness/x", "/bogus", "/epj/release/time"}) {
    json doc = original;
    EXPECT_TRUE(throws_input_error([&] { apply_override(doc, {pointer, 1.0}, kFile); }, kFile, pointer, "no such value")) << pointer;
    EXPECT_EQ(doc, original) << "a failed override must leave the document alone";
  }
  json doc = original;
  EXPECT_TRUE(throws_input_error([&] { apply_override(doc, {"/~2", 1.0}, kFile); }, kFile, "/~2", "not a valid JSON pointer"));
}

TEST(Override, ReplacesTheValue) {
  json doc = prototype_document();
  apply_override(doc, parse_override("/epj/stiffness=2000", kFile), kFile);
  EXPECT_EQ(doc["epj"]["stiffness"], json(2000));
  EXPECT_EQ(model_from(doc, kFile).epj.stiffness, 2000.0);
}

TEST(Override, LoadModelFileAppliesThemInOrder) {
  const std::string path = test::source_path("configs/prototype.json");
  const Model m = load_model_file(path, {parse_override("/epj/stiffness=1000", path), parse_override("/epj/stiffness=1234", path),
                                         parse_override("/epj/enabled=false", path)});
  EXPECT_EQ(m.epj.stiffness, 1234.0);
  EXPECT_FALSE(m.epj.enabled);
}

TEST(Override, BadValuesAreReportedAgainstTheFile) {
  const std::string path = test::source_path("configs/prototype.json");
  EXPECT_TRUE(throws_input_error([&] { load_model_file(path, {parse_override("/epj/stiffness=0", path)}); }, path,
                                 "/epj/stiffness", "must be positive"));
  EXPECT_TRUE(throws_input_error([&] { load_model_file(path, {parse_override("/bodies/0/mass=\"1\"", path)}); }, path,
                                 "/bodies/body/mass", "expected a number"));
  EXPECT_TRUE(throws_input_error([&] { load_model_file(path, {{"/epj/stiffness", kInf}}); }, path, "/epj/stiffness", "must be finite"));
  EXPECT_TRUE(throws_input_error([&] { load_model_file(path, {{"/epj/stiffnes", 1.0}}); }, path, "/epj/stiffnes", "no such value"));
}

// --- Friendlier pointers: names as well as indices, "did you mean". -----------------------

TEST(Override, NamedElementsResolveLikeTheirIndex) {
  const json doc = prototype_document();
  const int knee = joint_named(doc, "knee");
  const std::vector<std::pair<std::string, std::string>> pairs{
      {"/bodies/body/mass", "/bodies/0/mass"},
      {"/bodies/tibia/points/foot", "/bodies/3/points/foot"},
      {"/joints/knee/angle", "/joints/" + std::to_string(knee) + "/angle"},
      {"/stops/epj_opening/min", "/stops/1/min"},
      {"/torsion_springs/" + doc["torsion_springs"][0]["name"].get<std::string>() + "/stiffness", "/torsion_springs/0/stiffness"},
      {"/couplings/" + doc["couplings"][0]["name"].get<std::string>() + "/ratio", "/couplings/0/ratio"},
      {"/epj/stiffness", "/epj/stiffness"},  // no array on the way: unchanged
      {"/bodies/nobody/mass", "/bodies/nobody/mass"},  // no such name: left for the caller to refuse
  };
  for (const auto& [named, indexed] : pairs) {
    EXPECT_EQ(resolve_names(doc, named), indexed) << named;
    EXPECT_EQ(name_pointer(doc, indexed), named) << indexed;  // and back, by name
    EXPECT_EQ(name_pointer(doc, named), named) << named;
    const json* v = doc.contains(json::json_pointer(indexed)) ? &doc.at(json::json_pointer(indexed)) : nullptr;
    if (!v) continue;
    json by_name = doc, by_index = doc;
    apply_override(by_name, {named, *v}, kFile);
    apply_override(by_index, {indexed, *v}, kFile);
    EXPECT_EQ(by_name, by_index);
  }
  // The same model, the same numbers.
  json a = doc, b = doc;
  apply_override(a, parse_override("/bodies/body/mass=0.13", kFile), kFile);
  apply_override(b, parse_override("/bodies/0/mass=0.13", kFile), kFile);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a["bodies"][0]["mass"], 0.13);
  EXPECT_TRUE(throws_input_error([&] { json d = doc; apply_override(d, {"/bodies/nobody/mass", 1.0}, kFile); }, kFile, "/bodies/nobody/mass",
                                 "no such value"));
}

TEST(Load, AMisspeltKeyIsReportedBeforeTheMissingKeyItExplains) {
  json doc = without(prototype_document(), "/bodies/0/mass");
  doc["bodies"][0]["mas"] = 0.1188;
  EXPECT_TRUE(rejects(doc, "/bodies/body/mas", "unknown key; did you mean \"mass\"?"));
  doc = without(prototype_document(), "/epj/stiffness");
  doc["epj"]["stifness"] = 1500;
  EXPECT_TRUE(rejects(doc, "/epj/stifness", "did you mean \"stiffness\"?"));
}

TEST(Load, AnUnknownKeyGetsTheNearestKnownKey) {
  EXPECT_TRUE(rejects(with(prototype_document(), "/solver/max_setps", 1000), "/solver/max_setps", "unknown key; did you mean \"max_steps\"?"));
  // Nothing near: no guess.
  const json far = with(prototype_document(), "/colour", "red");
  EXPECT_TRUE(rejects(far, "/colour", "unknown key"));
  try {
    (void)model_from(far);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.detail()), "unknown key");
  }
}

TEST(Load, NearMissIsAFewEditsOfALongEnoughKey) {
  EXPECT_TRUE(near_miss("mas", "mass"));
  EXPECT_TRUE(near_miss("stiffnes", "stiffness"));
  EXPECT_TRUE(near_miss("rtoll", "rtol"));
  EXPECT_TRUE(near_miss("masss", "mass"));
  EXPECT_TRUE(near_miss("mssa", "mass"));  // a swap is one edit... and a change
  EXPECT_FALSE(near_miss("mass", "mass"));
  EXPECT_FALSE(near_miss("x", "y"));          // every key is 1 edit from another that short
  EXPECT_FALSE(near_miss("colour", "ground"));
  EXPECT_FALSE(near_miss("bodies", "bo"));
}

TEST(Load, LoadModelExplainedNamesTheOverrideThatFails) {
  const json doc = prototype_document();
  EXPECT_TRUE(throws_input_error([&] { (void)load_model_explained(doc, {{"/epj/stiffness", 2000.0}, {"/bodies/body/mass", -1.0}},
                                                                  {"--set a", "--set b"}, kFile); },
                                 kFile, "/bodies/body/mass", "must be positive, got -1.0 (caused by --set b)"));
  // A failure of the model itself names no override.
  EXPECT_TRUE(throws_input_error([&] { (void)load_model_explained(with(doc, "/bodies/0/mass", -1.0), {{"/epj/stiffness", 2000.0}}, {"--set a"}, kFile); },
                                 kFile, "/bodies/body/mass", "must be positive, got -1.0"));
  // A model that loads loads.
  EXPECT_EQ(load_model_explained(doc, {{"/epj/stiffness", 2000.0}}, {"--set a"}, kFile).epj.stiffness, 2000.0);
}

}  // namespace
}  // namespace jumpsim
