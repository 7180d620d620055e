#include "outputs.hpp"

#include "kinematics.hpp"

#include <charconv>
#include <cstdio>
#include <iomanip>

namespace jumpsim {

const char* status_name(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::no_takeoff: return "no_takeoff";
    case Status::slip: return "slip";
    case Status::timeout: return "timeout";
    case Status::solver_failure: return "solver_failure";
  }
  return "unknown";
}

const char* epj_end_name(EpjEnd e) {
  switch (e) {
    case EpjEnd::none: return "";
    case EpjEnd::shut: return "shut";
    case EpjEnd::relocked: return "relocked";
    case EpjEnd::on_stop: return "on_stop";
    case EpjEnd::open: return "open";
  }
  return "";
}

double no_flip(const Result& r) {
  if (!std::isfinite(r.landing_pitch)) return kNaN;
  return std::abs(r.landing_pitch) < M_PI / 2 ? 1.0 : 0.0;
}

double relocked(const Result& r) {
  if (r.epj_end == EpjEnd::none) return kNaN;
  return r.epj_end == EpjEnd::relocked ? 1.0 : 0.0;
}

std::string format_number(double x) {
  if (std::isnan(x)) return "nan";
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, res.ptr);
}

std::string json_text(const nlohmann::json& j) { return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace); }

nlohmann::json number_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

namespace {

nlohmann::json boolean_or_null(double x) { return std::isnan(x) ? nlohmann::json(nullptr) : nlohmann::json(x != 0); }

}  // namespace

nlohmann::json result_to_json(const Model& m, const Result& r) {
  using nlohmann::json;
  json bodies = json::object();
  for (std::size_t b = 0; b < m.bodies.size(); ++b)
    bodies[m.bodies[b].name] = number_or_null(b < r.omega_takeoff_bodies.size() ? r.omega_takeoff_bodies[b] : kNaN);
  json events = json::array();
  for (const auto& e : r.events) events.push_back({{"name", e.name}, {"t", e.t}});
  return json{
      {"status", status_name(r.status)},
      {"message", r.message},
      {"omega_final", number_or_null(r.omega_final)},
      {"epj_end", r.epj_end == EpjEnd::none ? json(nullptr) : json(epj_end_name(r.epj_end))},
      {"relocked", boolean_or_null(relocked(r))},
      {"no_flip", boolean_or_null(no_flip(r))},
      {"omega_landing_body", number_or_null(r.omega_landing_body)},
      {"angular_momentum_landing", number_or_null(r.angular_momentum_landing)},
      {"omega_takeoff_body", number_or_null(r.omega_takeoff_body)},
      {"omega_takeoff_leg", number_or_null(r.omega_takeoff_leg)},
      {"omega_takeoff_bodies", bodies},
      {"jump_height", number_or_null(r.jump_height)},
      {"apex_height", number_or_null(r.apex_height)},
      {"jump_distance", number_or_null(r.jump_distance)},
      {"landing_pitch", number_or_null(r.landing_pitch)},
      {"t_release", number_or_null(r.t_release)},
      {"t_takeoff", number_or_null(r.t_takeoff)},
      {"t_relock", number_or_null(r.t_relock)},
      {"t_apex", number_or_null(r.t_apex)},
      {"t_land", number_or_null(r.t_land)},
      {"epj_max_opening", number_or_null(r.epj_max_opening)},
      {"t_epj_max_opening", number_or_null(r.t_epj_max_opening)},
      {"epj_preload", number_or_null(r.epj_preload)},
      {"epj_arm", number_or_null(r.epj_arm)},
      {"epj_rate_takeoff", number_or_null(r.epj_rate_takeoff)},
      {"angular_momentum_takeoff", number_or_null(r.angular_momentum_takeoff)},
      {"energy_stored", number_or_null(r.energy_stored)},
      {"energy_kinetic_takeoff", number_or_null(r.energy_kinetic_takeoff)},
      {"energy_dissipated", number_or_null(r.energy_dissipated)},
      {"energy_drift", number_or_null(r.energy_drift)},
      {"max_constraint_residual", number_or_null(r.max_constraint_residual)},
      {"events", events},
      {"solver", {{"steps", r.steps}, {"rhs_evaluations", r.rhs_evaluations}}},
  };
}

