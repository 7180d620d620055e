#include "outputs.hpp"

#include <charconv>
#include <cmath>
#include <iterator>

namespace jumpsim::sweep {

const std::vector<std::string>& status_order() {
  static const std::vector<std::string> order{status_name(Status::ok),        status_name(Status::no_takeoff),
                                              status_name(Status::slip),
                                              status_name(Status::timeout),   status_name(Status::solver_failure),
                                              kInvalidModel,                  kInternalError};
  return order;
}

namespace {

double no_flip_output(const Result& r) { return no_flip(r); }
double relocked_output(const Result& r) { return relocked(r); }
double epj_end_output(const Result& r) { return r.epj_end == EpjEnd::none ? kNaN : static_cast<double>(static_cast<int>(r.epj_end) - 1); }

const std::vector<std::string>& epj_end_categories() {
  static const std::vector<std::string> names(std::begin(kEpjEndNames), std::end(kEpjEndNames));
  return names;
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
      OutputField{kEpjEnd, OutputKind::category, epj_end_output, &epj_end_categories()},
      OutputField{"relocked", OutputKind::boolean, relocked_output},
      JUMPSIM_FIELD(omega_landing_body),
      JUMPSIM_FIELD(angular_momentum_landing),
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
      OutputField{kNoFlip, OutputKind::boolean, no_flip_output},
  };
  return fields;
}

#undef JUMPSIM_FIELD

std::string output_text(const OutputField& f, double value) {
  if (std::isnan(value)) return "nan";
  switch (f.kind) {
    case OutputKind::number: break;
    case OutputKind::boolean: return value != 0 ? "true" : "false";
    case OutputKind::category: {
      const auto i = static_cast<std::size_t>(value);
      if (f.categories && value >= 0 && i < f.categories->size()) return (*f.categories)[i];
      break;
    }
  }
  return format_number(value);
}

double output_value(const OutputField& f, std::string_view cell) {
  if (f.kind == OutputKind::boolean) return cell == "true" ? 1.0 : cell == "false" ? 0.0 : kNaN;
  if (f.kind == OutputKind::category && f.categories) {
    for (std::size_t i = 0; i < f.categories->size(); ++i)
      if (cell == (*f.categories)[i]) return static_cast<double>(i);
    return kNaN;
  }
  double x = kNaN;
  const auto res = std::from_chars(cell.data(), cell.data() + cell.size(), x);
  return res.ec == std::errc() && res.ptr == cell.data() + cell.size() ? x : kNaN;
}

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
