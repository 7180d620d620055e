// What a simulation reports: the result record (summary, JSON) and trajectory samples (CSV).
#pragma once

#include "model.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

namespace jumpsim {

// A physically failed run is a result with a status, never an error.
// The status says whether the simulation completed (took off and landed: ok); what happened
// in the jump (how the EPJ ended, whether it flipped) is in the outputs.
enum class Status { ok, no_takeoff, slip, timeout, solver_failure };
const char* status_name(Status s);

// How the EPJ ended the run: shut (never released), relocked (shut again in flight), on_stop
// (released, its module resting on a stop, the switch's own at phi0 or one that limits the
// opening), open (a free joint). none: the model has no EPJ.
enum class EpjEnd { none, shut, relocked, on_stop, open };
const char* epj_end_name(EpjEnd e);  // "shut", "relocked", "on_stop", "open"; "" for none
inline constexpr const char* kEpjEndNames[] = {"shut", "relocked", "on_stop", "open"};  // EpjEnd order, none left out

struct EventRecord {
  std::string name;
  double t = 0;
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Result {
  Status status = Status::ok;
  std::string message;

  double omega_final = kNaN;          // rad/s, the rigid robot's rate in the air (NaN: a joint was free at landing)
  EpjEnd epj_end = EpjEnd::none;
  double omega_landing_body = kNaN;        // rad/s, Model::outputs.body's rate just before touchdown
  double angular_momentum_landing = kNaN;  // kg m^2/s, about the system CoM just before touchdown
  double omega_takeoff_body = kNaN;   // rad/s, Model::outputs.body at take-off
  double omega_takeoff_leg = kNaN;    // rad/s, Model::outputs.leg at take-off
  std::vector<double> omega_takeoff_bodies;  // per body, rad/s
  double jump_height = kNaN;          // m, max CoM height - initial CoM height
  double apex_height = kNaN;          // m, max CoM height above the ground
  double jump_distance = kNaN;        // m, CoM x at landing - initial CoM x
  double landing_pitch = kNaN;        // rad, body pitch at touchdown - initial pitch
  double t_release = kNaN, t_takeoff = kNaN, t_relock = kNaN, t_apex = kNaN, t_land = kNaN;  // s
  // The EPJ's widest opening, max(phi) - phi0 while open (rad, opening positive: the spring's
  // stretch grows with it), and when it was reached (s); NaN if the EPJ never opened. Taken at
  // the integrator's step ends and events (steps of ~0.1 ms: the maximum to ~1e-5 rad).
  double epj_max_opening = kNaN, t_epj_max_opening = kNaN;
  double epj_preload = kNaN;  // N, the EPJ spring's tension while shut (negative: compressed)
  double epj_arm = kNaN;      // m, how far the spring's end C lies outside its module's outline
  double epj_rate_takeoff = kNaN;  // rad/s, dphi/dt at take-off (> 0: still opening), if open then
  double angular_momentum_takeoff = kNaN;  // kg m^2/s, about the system CoM
  double energy_stored = kNaN;             // J, elastic energy at t = 0
  double energy_kinetic_takeoff = kNaN;    // J
  double energy_dissipated = 0;            // J, impacts and dampers
  double energy_drift = 0;                 // J, |E + dissipated - E0| at the end (a check)
  double max_constraint_residual = 0;      // m or rad, worst drift seen at the end of a phase
  std::vector<EventRecord> events;
  long rhs_evaluations = 0, steps = 0;
};

// A number as JSON, or null where it is not finite (JSON has no NaN or infinity).
nlohmann::json number_or_null(double x);

// JSON as the text jumpsim writes (files, stdout): indented by 2, and a string that is not
// UTF-8 (a path is bytes, not text) has each invalid byte replaced by U+FFFD instead of
// failing the write.
std::string json_text(const nlohmann::json& j);

// 1 if the robot landed without flipping (|landing_pitch| < pi/2), 0 if it flipped, NaN if it
// did not land.
double no_flip(const Result& r);
// 1 if the EPJ relocked in flight, 0 if not, NaN for a model without an EPJ.
double relocked(const Result& r);

nlohmann::json result_to_json(const Model& model, const Result& r);
void print_summary(std::ostream& out, const Model& model, const Result& r);

// What happened, in a few words: "lands upright, pitch -12 deg", "flips forward, 1.3 turns",
// with how the EPJ ended; or the failure status and its message.
std::string verdict(const Result& r);

// One row of a trajectory.
struct Sample {
  double t = 0;
  const char* phase = "";
  const Eigen::VectorXd* q = nullptr;
  const Eigen::VectorXd* v = nullptr;
  Vec2 com, com_velocity;
  double phi = 0;
  Vec2 ground_reaction = Vec2::Zero();  // N, on the foot (zero once it is off the ground)
  double spring_force = 0;              // N, EPJ spring tension
  double spring_length = kNaN;          // m, EPJ spring length CD (NaN without an EPJ)
  double energy = 0;                    // J, kinetic + gravity + elastic
  double angular_momentum = 0;          // kg m^2/s about the CoM
};

class TrajectoryWriter {
 public:
  TrajectoryWriter(std::ostream& out, const Model& model);
  void write(const Sample& s);

 private:
  std::ostream& out_;
  const Model& model_;
};

// Shortest text that reads back as the same double ("nan" for NaN).
std::string format_number(double x);

}  // namespace jumpsim