void print_summary(std::ostream& out, const Model& m, const Result& r) {
  auto line = [&](const char* label, double value, const char* unit, double scale = 1.0) {
    out << "  " << std::left << std::setw(26) << label;
    if (std::isfinite(value) && value != 0 && std::abs(value * scale) < 1e-2)  // small: 4 digits, not 0.0000
      out << std::scientific << std::setprecision(3) << value * scale << " " << unit << "\n";
    else if (std::isfinite(value))
      out << std::fixed << std::setprecision(4) << value * scale << " " << unit << "\n";
    else
      out << "-\n";
    out.unsetf(std::ios::floatfield);
  };
  out << "status: " << status_name(r.status);
  if (!r.message.empty()) out << " (" << r.message << ")";
  out << "\n";
  // The JSON's units (SI), so that the two read alike.
  line("omega_final", r.omega_final, "rad/s");
  if (r.epj_end != EpjEnd::none) out << "  " << std::left << std::setw(26) << "epj_end" << epj_end_name(r.epj_end) << "\n";
  line("omega_landing_body", r.omega_landing_body, "rad/s");
  line("angular_momentum_landing", r.angular_momentum_landing, "kg m^2/s");
  line("omega_takeoff_body", r.omega_takeoff_body, "rad/s");
  line("omega_takeoff_leg", r.omega_takeoff_leg, "rad/s");
  line("jump_height", r.jump_height, "m");
  line("jump_distance", r.jump_distance, "m");
  line("landing_pitch", r.landing_pitch, "rad");
  line("epj_max_opening", r.epj_max_opening, "rad");
  line("epj_preload", r.epj_preload, "N");
  line("energy_stored", r.energy_stored, "J");
  line("energy_kinetic_takeoff", r.energy_kinetic_takeoff, "J");
  line("energy_dissipated", r.energy_dissipated, "J");
  out << "events:\n";
  for (const auto& e : r.events) out << "  " << std::left << std::setw(26) << e.name << std::fixed << std::setprecision(6) << e.t << " s\n";
  out.unsetf(std::ios::floatfield);
  (void)m;
}

std::string verdict(const Result& r) {
  if (r.status != Status::ok) return std::string("fails: ") + status_name(r.status) + (r.message.empty() ? "" : " (" + r.message + ")");
  char text[96];
  const double pitch = r.landing_pitch;
  if (no_flip(r) == 1.0) {
    std::snprintf(text, sizeof text, "lands upright, pitch %.0f deg", pitch * 180.0 / M_PI);
  } else {
    // Angles are counter-clockwise positive and x points forward: a forward flip turns the
    // nose down, clockwise.
    std::snprintf(text, sizeof text, "flips %s, %.1f turns", pitch < 0 ? "forward" : "backward", std::abs(pitch) / (2 * M_PI));
  }
  std::string out = text;
  switch (r.epj_end) {
    case EpjEnd::none: break;
    case EpjEnd::shut: out += "; EPJ never released"; break;
    case EpjEnd::relocked: out += "; EPJ relocked in flight"; break;
    case EpjEnd::on_stop: out += "; EPJ open, its module rigid on a stop"; break;
    case EpjEnd::open: out += "; EPJ still open at landing (omega_final undefined)"; break;
  }
  if (r.epj_end != EpjEnd::open && !std::isfinite(r.omega_final)) out += "; a joint was free at landing (omega_final undefined)";
  return out;
}

TrajectoryWriter::TrajectoryWriter(std::ostream& out, const Model& m) : out_(out), model_(m) {
  out_ << "t,phase";
  for (const Body& b : m.bodies)
    for (const char* c : {"x", "y", "theta", "vx", "vy", "omega"}) out_ << "," << b.name << "." << c;
  out_ << ",com_x,com_y,com_vx,com_vy,phi,ground_fx,ground_fy,spring_force,spring_length,energy,angular_momentum";
  for (const Body& b : m.bodies)
    for (const NamedPoint& p : b.points) out_ << "," << b.name << "." << p.name << ".x," << b.name << "." << p.name << ".y";
  out_ << "\n";
}

void TrajectoryWriter::write(const Sample& s) {
  const Eigen::VectorXd& q = *s.q;
  const Eigen::VectorXd& v = *s.v;
  auto put = [&](double x) { out_ << ',' << format_number(x); };
  out_ << format_number(s.t) << ',' << s.phase;
  for (std::size_t b = 0; b < model_.bodies.size(); ++b) {
    for (int k = 0; k < 3; ++k) put(q[3 * b + k]);
    for (int k = 0; k < 3; ++k) put(v[3 * b + k]);
  }
  put(s.com.x());
  put(s.com.y());
  put(s.com_velocity.x());
  put(s.com_velocity.y());
  put(s.phi);
  put(s.ground_reaction.x());
  put(s.ground_reaction.y());
  put(s.spring_force);
  put(s.spring_length);
  put(s.energy);
  put(s.angular_momentum);
  for (std::size_t b = 0; b < model_.bodies.size(); ++b)
    for (const NamedPoint& p : model_.bodies[b].points) {
      const Vec2 w = world_point(q, static_cast<int>(b), p.local - model_.bodies[b].com);
      put(w.x());
      put(w.y());
    }
  out_ << '\n';
}

}  // namespace jumpsim
