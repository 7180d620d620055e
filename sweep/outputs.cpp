#include "outputs.hpp"

#include <cmath>

namespace jumpsim::sweep {

const std::vector<std::string>& status_order() {
  static const std::vector<std::string> order{status_name(Status::ok),        status_name(Status::no_takeoff),
                                              status_name(Status::slip),      status_name(Status::no_relock),
                                              status_name(Status::timeout),   status_name(Status::solver_failure),
                                              kInvalidModel,                  kInternalError};
  return order;
}

namespace {

double no_flip(const Result& r) {
  if (!std::isfinite(r.landing_pitch)) return kNaN;
  return std::abs(r.landing_pitch) < M_PI / 2 ? 1.0 : 0.0;
}

// How long the EPJ stays open once the robot is in the air (relock - take-off), and how long
// after take-off its opening is widest (> 0: phi passes its maximum in the air), in s.
double epj_air_time(const Result& r) { return r.t_relock - r.t_takeoff; }
double epj_widest_after_takeoff(const Result& r) { return r.t_epj_max_opening - r.t_takeoff; }
// When the switch releases, as a fraction of the stance (0: at the start of the jump, 1: at take-off).
double epj_release_fraction(const Result& r) { return r.t_release / r.t_takeoff; }

#define JUMPSIM_FIELD(f) OutputField{#f, OutputKind::number, [](const Result& r) { return static_cast<double>(r.f); }}

}  // namespace

const std::vector<OutputField>& output_fields() {
  static const std::vector<OutputField> fields{
      JUMPSIM_FIELD(omega_final),
      JUMPSIM_FIELD(omega_takeoff_body),
      JUMPSIM_FIELD(omega_takeoff_leg),
      JUMPSIM_FIELD(jump_height),
      JUMPSIM_FIELD(apex_height),
      JUMPSIM_FIELD(jump_distance),
      JUMPSIM_FIELD(landing_pitch),
      JUMPSIM_FIELD(t_release),
      JUMPSIM_FIELD(t_takeoff),
      JUMPSIM_FIELD(t_relock),
      JUMPSIM_FIELD(t_apex),
      JUMPSIM_FIELD(t_land),
      JUMPSIM_FIELD(epj_max_opening),
      JUMPSIM_FIELD(t_epj_max_opening),
      JUMPSIM_FIELD(epj_preload),
      JUMPSIM_FIELD(epj_arm),
      JUMPSIM_FIELD(epj_rate_takeoff),
      OutputField{"epj_air_time", OutputKind::number, epj_air_time},
      OutputField{"epj_widest_after_takeoff", OutputKind::number, epj_widest_after_takeoff},
      OutputField{"epj_release_fraction", OutputKind::number, epj_release_fraction},
      JUMPSIM_FIELD(angular_momentum_takeoff),
      JUMPSIM_FIELD(energy_stored),
      JUMPSIM_FIELD(energy_kinetic_takeoff),
      JUMPSIM_FIELD(energy_dissipated),
      JUMPSIM_FIELD(energy_drift),
      JUMPSIM_FIELD(max_constraint_residual),
      JUMPSIM_FIELD(steps),
      JUMPSIM_FIELD(rhs_evaluations),
      OutputField{kNoFlip, OutputKind::boolean, no_flip},
  };
  return fields;
}

#undef JUMPSIM_FIELD

const OutputField* find_output(std::string_view name) {
  for (const OutputField& f : output_fields())
    if (name == f.name) return &f;
  return nullptr;
}

std::string known_output_names() {
  std::string out;
  for (const OutputField& f : output_fields()) out += (out.empty() ? "" : ", ") + std::string(f.name);
  return out;
}

}  // namespace jumpsim::sweep
