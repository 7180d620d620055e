// End-to-end runs through simulate() (core/simulate.cpp and everything below it), read back
// from the trajectory CSV a TrajectoryWriter writes into a string stream:
//   - periods of a pendulum and of a torsion-spring oscillator against their closed forms,
//   - energy conservation where nothing dissipates,
//   - on the prototype (configs/prototype.json, under several overrides): momentum in flight,
//     energy at impacts, joint closure, event order and convergence in the tolerances.
// The prototype is being retuned, so its tests check invariants only, never numbers, and skip
// only what a run leaves undefined (no flight phase, no rigid flight).
#include "core/events.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/load.hpp"
#include "core/outputs.hpp"
#include "core/simulate.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <tuple>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace jumpsim {
namespace {

using nlohmann::json;
using test::model_from;

// ---------------------------------------------------------------------------------------------
// The trajectory CSV, parsed

struct Trajectory {
  std::vector<std::string> names;
  std::map<std::string, int> index;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> phase;

  std::size_t size() const { return rows.size(); }
  bool has(const std::string& column) const { return index.count(column) > 0; }
  int col(const std::string& column) const {
    const auto it = index.find(column);
    if (it == index.end()) throw std::runtime_error("no column '" + column + "' in the trajectory");
    return it->second;
  }
  double at(std::size_t row, const std::string& column) const { return rows[row][col(column)]; }
  double t(std::size_t row) const { return rows[row][0]; }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

Trajectory parse_csv(const std::string& text) {
  Trajectory tr;
  std::stringstream in(text);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("empty trajectory");
  tr.names = split(line);
  for (std::size_t i = 0; i < tr.names.size(); ++i) tr.index[tr.names[i]] = static_cast<int>(i);
  if (tr.names.size() < 2 || tr.names[0] != "t" || tr.names[1] != "phase") throw std::runtime_error("bad header: " + line);
  while (std::getline(in, line)) {
    const auto cells = split(line);
    if (cells.size() != tr.names.size())
      throw std::runtime_error("row " + std::to_string(tr.rows.size()) + " has " + std::to_string(cells.size()) +
                               " cells, the header " + std::to_string(tr.names.size()));
    std::vector<double> row(cells.size(), 0.0);
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (i != 1) row[i] = cells[i] == "nan" ? kNaN : std::stod(cells[i]);
    tr.phase.push_back(cells[1]);
    tr.rows.push_back(std::move(row));
  }
  return tr;
}

struct RunOutput {
  Result result;
  Trajectory trajectory;
};

RunOutput run_with_trajectory(const Model& m, double tolerance_scale = 1.0) {
  std::stringstream csv;
  TrajectoryWriter writer(csv, m);
  SimulationOptions opt;
  opt.trajectory = &writer;
  opt.tolerance_scale = tolerance_scale;
  RunOutput r;
  r.result = simulate(m, opt);
  r.trajectory = parse_csv(csv.str());
  return r;
}

// Body coordinates of one CSV row as q and v.
void state_of(const Model& m, const Trajectory& tr, std::size_t row, Eigen::VectorXd& q, Eigen::VectorXd& v) {
  const int nb = static_cast<int>(m.bodies.size());
  q.resize(3 * nb);
  v.resize(3 * nb);
  for (int b = 0; b < nb; ++b) {
    const std::string& n = m.bodies[b].name;
    q[3 * b] = tr.at(row, n + ".x");
    q[3 * b + 1] = tr.at(row, n + ".y");
    q[3 * b + 2] = tr.at(row, n + ".theta");
    v[3 * b] = tr.at(row, n + ".vx");
    v[3 * b + 1] = tr.at(row, n + ".vy");
    v[3 * b + 2] = tr.at(row, n + ".omega");
  }
}

// Times where x(t) - level crosses zero, from cubic Hermite interpolation of the samples
// (x and its rate xdot) between consecutive rows; rows at the same time (an event) are skipped.
std::vector<double> crossings(const Trajectory& tr, const std::string& x, const std::string& xdot, double level = 0.0,
                              const std::function<double(std::size_t, const std::string&)>& get = nullptr) {
  auto value = [&](std::size_t i, const std::string& c) { return get ? get(i, c) : tr.at(i, c); };
  std::vector<double> out;
  for (std::size_t i = 0; i + 1 < tr.size(); ++i) {
    const double t0 = tr.t(i), t1 = tr.t(i + 1), h = t1 - t0;
    if (!(h > 0)) continue;
    const double y0 = value(i, x) - level, y1 = value(i + 1, x) - level;
    const double d0 = value(i, xdot) * h, d1 = value(i + 1, xdot) * h;
    if ((y0 > 0) == (y1 > 0) || y0 == 0) continue;
    auto hermite = [&](double s) {
      const double s2 = s * s, s3 = s2 * s;
      return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * d1;
    };
    double lo = 0, hi = 1;
    for (int k = 0; k < 80; ++k) {
      const double mid = 0.5 * (lo + hi);
      ((hermite(mid) > 0) == (y0 > 0) ? lo : hi) = mid;
    }
    out.push_back(t0 + h * 0.5 * (lo + hi));
  }
  return out;
}

// Mean period from a run of crossings: consecutive ones are half a period apart for an
// oscillation symmetric about the level.
double period_from(const std::vector<double>& c) {
  if (c.size() < 3) throw std::runtime_error("too few crossings to measure a period");
  return 2.0 * (c.back() - c.front()) / static_cast<double>(c.size() - 1);
}

// Complete elliptic integral of the first kind, K(k) = pi / (2 AGM(1, sqrt(1 - k^2))).
double elliptic_k(double k) {
  double a = 1.0, b = std::sqrt(1.0 - k * k);
  for (int i = 0; i < 40; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return M_PI / (2.0 * a);
}

// The CoM's vertical velocity on the first row after the take-off.
double com_vy_after_takeoff(const Trajectory& tr) {
  for (std::size_t i = 0; i < tr.size(); ++i)
    if (tr.phase[i] == "flight" || tr.phase[i] == "rigid_flight") return tr.at(i, "com_vy");
  return kNaN;
}

const EventRecord* find_event(const Result& r, const std::string& name) {
  for (const auto& e : r.events)
    if (e.name == name) return &e;
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// Synthetic models

// A compound pendulum: the foot is the pivot, d above the CoM in the body frame; the body
// hangs below the ground (no outline) and starts at rest at angle theta0.
struct Pendulum {
  double mass = 0.8, inertia = 0.012, d = 0.25, g = 9.81;
  double inertia_pivot() const { return inertia + mass * d * d; }
  double small_angle_period() const { return 2 * M_PI * std::sqrt(inertia_pivot() / (mass * g * d)); }
  double exact_period(double theta0) const {
    return 4 * std::sqrt(inertia_pivot() / (mass * g * d)) * elliptic_k(std::sin(theta0 / 2));
  }
  json document(double theta0, double t_max, double rtol) const {
    return {{"name", "pendulum"},
            {"gravity", g},
            {"bodies", json::array({{{"name", "bob"}, {"mass", mass}, {"inertia", inertia}, {"com", {0.0, 0.0}},
                                     {"angle", theta0}, {"points", {{"pivot", {0.0, d}}}}}})},
            {"ground", {{"foot", "bob.pivot"}, {"mu", 100.0}, {"foot_x", 0.3}}},
            {"solver", {{"rtol", rtol}, {"atol_position", rtol * 1e-2}, {"atol_velocity", rtol * 1e-2}, {"t_max", t_max}}},
            {"outputs", {{"trajectory_step", 0.002}}}};
  }
};

// A torsion oscillator without gravity: a base pinned at its CoM (the foot) and an arm on a
// revolute joint at the same point, both free to turn about it, with a torsion spring
// between them. Both CoMs sit on the pivot, so the pin carries no force and the relative
// angle q oscillates with omega^2 = k (1/I_arm + 1/I_base) whatever the amplitude.
struct Torsion {
  double m_base = 0.5, I_base = 2e-3, m_arm = 0.2, I_arm = 5e-4, k = 0.8, rest = 0.3;
  double omega() const { return std::sqrt(k * (1 / I_arm + 1 / I_base)); }
  double period() const { return 2 * M_PI / omega(); }
  json document(double amplitude, double t_max, double rtol) const {
    return {{"name", "torsion oscillator"},
            {"gravity", 0.0},
            {"bodies", json::array({{{"name", "base"}, {"mass", m_base}, {"inertia", I_base}, {"com", {0.0, 0.0}},
                                     {"angle", 0.2}, {"points", {{"pivot", {0.0, 0.0}}}}},
                                    {{"name", "arm"}, {"mass", m_arm}, {"inertia", I_arm}, {"com", {0.0, 0.0}},
                                     {"points", {{"pivot", {0.0, 0.0}}, {"tip", {0.1, 0.0}}}}}})},
            {"joints", json::array({{{"name", "hinge"}, {"parent", "base"}, {"child", "arm"}, {"parent_point", "pivot"},
                                     {"child_point", "pivot"}, {"angle", rest + amplitude}}})},
            {"torsion_springs", json::array({{{"name", "spring"}, {"joint", "hinge"}, {"stiffness", k}, {"rest_angle", rest}}})},
            {"ground", {{"foot", "base.pivot"}}},
            {"solver", {{"rtol", rtol}, {"atol_position", rtol * 1e-2}, {"atol_velocity", rtol * 1e-2}, {"t_max", t_max}}},
            {"outputs", {{"trajectory_step", 0.002}}}};
  }
};

// Largest |E - E0| over the trajectory, and the energy that sloshes (largest kinetic energy).
struct EnergyCheck {
  double variation = 0, kinetic_max = 0;
};
EnergyCheck energy_check(const Model& m, const Trajectory& tr) {
  EnergyCheck e;
  const double E0 = tr.at(0, "energy");
  Eigen::VectorXd q, v;
  for (std::size_t i = 0; i < tr.size(); ++i) {
    e.variation = std::max(e.variation, std::abs(tr.at(i, "energy") - E0));
    state_of(m, tr, i, q, v);
    e.kinetic_max = std::max(e.kinetic_max, energy(m, q, v).kinetic);
  }
  return e;
}

TEST(Simulate, PendulumSmallAnglePeriod) {
  const Pendulum p;
  const double theta0 = 0.01;  // finite-amplitude correction theta0^2 / 16 = 6e-6
  const Model m = model_from(p.document(theta0, 6.0, 1e-8));
  const RunOutput run = run_with_trajectory(m);
  EXPECT_EQ(run.result.status, Status::no_takeoff) << run.result.message;  // hangs on its pin until t_max
  const auto c = crossings(run.trajectory, "bob.theta", "bob.omega");
  ASSERT_GE(c.size(), 8u);
  const double T = period_from(c);
  const double error = std::abs(T / p.small_angle_period() - 1);
  RecordProperty("relative_period_error", format_number(error));
  EXPECT_LT(error, 1e-4) << "T = " << T << ", 2 pi sqrt(I_pivot / (m g d)) = " << p.small_angle_period();
  // The crossings are evenly spaced (no drift of the period).
  for (std::size_t i = 1; i + 1 < c.size(); ++i) EXPECT_NEAR(c[i + 1] - c[i], T / 2, 1e-6 * T);
}

TEST(Simulate, PendulumLargeAmplitudePeriodMatchesTheEllipticIntegral) {
  const Pendulum p;
  const double theta0 = 1.2;
  const Model m = model_from(p.document(theta0, 6.0, 1e-10));
  const RunOutput run = run_with_trajectory(m);
  EXPECT_EQ(run.result.status, Status::no_takeoff) << run.result.message;
  const auto c = crossings(run.trajectory, "bob.theta", "bob.omega");
  ASSERT_GE(c.size(), 6u);
  const double T = period_from(c);
  const double error = std::abs(T / p.exact_period(theta0) - 1);
  RecordProperty("relative_period_error", format_number(error));
  EXPECT_LT(error, 1e-7) << "T = " << T << ", exact " << p.exact_period(theta0);
  // The amplitude neither grows nor decays: |theta| reaches theta0 and never exceeds it.
  double widest = 0;
  for (std::size_t i = 0; i < run.trajectory.size(); ++i) widest = std::max(widest, std::abs(run.trajectory.at(i, "bob.theta")));
  EXPECT_LT(widest, theta0 + 1e-9);
  EXPECT_GT(widest, theta0 - 1e-4);
}

TEST(Simulate, PendulumConservesEnergy) {
  const Pendulum p;
  // Neither CVODE method is symplectic: the energy error grows like (steps x rtol), ~1e-8
  // relative per period at rtol 1e-10 with BDF. Two periods at rtol 1e-12 stay inside 1e-9.
  const Model m = model_from(p.document(1.0, 2.0 * p.exact_period(1.0), 1e-12));
  const RunOutput run = run_with_trajectory(m);
  const EnergyCheck e = energy_check(m, run.trajectory);
  ASSERT_GT(e.kinetic_max, 0.1 * p.mass * p.g * p.d * (1 - std::cos(1.0)));
  RecordProperty("relative_energy_variation", format_number(e.variation / e.kinetic_max));
  EXPECT_LT(e.variation, 1e-9 * e.kinetic_max);
  EXPECT_LT(run.result.energy_drift, 1e-9 * e.kinetic_max);
  EXPECT_EQ(run.result.energy_dissipated, 0.0);
  // The pivot never moves.
  for (std::size_t i = 0; i < run.trajectory.size(); ++i) {
    EXPECT_NEAR(run.trajectory.at(i, "bob.pivot.x"), 0.3, 1e-9);
    EXPECT_NEAR(run.trajectory.at(i, "bob.pivot.y"), 0.0, 1e-9);
  }
}

TEST(Simulate, TorsionOscillatorPeriodWithoutGravity) {
  const Torsion o;
  const Model m = model_from(o.document(0.5, 2.0, 1e-8));
  const RunOutput run = run_with_trajectory(m);
  EXPECT_EQ(run.result.status, Status::no_takeoff) << run.result.message;
  // q = theta_arm - theta_base; its rate from the two omegas.
  const Trajectory& tr = run.trajectory;
  auto rel = [&](std::size_t i, const std::string& col) {
    if (col == "q") return tr.at(i, "arm.theta") - tr.at(i, "base.theta");
    return tr.at(i, "arm.omega") - tr.at(i, "base.omega");
  };
  const auto c = crossings(tr, "q", "qdot", o.rest, rel);
  ASSERT_GE(c.size(), 8u);
  const double T = period_from(c);
  const double error = std::abs(T / o.period() - 1);
  RecordProperty("relative_period_error", format_number(error));
  EXPECT_LT(error, 1e-4) << "T = " << T << ", 2 pi / sqrt(k (1/I_arm + 1/I_base)) = " << o.period();
  // Angular momentum about the pivot stays zero: I_arm omega_arm + I_base omega_base = 0.
  for (std::size_t i = 0; i < tr.size(); ++i)
    EXPECT_NEAR(o.I_arm * tr.at(i, "arm.omega") + o.I_base * tr.at(i, "base.omega"), 0.0, 1e-12);
}

TEST(Simulate, TorsionOscillatorConservesEnergy) {
  const Torsion o;
  const double amplitude = 0.5;
  const Model m = model_from(o.document(amplitude, 3.5 * o.period(), 1e-13));  // see PendulumConservesEnergy
  const RunOutput run = run_with_trajectory(m);
  const EnergyCheck e = energy_check(m, run.trajectory);
  const double E = 0.5 * o.k * amplitude * amplitude;
  EXPECT_NEAR(run.trajectory.at(0, "energy"), E, 1e-15);
  EXPECT_NEAR(e.kinetic_max, E, 1e-3 * E);  // all of it turns kinetic at q = rest
  RecordProperty("relative_energy_variation", format_number(e.variation / E));
  EXPECT_LT(e.variation, 1e-9 * E);
  EXPECT_LT(run.result.energy_drift, 1e-9 * E);
}


// A stop the torsion oscillator's swing passes by a hair: q = rest + A cos(omega t) reaches
// rest - A at T/2, and a stop at rest - A + delta is beyond q only for a window of
// 2 sqrt(2 delta / A) / omega around it, far shorter than a step. CVODE sees no sign change
// of the distance at any step's end; the closest-approach root function finds the minimum,
// and the crossing before it is located near the closed-form time acos(delta / A - 1) / omega.
// A grazing crossing's time is ill-conditioned: q's rate there is only A omega^2 window / 2
// (3e-3 rad/s), so the interpolant's ~2e-9 rad error within an 80-step run's 1.3 ms steps
// moves it by ~7e-7 s (measured; with 1e-6 s steps it is 3e-11 s from the closed form). The
// hit must fall inside the window, before the lowest point. With the stop a hair beyond the
// swing instead, nothing happens.
struct GrazedStop {
  Torsion o;
  double amplitude = 0.5;
  Model model(double delta) const {
    json doc = o.document(amplitude, 0.1, 1e-10);
    doc["stops"] = json::array({{{"name", "limit"}, {"joint", "hinge"}, {"min", o.rest - amplitude + delta}, {"lock", true}}});
    return model_from(doc);
  }
};

TEST(Simulate, AStopTheSwingPassesByAHairIsHitAtItsClosedFormTime) {
  const GrazedStop g;
  const double delta = 1e-8 * g.amplitude;
  const Result r = simulate(g.model(delta));
  ASSERT_EQ(r.status, Status::no_takeoff) << r.message;
  const double t_hit = std::acos(delta / g.amplitude - 1) / g.o.omega();
  const double window = 2 * std::sqrt(2 * delta / g.amplitude) / g.o.omega();
  const double mean_step = 0.1 / static_cast<double>(r.steps);
  EXPECT_GT(mean_step, 10 * window) << "the steps must be far longer than the window for the test to mean anything";
  const auto hit = std::find_if(r.events.begin(), r.events.end(), [](const EventRecord& e) { return e.name == "stop:limit"; });
  ASSERT_NE(hit, r.events.end()) << "the stop was grazed and missed";
  EXPECT_NEAR(hit->t, t_hit, 1e-6);
  const double t_lowest = M_PI / g.o.omega();
  EXPECT_GT(hit->t, t_lowest - window / 2);
  EXPECT_LT(hit->t, t_lowest);
}

TEST(Simulate, AStopTheSwingMissesByAHairIsNotHit) {
  const GrazedStop g;
  const Result r = simulate(g.model(-1e-8 * g.amplitude));
  ASSERT_EQ(r.status, Status::no_takeoff) << r.message;
  for (const EventRecord& e : r.events) EXPECT_NE(e.name, "stop:limit") << "at t = " << e.t;
}

// The prototype at 2550 N/m is such a case: its module comes back to phi0 and passes it by a
// hair within a few microseconds. Whatever the step size, it relocks, and the jump ends the
// same to the convergence the results promise (omega_final within 1e-6 rad/s). The relock
// time is as ill-conditioned as any grazing crossing's: measured on this fit, 6.4e-8 s
// between the default steps and 2 us ones (which agree with 0.2 us ones to 2e-10 s), and
// omega_final 3e-7 rad/s apart.
TEST(Simulate, ARelockByAHairIsFoundWhateverTheSteps) {
  json doc = test::prototype_document();
  doc["epj"]["stiffness"] = 2550.0;
  const Result coarse = simulate(model_from(doc));
  doc["solver"]["max_step"] = 2e-6;
  const Result fine = simulate(model_from(doc));
  ASSERT_EQ(coarse.status, Status::ok) << coarse.message;
  ASSERT_EQ(fine.status, Status::ok) << fine.message;
  EXPECT_GT(fine.steps, 10 * coarse.steps) << "the fine run must take far smaller steps";
  EXPECT_NEAR(coarse.t_relock, fine.t_relock, 1e-6);
  EXPECT_NEAR(coarse.omega_final, fine.omega_final, 1e-6);
}

// A pinned foot must stay inside its friction cone; when the cone is already violated at the
// start (a pendulum released far out on a slippery pin) the run must end at once as a slip,
// not carry on with a foot the ground cannot hold.
TEST(Simulate, FrictionConeViolatedAtTheStartIsASlip) {
  const Pendulum p;
  const double theta0 = 0.8;
  // Pin force at release (omega = 0): m a_com + m g, with a_com = alpha perp(r).
  const Vec2 r = rotate(theta0, Vec2(0.0, -p.d));
  const double alpha = -p.mass * p.g * p.d * std::sin(theta0) / p.inertia_pivot();
  const Vec2 pin = p.mass * alpha * perp(r) + Vec2(0.0, p.mass * p.g);
  ASSERT_GT(pin.y(), 0);
  const double mu = 0.5 * std::abs(pin.x()) / pin.y();  // half the friction the start needs
  json doc = p.document(theta0, 1.0, 1e-8);
  doc["ground"]["mu"] = mu;
  const Model m = model_from(doc);
  const RunOutput run = run_with_trajectory(m);
  EXPECT_EQ(run.result.status, Status::slip) << run.result.message;
  ASSERT_FALSE(run.result.events.empty());
  EXPECT_EQ(run.result.events.back().name, "slip");
  EXPECT_EQ(run.result.events.back().t, 0.0) << "the friction cone is violated from t = 0";
}

// A box standing on its foot, its bottom right corner, tilted back by theta0 with its CoM
// still left of the foot: it falls forward about the foot as an inverted compound pendulum
// until its bottom left corner, 0.2 m from the foot, touches down at theta = 0.
struct TippingBox {
  double mass = 2.0, inertia = 0.05, g = 9.81, theta0 = -0.3;
  Vec2 com_from_foot{-0.1, 0.05};
  json document(double t_max) const {
    return {{"name", "tipping box"},
            {"gravity", g},
            {"bodies", json::array({{{"name", "box"}, {"mass", mass}, {"inertia", inertia}, {"com", {0.0, 0.0}},
                                     {"angle", theta0}, {"points", {{"foot", {0.1, -0.05}}}},
                                     {"outline", {{-0.1, -0.05}, {0.1, -0.05}, {0.1, 0.05}, {0.0, 0.06}, {-0.1, 0.05}}}}})},
            {"ground", {{"foot", "box.foot"}, {"mu", 100.0}}},
            {"solver", {{"t_max", t_max}}}};
  }
};

// The corner shares its root function with the body's other outline points
// (list_root_slots); the touch must still come at the pendulum's time,
//   t = int_theta0^0 dtheta / sqrt(2 (V(theta0) - V(theta)) / I_foot),
// and the plastic impact there moves the pivot to the corner: the foot's impulse would pull.
TEST(Simulate, ATippingBoxTouchesDownWithItsCornerAtThePendulumsTime) {
  const TippingBox box;
  const double mass = box.mass, g = box.g, theta0 = box.theta0;
  const Vec2 com_from_foot = box.com_from_foot;
  const Model m = model_from(box.document(0.2));
  ASSERT_EQ(m.contacts.size(), 4u);  // the bottom right corner is the foot
  const Result r = simulate(m);
  const double inertia_foot = box.inertia + mass * com_from_foot.squaredNorm();
  auto potential = [&](double theta) { return mass * g * rotate(theta, com_from_foot).y(); };
  // theta = theta0 + u^2 takes the integrable 1/sqrt singularity at the start away; Simpson's rule.
  const int n = 2000;
  const double u_end = std::sqrt(-theta0), du = u_end / n;
  const double slope = mass * g * rotate(theta0, com_from_foot).x();  // dV/dtheta at theta0: < 0, the box falls forward
  ASSERT_LT(slope, 0);
  auto integrand = [&](double u) {
    if (u == 0) return 2 / std::sqrt(-2 * slope / inertia_foot);
    return 2 * u / std::sqrt(2 * (potential(theta0) - potential(theta0 + u * u)) / inertia_foot);
  };
  double t_touch = integrand(0) + integrand(u_end);
  for (int i = 1; i < n; ++i) t_touch += (i % 2 ? 4 : 2) * integrand(i * du);
  t_touch *= du / 3;
  ASSERT_GE(r.events.size(), 3u);
  EXPECT_EQ(r.events[1].name, "touch:box.outline[0]");
  EXPECT_NEAR(r.events[1].t, t_touch, 2e-9);  // 2.6e-10 s at the default tolerances
  RecordProperty("touch_time_error", format_number(r.events[1].t - t_touch));
  EXPECT_EQ(r.events[2].name, "foot_lift");
  EXPECT_EQ(r.events[2].t, r.events[1].t);
}

// The same box rocks between its foot and its corner, each plastic impact handing the load
// to the other (the one left behind would pull), with ever smaller swings: infinitely many
// impacts in a finite time. Once a swing no longer lifts a point kArmDistance clear, the
// touch keeps both down (settle) and the box rests on its bottom edge, having dissipated its
// fall from the CoM's height at the start to 5 cm.
TEST(Simulate, ARockingBoxComesToRestOnItsEdge) {
  const TippingBox box;
  const Model m = model_from(box.document(2.0));
  const Result r = simulate(m);
  EXPECT_EQ(r.status, Status::no_takeoff) << r.message;
  EXPECT_NE(r.message.find("jammed"), std::string::npos) << r.message;
  EXPECT_LT(r.events.size(), 40u) << "chatter: the last event is " << r.events.back().name << " at " << r.events.back().t;
  EXPECT_LT(r.events.back().t, 0.5);
  const double fall = rotate(box.theta0, box.com_from_foot).y() - 0.05;
  EXPECT_NEAR(r.energy_dissipated, box.mass * box.g * fall, 1e-6);
  RecordProperty("dissipated_minus_fall", format_number(r.energy_dissipated - box.mass * box.g * fall));
}

// Without gravity a rigid flight rises for ever: there is no apex, and every event must still
// be a finite time inside the run. A base pinned at its CoM flings an arm round on a torsion
// spring until a locking stop turns the pair rigid; the lock's impulse would pull on the foot,
// so the pair flies off.
TEST(Simulate, ZeroGravityFlightHasNoApex) {
  const json doc = {
      {"name", "zero-gravity flinger"},
      {"gravity", 0.0},
      {"bodies", json::array({{{"name", "base"}, {"mass", 0.5}, {"inertia", 2e-3}, {"com", {0.0, 0.0}}, {"angle", 0.0},
                               {"points", {{"pivot", {0.0, 0.0}}}}},
                              {{"name", "arm"}, {"mass", 0.2}, {"inertia", 5e-4}, {"com", {0.1, 0.0}},
                               {"points", {{"pivot", {0.0, 0.0}}}}}})},
      {"joints", json::array({{{"name", "hinge"}, {"parent", "base"}, {"child", "arm"}, {"parent_point", "pivot"},
                               {"child_point", "pivot"}, {"angle", -0.8}}})},
      {"torsion_springs", json::array({{{"name", "spring"}, {"joint", "hinge"}, {"stiffness", 0.8}, {"rest_angle", 1.0}}})},
      {"stops", json::array({{{"name", "lock"}, {"joint", "hinge"}, {"max", -0.1}, {"lock", true}}})},
      {"ground", {{"foot", "base.pivot"}, {"mu", 1e6}}},
      {"solver", {{"t_max", 0.5}}}};
  const Model m = model_from(doc);
  const RunOutput run = run_with_trajectory(m);
  const Result& r = run.result;
  std::string events;
  for (const auto& e : r.events) events += " " + e.name + "@" + format_number(e.t);
  SCOPED_TRACE(events);
  ASSERT_NE(find_event(r, "takeoff"), nullptr) << "the model should fly off";
  ASSERT_NE(find_event(r, "rigid"), nullptr);
  EXPECT_GT(com_vy_after_takeoff(run.trajectory), 0.0);
  EXPECT_EQ(find_event(r, "apex"), nullptr) << "no apex without gravity";
  EXPECT_EQ(r.t_apex, m.solver.t_max) << "the highest point of a flight still rising at t_max is its end";
  for (std::size_t i = 0; i < r.events.size(); ++i) {
    EXPECT_TRUE(std::isfinite(r.events[i].t)) << r.events[i].name;
    EXPECT_LE(r.events[i].t, m.solver.t_max) << r.events[i].name;
    if (i > 0) {
      EXPECT_LE(r.events[i - 1].t, r.events[i].t);
    }
  }
  EXPECT_EQ(r.status, Status::timeout) << r.message;
  // Still rising at t_max: the highest point of the run is its end (the last sample is within
  // one trajectory step of it).
  EXPECT_TRUE(std::isfinite(r.jump_height));
  const Trajectory& tr = run.trajectory;
  const double last_y = tr.at(tr.size() - 1, "com_y"), vy = tr.at(tr.size() - 1, "com_vy");
  EXPECT_GE(r.apex_height, last_y);
  EXPECT_LE(r.apex_height, last_y + 1.01 * m.outputs.trajectory_step * vy);
}

// ---------------------------------------------------------------------------------------------
// The prototype under overrides. Each variant is run once (cached); every test checks
// invariants that hold for any tuning.

// Adams needs tolerances 10 to 100x tighter than Dormand-Prince's for the same accuracy
// (SolverSettings): the document's, 100x tighter.
json with_adams_tolerances(json doc) {
  for (const char* key : {"rtol", "atol_position", "atol_velocity"}) doc["solver"][key] = 0.01 * doc["solver"][key].get<double>();
  return doc;
}

struct Variant {
  std::string name;
  std::function<bool(json&)> apply;  // false: the override does not apply to this model
};

const json& open_landing_prototype();

// A stop on the EPJ's joint ("epj") at `opening` rad beyond phi0, on its opening side, in place
// of any the model has.
json with_opening_stop(json doc, double opening) {
  doc = test::without_opening_stops(std::move(doc));
  const bool clockwise = doc["epj"]["opens"] == "clockwise";
  doc["stops"].push_back({{"name", "epj_opening"}, {"joint", "epj"}, {clockwise ? "min" : "max", clockwise ? -opening : opening},
                          {"lock", false}});
  return doc;
}

bool scale_stiffness(json& doc, double factor) {
  if (!doc.contains("epj")) return false;
  apply_override(doc, parse_override("/epj/stiffness=" + json(doc["epj"]["stiffness"].get<double>() * factor).dump(), "prototype"),
                 "prototype");
  return true;
}

const std::vector<Variant>& variants() {
  static const std::vector<Variant> v = {
      {"as_configured", [](json&) { return true; }},
      {"epj_disabled",
       [](json& d) {
         if (!d.contains("epj")) return false;
         apply_override(d, parse_override("/epj/enabled=false", "prototype"), "prototype");
         return true;
       }},
      {"stiffness_x0_5", [](json& d) { return scale_stiffness(d, 0.5); }},
      {"stiffness_x1_2", [](json& d) { return scale_stiffness(d, 1.2); }},
      // A grippy ground, so that the take-off and flight paths are exercised whatever the
      // tuning does to the friction the stance needs.
      {"high_friction",
       [](json& d) {
         d["ground"]["mu"] = 20.0;
         return true;
       }},
      // The spring of the open_landing variant, with a stop 0.5 rad into the opening that the
      // module reaches in the air and rests on: the flight from there is rigid.
      {"opening_stop",
       [](json& d) {
         if (!d.contains("epj")) return false;
         d = with_opening_stop(open_landing_prototype(), 0.5);
         return true;
       }},
      {"epj_disabled_high_friction",
       [](json& d) {
         if (!d.contains("epj")) return false;
         apply_override(d, parse_override("/epj/enabled=false", "prototype"), "prototype");
         d["ground"]["mu"] = 20.0;
         return true;
       }},
  };
  return v;
}

struct PrototypeRun {
  bool defined = false;
  std::shared_ptr<const Model> model;
  RunOutput out;
};

// A variant under one integration method: every test of the suite runs under each.
struct PrototypeCase {
  std::string variant, method;
  std::string name() const { return variant + "_" + method; }
};

const PrototypeRun& prototype_run(const PrototypeCase& c, double tolerance_scale = 1.0) {
  static std::map<std::tuple<std::string, std::string, double>, PrototypeRun> cache;
  const auto key = std::make_tuple(c.variant, c.method, tolerance_scale);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  PrototypeRun pr;
  json doc = test::prototype_document();
  for (const Variant& v : variants())
    if (v.name == c.variant) pr.defined = v.apply(doc);
  doc["solver"]["method"] = c.method;
  if (c.method == "adams") doc = with_adams_tolerances(std::move(doc));
  if (pr.defined) {
    pr.model = std::make_shared<const Model>(model_from(doc, "prototype[" + c.name() + "]"));
    pr.out = run_with_trajectory(*pr.model, tolerance_scale);
  }
  return cache.emplace(key, std::move(pr)).first->second;
}


bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// Rows sampled just before a reset (the next row has the same time) show the state under the
// old constraint set; every other row is a state the run actually continued from.
bool pre_reset(const Trajectory& tr, std::size_t i) { return i + 1 < tr.size() && tr.t(i + 1) == tr.t(i); }

class Prototype : public ::testing::TestWithParam<PrototypeCase> {
 protected:
  void SetUp() override {
    run_ = &prototype_run(GetParam());
    if (!run_->defined) GTEST_SKIP() << "variant " << GetParam().variant << " does not apply to this prototype";
  }
  const Model& model() const { return *run_->model; }
  const Result& result() const { return run_->out.result; }
  const Trajectory& trajectory() const { return run_->out.trajectory; }
  std::string describe() const {
    std::string s = "status " + std::string(status_name(result().status)) + " (" + result().message + "), events:";
    for (const auto& e : result().events) s += " " + e.name + "@" + format_number(e.t);
    return s;
  }
  const PrototypeRun* run_ = nullptr;
};

TEST_P(Prototype, RunsToAPhysicalEnd) {
  EXPECT_NE(result().status, Status::solver_failure) << describe();
  ASSERT_GE(trajectory().size(), 2u);
  for (std::size_t i = 0; i < trajectory().size(); ++i)
    for (std::size_t c = 2; c < trajectory().names.size(); ++c) {
      if (trajectory().names[c] == "phi" && !model().has_epj()) continue;  // NaN without an EPJ
      ASSERT_TRUE(std::isfinite(trajectory().rows[i][c])) << trajectory().names[c] << " at row " << i;
    }
}

TEST_P(Prototype, EventsAreOrdered) {
  const Result& r = result();
  SCOPED_TRACE(describe());
  ASSERT_FALSE(r.events.empty());
  EXPECT_EQ(r.events.front().name, "start");
  EXPECT_EQ(r.events.front().t, 0.0);
  for (std::size_t i = 1; i < r.events.size(); ++i) {
    EXPECT_LE(r.events[i - 1].t, r.events[i].t) << r.events[i - 1].name << " then " << r.events[i].name;
    EXPECT_NE(r.events[i].name, "start");
  }
  for (const auto& e : r.events) {
    EXPECT_TRUE(std::isfinite(e.t)) << e.name;
    EXPECT_LE(e.t, model().solver.t_max) << e.name;
  }
  auto index_of = [&](const std::string& name) -> long {
    for (std::size_t i = 0; i < r.events.size(); ++i)
      if (r.events[i].name == name) return static_cast<long>(i);
    return -1;
  };
  auto count = [&](const std::string& prefix) {
    long n = 0;
    for (const auto& e : r.events) n += starts_with(e.name, prefix);
    return n;
  };
  long land = -1;
  for (std::size_t i = 0; i < r.events.size(); ++i)
    if (starts_with(r.events[i].name, "land:")) land = static_cast<long>(i);
  const long release = index_of("epj_release"), open = index_of("epj_open"), relock = index_of("epj_relock");
  const long takeoff = index_of("takeoff"), rigid = index_of("rigid"), apex = index_of("apex");
  // The EPJ goes shut -> release -> open -> relock, each once at most.
  EXPECT_LE(count("epj_release"), 1);
  EXPECT_LE(count("epj_relock"), 1);
  if (open >= 0) {
    EXPECT_GE(release, 0) << "epj_open without a release";
    EXPECT_LE(release, open);
  }
  if (relock >= 0) {
    EXPECT_GE(release, 0) << "relock without a release";
    EXPECT_LT(release, relock);
    EXPECT_LT(open, relock);
    EXPECT_GE(open, 0);
  }
  if (!model().has_epj() || !model().epj.enabled) {
    EXPECT_EQ(count("epj_"), 0);
  }
  // Ground: one take-off, one landing, in that order; apex and rigid flight between them.
  EXPECT_LE(count("takeoff"), 1);
  EXPECT_LE(count("land:"), 1);
  EXPECT_LE(count("rigid"), 1);
  if (land >= 0) {
    EXPECT_GE(takeoff, 0) << "landing without a take-off";
    EXPECT_LT(takeoff, land);
    EXPECT_EQ(land, static_cast<long>(r.events.size()) - 1) << "the landing ends the run";
  }
  if (rigid >= 0) {
    EXPECT_GE(takeoff, 0) << "rigid flight without a take-off";
    EXPECT_LT(takeoff, rigid);
  }
  if (apex >= 0) {
    EXPECT_GE(takeoff, 0);
    EXPECT_LT(takeoff, apex);
    if (land >= 0) {
      EXPECT_LT(apex, land);
    }
  }
  if (takeoff >= 0) {
    const long foot_lift = index_of("foot_lift");
    EXPECT_GE(foot_lift, 0) << "take-off with the foot still pinned";
    EXPECT_LE(foot_lift, takeoff);
  }
  if (index_of("slip") >= 0) {
    EXPECT_EQ(r.status, Status::slip);
    EXPECT_EQ(r.events.back().name, "slip");
  }
  // The result's times are the events' times.
  auto same_time = [&](double field, long idx, const char* what) {
    if (idx < 0) EXPECT_TRUE(std::isnan(field)) << what;
    else EXPECT_EQ(field, r.events[idx].t) << what;
  };
  same_time(r.t_release, release, "t_release");
  same_time(r.t_relock, relock, "t_relock");
  same_time(r.t_takeoff, takeoff, "t_takeoff");
  same_time(r.t_land, land, "t_land");
  if (r.status == Status::ok) {
    EXPECT_GE(land, 0) << "status ok without a landing";
    EXPECT_TRUE(std::isfinite(r.omega_final));
  }
}

TEST_P(Prototype, ConstraintsStayClosed) {
  const Model& m = model();
  const Trajectory& tr = trajectory();
  SCOPED_TRACE(describe());
  EXPECT_LT(result().max_constraint_residual, 1e-9);
  const double tol = 1e-9;
  // Joint closure recomputed from the body coordinates (every joint, the EPJ's among them).
  Eigen::VectorXd q, v;
  double worst_joint = 0, worst_named = 0, worst_coupling = 0, worst_foot = 0;
  // The named points that are joint points on both sides (hip, knee, ...), and the EPJ's O
  // (the module's origin) against the body's O = (joint_x, joint_y).
  struct Pair {
    std::string a, b;  // column prefixes "body.point"
  };
  std::vector<Pair> named;
  auto named_at = [&](int body, const Vec2& com_relative) -> std::string {
    const Body& bd = m.bodies[body];
    for (const auto& p : bd.points)
      if ((p.local - bd.com - com_relative).norm() < 1e-12) return bd.name + "." + p.name;
    return "";
  };
  for (const Joint& j : m.joints) {
    const std::string a = named_at(j.parent, j.parent_point), b = named_at(j.child, j.child_point);
    if (!a.empty() && !b.empty()) named.push_back({a, b});
  }
  const Joint* epj = m.has_epj() ? &m.joints[m.epj_joint] : nullptr;
  const std::string module_O = epj ? named_at(epj->child, epj->child_point) : "";
  std::size_t stance_rows = 0;
  for (std::size_t i = 0; i < tr.size(); ++i) {
    state_of(m, tr, i, q, v);
    for (const Joint& j : m.joints)
      worst_joint = std::max(worst_joint, (world_point(q, j.parent, j.parent_point) - world_point(q, j.child, j.child_point)).norm());
    for (const Pair& p : named)
      worst_named = std::max(worst_named, std::hypot(tr.at(i, p.a + ".x") - tr.at(i, p.b + ".x"), tr.at(i, p.a + ".y") - tr.at(i, p.b + ".y")));
    if (!module_O.empty()) {
      const Vec2 O = world_point(q, epj->parent, epj->parent_point);
      worst_named = std::max(worst_named, std::hypot(O.x() - tr.at(i, module_O + ".x"), O.y() - tr.at(i, module_O + ".y")));
    }
    for (const Coupling& c : m.couplings)
      worst_coupling = std::max(worst_coupling, std::abs(joint_angle(m, q, c.joint) - c.ratio * joint_angle(m, q, c.driver) - c.offset));
    if (tr.phase[i] == "stance") {
      ++stance_rows;
      const Vec2 foot = world_point(q, m.foot.point.body, m.foot.point.local);
      worst_foot = std::max(worst_foot, (foot - Vec2(m.ground_x_foot, 0.0)).norm());
    }
    // The named-point columns are the body coordinates' points.
    for (std::size_t b = 0; b < m.bodies.size(); ++b)
      for (const auto& p : m.bodies[b].points) {
        const Vec2 w = world_point(q, static_cast<int>(b), p.local - m.bodies[b].com);
        const std::string c = m.bodies[b].name + "." + p.name;
        ASSERT_NEAR(tr.at(i, c + ".x"), w.x(), 1e-12) << c << " row " << i;
        ASSERT_NEAR(tr.at(i, c + ".y"), w.y(), 1e-12) << c << " row " << i;
      }
  }
  RecordProperty("worst_joint_gap_m", format_number(worst_joint));
  EXPECT_LT(worst_joint, tol);
  EXPECT_LT(worst_named, tol);
  EXPECT_LT(worst_coupling, tol);
  if (stance_rows == 0 && !tr.phase.empty()) ADD_FAILURE() << "no stance rows at all";
  EXPECT_LT(worst_foot, tol) << "the pinned foot moved (first stance, foot_x = " << m.ground_x_foot << ")";
}

TEST_P(Prototype, LocksHold) {
  // While the EPJ is shut, phi = phi0; once a locking stop is hit, its joint stays at the limit.
  const Model& m = model();
  const Trajectory& tr = trajectory();
  const Result& r = result();
  SCOPED_TRACE(describe());
  Eigen::VectorXd q, v;
  if (m.has_epj()) {
    const EventRecord* release = find_event(r, "epj_release");
    const EventRecord* relock = find_event(r, "epj_relock");
    for (std::size_t i = 0; i < tr.size(); ++i) {
      const double t = tr.t(i);
      const bool shut = !release || t < release->t || (t == release->t && pre_reset(tr, i));
      const bool relocked = relock && (t > relock->t || (t == relock->t && !pre_reset(tr, i)));
      if (shut || relocked) ASSERT_NEAR(tr.at(i, "phi"), m.epj.phi0, 1e-9) << "row " << i << " t = " << t;
      else ASSERT_GE(tr.at(i, "phi"), m.epj.phi0 - 1e-8) << "the EPJ opened below its stop, row " << i;
    }
  }
  for (std::size_t s = 0; s < m.stops.size(); ++s) {
    const JointStop& st = m.stops[s];
    const EventRecord* hit = find_event(r, "stop:" + st.name);
    for (std::size_t i = 0; i < tr.size(); ++i) {
      state_of(m, tr, i, q, v);
      const double qj = joint_angle(m, q, st.joint);
      ASSERT_GE(st.side * (st.limit - qj), -1e-8) << "beyond the stop " << st.name << " at row " << i;
      if (st.lock && hit && (tr.t(i) > hit->t || (tr.t(i) == hit->t && !pre_reset(tr, i)))) {
        ASSERT_NEAR(qj, st.limit, 1e-9) << st.name << " locked, row " << i;
      }
    }
  }
}

TEST_P(Prototype, GroundReactionStaysInTheFrictionCone) {
  const Model& m = model();
  const Trajectory& tr = trajectory();
  SCOPED_TRACE(describe());
  double weight = m.total_mass() * std::max(m.gravity, 1.0);
  for (std::size_t i = 0; i < tr.size(); ++i) {
    if (tr.phase[i] != "stance" || pre_reset(tr, i)) continue;
    const double T = tr.at(i, "ground_fx"), N = tr.at(i, "ground_fy");
    const double scale = 1e-9 * (weight + std::abs(T) + std::abs(N));
    EXPECT_GE(N, -scale) << "the ground pulls on the foot at t = " << tr.t(i);
    EXPECT_LE(std::abs(T), m.foot.mu * N + scale)
        << "friction cone violated at t = " << tr.t(i) << ": |T| = " << std::abs(T) << " > mu N = " << m.foot.mu * N;
    if (std::abs(T) > m.foot.mu * N + scale) break;  // one report is enough
  }
}

// Flight rows: from the take-off on, nothing but gravity acts from outside, so the linear
// momentum changes by -M g t and the angular momentum about the CoM is constant (across the
// in-air impacts too: the EPJ relocking and the leg locking are internal). Returns false if
// the run has no flight phase.
bool check_flight_momentum(const Model& m, const Trajectory& tr, double tol, ::testing::Test& test) {
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < tr.size(); ++i)
    if (tr.phase[i] == "flight" || tr.phase[i] == "rigid_flight") rows.push_back(i);
  if (rows.empty()) return false;
  const double M = m.total_mass(), g = m.gravity;
  const std::size_t i0 = rows.front();
  const double t0 = tr.t(i0), px0 = M * tr.at(i0, "com_vx"), py0 = M * tr.at(i0, "com_vy"), L0 = tr.at(i0, "angular_momentum");
  Eigen::VectorXd q, v;
  double p_scale = 0, L_scale = 0;  // the size of the terms that must cancel
  for (std::size_t i : rows) {
    state_of(m, tr, i, q, v);
    const Vec2 c(tr.at(i, "com_x"), tr.at(i, "com_y")), vc(tr.at(i, "com_vx"), tr.at(i, "com_vy"));
    double terms = 0;
    for (std::size_t b = 0; b < m.bodies.size(); ++b) {
      const int k = static_cast<int>(b);
      p_scale = std::max(p_scale, M * Vec2(v[3 * k], v[3 * k + 1]).norm());
      terms += m.bodies[b].inertia * std::abs(v[3 * k + 2]) +
               m.bodies[b].mass * std::abs(cross(body_com(q, k) - c, Vec2(v[3 * k], v[3 * k + 1]) - vc));
    }
    L_scale = std::max(L_scale, terms);
  }
  double worst_px = 0, worst_py = 0, worst_L = 0, worst_L_recomputed = 0;
  for (std::size_t i : rows) {
    const double t = tr.t(i);
    worst_px = std::max(worst_px, std::abs(M * tr.at(i, "com_vx") - px0));
    worst_py = std::max(worst_py, std::abs(M * tr.at(i, "com_vy") - (py0 - M * g * (t - t0))));
    worst_L = std::max(worst_L, std::abs(tr.at(i, "angular_momentum") - L0));
    // The column is the momentum of the body coordinates in the same row.
    state_of(m, tr, i, q, v);
    Vec2 c = Vec2::Zero(), vc = Vec2::Zero();
    for (std::size_t b = 0; b < m.bodies.size(); ++b) {
      c += m.bodies[b].mass * body_com(q, static_cast<int>(b)) / M;
      vc += m.bodies[b].mass * Vec2(v[3 * b], v[3 * b + 1]) / M;
    }
    double L = 0;
    for (std::size_t b = 0; b < m.bodies.size(); ++b) {
      const int k = static_cast<int>(b);
      L += m.bodies[b].inertia * v[3 * k + 2] + m.bodies[b].mass * cross(body_com(q, k) - c, Vec2(v[3 * k], v[3 * k + 1]) - vc);
    }
    worst_L_recomputed = std::max(worst_L_recomputed, std::abs(L - tr.at(i, "angular_momentum")));
  }
  test.RecordProperty("flight_rows", static_cast<int>(rows.size()));
  test.RecordProperty("relative_linear_momentum_change", format_number(std::max(worst_px, worst_py) / p_scale));
  test.RecordProperty("relative_angular_momentum_change", format_number(worst_L / L_scale));
  test.RecordProperty("relative_angular_momentum_change_vs_L0", format_number(worst_L / std::abs(L0)));
  EXPECT_LT(worst_px, tol * p_scale);
  EXPECT_LT(worst_py, tol * p_scale);
  EXPECT_LT(worst_L, tol * L_scale) << "L0 = " << L0 << ", term scale " << L_scale;
  EXPECT_LT(worst_L_recomputed, 1e-12 * L_scale);
  return true;
}

// To relative 1e-9 of the terms, which needs the integration that accurate: the integrator
// does not conserve the (quadratic) angular momentum; through the integrated flight it drifts
// by 3e-10 to 6e-10 at the prototype's own tolerances (Adams, atol 3e-11 m / 1e-8 m/s; ~3e-8 with BDF
// at 1e-8) and by less at tolerance_scale = 1e-3. Linear momentum is kept to round-off either way.
TEST_P(Prototype, FlightConservesMomentum) {
  const PrototypeRun& tight = prototype_run(GetParam(), 1e-3);
  SCOPED_TRACE(describe());
  if (!check_flight_momentum(*tight.model, tight.out.trajectory, 1e-9, *this)) GTEST_SKIP() << "no flight phase: " << describe();
}

// At the model's own tolerances, 1e-8. The prototype's EPJ is open for tens of milliseconds of
// integrated flight, so it runs at atol_velocity 1e-9 (at the default 1e-8 its flight drifts by
// 4e-8 of the terms; 1e-9 costs 14 % more steps and holds about 3e-9). The 1e-9 of the physics
// is the test above, at tighter tolerances.
TEST_P(Prototype, FlightConservesMomentumAtTheModelTolerances) {
  SCOPED_TRACE(describe());
  if (!check_flight_momentum(model(), trajectory(), 1e-8, *this))
    GTEST_SKIP() << "no flight phase: " << describe();
}

TEST_P(Prototype, ImpactsNeverAddEnergy) {
  const Trajectory& tr = trajectory();
  const Result& r = result();
  SCOPED_TRACE(describe());
  EXPECT_TRUE(std::isfinite(r.energy_dissipated));
  EXPECT_GE(r.energy_dissipated, 0.0);
  const double scale = std::abs(r.energy_stored) + std::abs(tr.at(0, "energy"));
  double worst_jump = -1e300;
  for (std::size_t i = 0; i + 1 < tr.size(); ++i) {
    if (tr.t(i + 1) != tr.t(i)) continue;  // an event: the row before and after its reset
    const double jump = tr.at(i + 1, "energy") - tr.at(i, "energy");
    worst_jump = std::max(worst_jump, jump);
    EXPECT_LE(jump, 1e-12 * scale) << "energy rose at the event at t = " << tr.t(i);
  }
  RecordProperty("largest_event_energy_change", format_number(worst_jump));
  // End-to-end bookkeeping: E_end + dissipated = E0 to the integration accuracy.
  RecordProperty("energy_drift", format_number(r.energy_drift));
  EXPECT_LT(r.energy_drift, 1e-5 * scale);
  // With no damper anywhere, energy only ever goes down at events.
  const Model& m = model();
  bool damped = m.has_epj() && m.epj.damping > 0;
  for (const auto& s : m.springs) damped |= s.damping > 0;
  for (const auto& s : m.torsion_springs) damped |= s.damping > 0;
  if (!damped) {
    double worst = 0;
    for (std::size_t i = 0; i + 1 < tr.size(); ++i)
      if (tr.t(i + 1) != tr.t(i)) worst = std::max(worst, std::abs(tr.at(i + 1, "energy") - tr.at(i, "energy")));
    EXPECT_LT(worst, 1e-6 * scale) << "energy changed between samples without a damper";
  }
}

TEST_P(Prototype, OmegaFinalConvergesWithTheTolerances) {
  const PrototypeRun& coarse = *run_;
  const PrototypeRun& fine = prototype_run(GetParam(), 0.01);
  const Result& a = coarse.out.result;
  const Result& b = fine.out.result;
  std::vector<std::string> ea, eb;
  for (const auto& e : a.events) ea.push_back(e.name);
  for (const auto& e : b.events) eb.push_back(e.name);
  EXPECT_EQ(ea, eb) << "the event sequence depends on the tolerances";
  EXPECT_EQ(a.status, b.status);
  if (std::isnan(a.omega_final) && std::isnan(b.omega_final)) GTEST_SKIP() << "no rigid flight: " << describe();
  ASSERT_TRUE(std::isfinite(a.omega_final) && std::isfinite(b.omega_final));
  RecordProperty("omega_final_change", format_number(std::abs(a.omega_final - b.omega_final)));
  EXPECT_LT(std::abs(a.omega_final - b.omega_final), 1e-6) << a.omega_final << " vs " << b.omega_final;
}

// The accuracy the results promise: omega_final within 1e-7 rad/s of a run at 100x tighter
// tolerances, and of the reference, CVODE's Adams at 100x tighter tolerances, whatever the
// method.
TEST_P(Prototype, OmegaFinalIsWithin1e7OfTheTightReference) {
  const Result& a = result();
  const Result& reference = prototype_run({GetParam().variant, "adams"}, 0.01).out.result;  // 1e-4 x the model's
  if (std::isnan(a.omega_final) && std::isnan(reference.omega_final)) GTEST_SKIP() << "no rigid flight: " << describe();
  ASSERT_TRUE(std::isfinite(a.omega_final) && std::isfinite(reference.omega_final)) << describe();
  RecordProperty("omega_final_error", format_number(std::abs(a.omega_final - reference.omega_final)));
  EXPECT_LT(std::abs(a.omega_final - reference.omega_final), 1e-7) << a.omega_final << " vs " << reference.omega_final;
  EXPECT_LT(std::abs(a.omega_final - prototype_run(GetParam(), 0.01).out.result.omega_final), 1e-7);
}

// The guards at a step's end reuse the step's own constraint forces while they are clear of
// zero (evaluate_guards), and so do the trial times of CVODE's root search inside a step whose
// force guards are clear of zero with the same signs at both ends (root_fn); solving for the
// forces at every step's end and every trial time instead finds the same events.
TEST_P(Prototype, ReusingTheStepsForcesFindsTheEventsOfTheExactGuards) {
  SimulationOptions exact;
  exact.exact_force_guards = true;
  const Result& a = result();
  const Result b = simulate(model(), exact);
  ASSERT_EQ(a.events.size(), b.events.size());
  double worst_time = 0;
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].name, b.events[i].name);
    worst_time = std::max(worst_time, std::abs(a.events[i].t - b.events[i].t));
  }
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.steps, b.steps);
  RecordProperty("event_time_change", format_number(worst_time));
  RecordProperty("omega_final_change", format_number(std::abs(a.omega_final - b.omega_final)));
  EXPECT_LE(worst_time, 1e-15);
  if (std::isfinite(a.omega_final)) {
    EXPECT_NEAR(a.omega_final, b.omega_final, 1e-12);
  }
  EXPECT_NEAR(a.jump_distance, b.jump_distance, 1e-12);
}

std::vector<PrototypeCase> prototype_cases() {
  std::vector<PrototypeCase> cases;
  for (const char* method : {"dopri5", "adams"})
    for (const char* variant : {"as_configured", "epj_disabled", "stiffness_x0_5", "stiffness_x1_2", "high_friction",
                                "opening_stop", "epj_disabled_high_friction"})
      cases.push_back({variant, method});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Variants, Prototype, ::testing::ValuesIn(prototype_cases()),
                         [](const ::testing::TestParamInfo<PrototypeCase>& info) { return info.param.name(); });


// A spring stiff enough that the EPJ stays open until landing (epj_end open): the whole flight is
// integrated (~0.6 s, thousands of steps), long enough for Adams to drift off the constraints
// without the drift control of integrate_phase (1.2e-7 m before it).
// The prototype, without its opening stop, at a stiffness at which its EPJ stays open to the landing: the middle of the
// run of stiffnesses that land open in 1.2x..3x the prototype's, in steps of 0.02x (where that run
// lies, and whether higher stiffnesses slip instead, depends on the calibration; its ends are
// the edge of relocking, where the status turns on the last digits).
const json& open_landing_prototype() {
  static const json doc = [] {
    const json base = test::without_opening_stops(test::compression_prototype_document());
    const double k0 = base["epj"]["stiffness"].get<double>();
    auto with_factor = [&](double factor) {
      json d = base;
      d["epj"]["stiffness"] = factor * k0;
      return d;
    };
    std::vector<int> run;
    for (int i = 60; i <= 150; ++i) {
      const Result r = simulate(model_from(with_factor(0.02 * i)));
      const bool open = r.status == Status::ok && r.epj_end == EpjEnd::open;
      if (open) run.push_back(i);
      else if (!run.empty()) break;
    }
    return run.empty() ? base : with_factor(0.02 * run[run.size() / 2]);
  }();
  return doc;
}

TEST(Simulate, OpenFlightStaysOnTheConstraints) {
  const Result r = simulate(model_from(open_landing_prototype()));
  ASSERT_EQ(r.status, Status::ok) << r.message;
  ASSERT_EQ(r.epj_end, EpjEnd::open);
  ASSERT_GT(r.t_land - r.t_takeoff, 0.3);
  RecordProperty("stiffness", format_number(open_landing_prototype()["epj"]["stiffness"].get<double>()));
  RecordProperty("max_constraint_residual", format_number(r.max_constraint_residual));
  RecordProperty("steps", static_cast<int>(r.steps));
  EXPECT_LT(r.max_constraint_residual, 1e-9);
  EXPECT_LT(r.energy_drift, 1e-7 * r.energy_stored);
}

// A stop on the EPJ's opening side (core/load: a joint stop on "epj") bounds the module's swing.
// Resting on it, the robot is rigid and its flight closed-form, but the switch never relocked:
// ok, epj_end on_stop, with the rigid robot's omega_final. One it bounces off only turns the module back.
// Either way the opening never passes it.
double max_opening(const Model& m, const Trajectory& tr) {
  double max = -1e300;
  for (std::size_t i = 0; i < tr.size(); ++i) max = std::max(max, tr.at(i, "phi") - m.epj.phi0);
  return max;
}

TEST(Simulate, TheModuleRestsOnAnEpjOpeningStopAndTheFlightIsRigid) {
  const Result open = simulate(model_from(open_landing_prototype()));
  ASSERT_EQ(open.epj_end, EpjEnd::open);
  const Model m = model_from(with_opening_stop(open_landing_prototype(), 0.5));
  const RunOutput out = run_with_trajectory(m);
  const Result& r = out.result;
  EXPECT_EQ(r.status, Status::ok) << r.message;
  EXPECT_EQ(r.epj_end, EpjEnd::on_stop);
  EXPECT_EQ(relocked(r), 0.0);
  EXPECT_NE(find_event(r, "stop:epj_opening"), nullptr);
  EXPECT_EQ(find_event(r, "stop_release:epj_opening"), nullptr);
  EXPECT_EQ(find_event(r, "epj_relock"), nullptr);
  EXPECT_NE(find_event(r, "rigid"), nullptr);
  EXPECT_TRUE(std::isfinite(r.omega_final));
  EXPECT_TRUE(std::isnan(r.t_relock));
  EXPECT_LE(max_opening(m, out.trajectory), 0.5 + 1e-9);
  EXPECT_GT(max_opening(m, out.trajectory), 0.5 - 1e-9);
  // Closed form from the stop on: a few hundred steps, not the thousands of the open flight.
  EXPECT_LT(r.steps, open.steps / 10);
}

// The calibrated prototype's own opening stop does that for the module that does not come back:
// with O 10 mm forward of the baseline the stance swings the EPJ open to the stop (the joint-x
// sweep's points that land on the stop).
TEST(Simulate, ThePrototypesOpeningStopHoldsAModuleThatDoesNotComeBack) {
  json doc = test::prototype_document();
  ASSERT_NE(doc.dump(), test::without_opening_stops(doc).dump()) << "configs/prototype.json has no stop on the EPJ's opening";
  doc["epj"]["joint_x"] = doc["epj"]["joint_x"].get<double>() + 0.010;
  const Result r = simulate(model_from(doc));
  EXPECT_EQ(r.status, Status::ok) << r.message;
  EXPECT_EQ(r.epj_end, EpjEnd::on_stop);
  EXPECT_EQ(r.omega_landing_body, r.omega_final);  // rigid: every body turns at omega_final
  EXPECT_NE(find_event(r, "rigid"), nullptr);
  EXPECT_TRUE(std::isfinite(r.omega_final));
}

TEST(Simulate, TheModuleBouncesOffAnEpjOpeningStopItIsPulledBackFrom) {
  // Far enough into the opening for the spring to pull the module back off it (found by scanning,
  // so that the test follows the calibration; it fails if no opening in the scan bounces).
  for (double opening = 0.5; opening < 3.0; opening += 0.25) {
    const Model m = model_from(with_opening_stop(open_landing_prototype(), opening));
    const RunOutput out = run_with_trajectory(m);
    if (find_event(out.result, "stop_release:epj_opening") == nullptr) continue;
    EXPECT_NE(find_event(out.result, "stop:epj_opening"), nullptr);
    // The stop is hit at the root of its armed guard (d = 0). Right after the release its guard
    // is disarmed, d + kPenetration, until the module is kArmDistance clear: a module that
    // leaves the stop with next to no force (here it reaches the stop at the end of its swing)
    // may sink into that band (4.6e-9 rad on the calibration of 2026-12-16) and come back without an
    // event, which is the guards' documented resolution, not a missed hit.
    EXPECT_LE(max_opening(m, out.trajectory), opening + kPenetration);
    EXPECT_LT(out.result.max_constraint_residual, 1e-9);
    return;
  }
  ADD_FAILURE() << "the module rests on the stop at every opening from 0.5 to 2.75 rad: no bounce to test (pick another stiffness)";
}

// Sampling the trajectory only reads the integrator's interpolant: the steps, the events and
// every output are the same with and without it, bit for bit, and the rows come in time order.
// Checked on the jump that relocks and on one whose whole flight is integrated (with its drift
// checks and restarts).
TEST(Simulate, WritingTheTrajectoryChangesNothing) {
  for (const json& doc : {test::prototype_document(), open_landing_prototype()}) {
    const Model m = model_from(doc);
    const Result plain = simulate(m);
    const RunOutput traced = run_with_trajectory(m);
    const Result& r = traced.result;
    EXPECT_EQ(r.steps, plain.steps);
    EXPECT_EQ(r.rhs_evaluations, plain.rhs_evaluations);
    EXPECT_EQ(r.status, plain.status);
    ASSERT_EQ(r.events.size(), plain.events.size());
    for (std::size_t i = 0; i < r.events.size(); ++i) {
      EXPECT_EQ(r.events[i].name, plain.events[i].name);
      EXPECT_EQ(r.events[i].t, plain.events[i].t) << r.events[i].name;
    }
    for (double Result::*out : {&Result::omega_final, &Result::jump_distance, &Result::jump_height, &Result::t_land,
                                  &Result::landing_pitch, &Result::max_constraint_residual, &Result::energy_drift}) {
      if (std::isnan(plain.*out)) EXPECT_TRUE(std::isnan(r.*out));
      else EXPECT_EQ(r.*out, plain.*out);
    }
    ASSERT_GT(traced.trajectory.size(), 100u);
    for (std::size_t i = 1; i < traced.trajectory.size(); ++i)
      ASSERT_LE(traced.trajectory.t(i - 1), traced.trajectory.t(i)) << "row " << i;
    EXPECT_EQ(traced.trajectory.t(traced.trajectory.size() - 1), plain.t_land);
  }
}

TEST(Simulate, TheStepLimitsEndARunAsATimeout) {
  // max_steps counts the steps of one phase (each step the integrator returns is one), max_total_steps
  // those of the run: either ends it as a timeout, with a message naming the limit.
  const Result one = simulate(model_from(test::with(test::prototype_document(), "/solver/max_steps", 1)));
  EXPECT_EQ(one.status, Status::timeout);
  EXPECT_NE(one.message.find("more than solver.max_steps = 1 steps in one phase"), std::string::npos) << one.message;
  EXPECT_LE(one.steps, 2);
  const Result plain = simulate(model_from(test::prototype_document()));
  ASSERT_EQ(plain.status, Status::ok);
  const Result total = simulate(model_from(test::with(test::prototype_document(), "/solver/max_total_steps", plain.steps / 2)));
  EXPECT_EQ(total.status, Status::timeout);
  EXPECT_NE(total.message.find("solver.max_total_steps"), std::string::npos) << total.message;
  // A geometry that makes CVODE creep (an OD of 1e12 m: steps of ~1e-19 s) ends at the limit
  // instead of running for ever.
  const json adams = with_adams_tolerances(test::with(test::compression_prototype_document(), "/solver/method", "adams"));
  const json creeping = test::with(test::compression_prototype_document(), "/epj/l_od", 1e12);
  const Result creep = simulate(model_from(test::with(adams, "/epj/l_od", 1e12)));
  EXPECT_EQ(creep.status, Status::timeout);
  // The limit in the creeping phase, and at most the whole jump's steps for the phases before it.
  EXPECT_LE(creep.steps, 200000 + simulate(model_from(adams)).steps);
  // Dormand-Prince does not creep: its step falls to rounding at once and the run fails, saying so.
  const Result stalled = simulate(model_from(test::with(creeping, "/solver/method", "dopri5")));
  EXPECT_EQ(stalled.status, Status::solver_failure);
  EXPECT_NE(stalled.message.find("dopri5: no step size meets the tolerances at t = "), std::string::npos) << stalled.message;
  EXPECT_LE(stalled.steps, plain.steps);
  // The limits are read and checked like every solver key.
  EXPECT_THROW(model_from(test::with(test::prototype_document(), "/solver/max_total_steps", 2.5)), InputError);
  EXPECT_THROW(model_from(test::with(test::prototype_document(), "/solver/max_total_steps", 0)), InputError);
}

TEST(Simulate, TheEpjOpeningOutputsAgreeWithItsTrajectory) {
  // The widest opening and its time against a trajectory sampled every 20 us (plus the event
  // rows): the output is taken at the integrator's step ends and events, so it is at least the
  // sampled maximum less its interpolation error, and within 1e-4 rad of it; its time lies
  // between release and relock. The preload is the spring's tension while shut, k (CD - L0).
  const json doc = test::with(test::prototype_document(), "/outputs/trajectory_step", 2e-5);
  const Model m = model_from(doc);
  const RunOutput out = run_with_trajectory(m);
  const Result& r = out.result;
  ASSERT_TRUE(std::isfinite(r.t_release));
  double widest = -1, t_widest = kNaN;
  for (std::size_t i = 0; i < out.trajectory.size(); ++i) {
    const double t = out.trajectory.t(i);
    if (t < r.t_release || (std::isfinite(r.t_relock) && t > r.t_relock)) continue;
    const double opening = out.trajectory.at(i, "phi") - m.epj.phi0;
    if (opening > widest) widest = opening, t_widest = t;
  }
  EXPECT_GT(r.epj_max_opening, 0.0);
  EXPECT_NEAR(r.epj_max_opening, widest, 1e-4);
  EXPECT_NEAR(r.t_epj_max_opening, t_widest, 2e-4);
  EXPECT_GE(r.t_epj_max_opening, r.t_release);
  if (std::isfinite(r.t_relock)) {
    EXPECT_LE(r.t_epj_max_opening, r.t_relock);
  }
  const Epj& e = m.epj;
  const double cd = std::sqrt(e.l_oc * e.l_oc + e.l_od * e.l_od - 2 * e.l_oc * e.l_od * std::cos(e.phi0));
  EXPECT_NEAR(r.epj_preload, e.stiffness * (cd - e.natural_length), 1e-9 * e.stiffness);
  EXPECT_NEAR(r.epj_preload, out.trajectory.at(0, "spring_force"), 1e-9);
  // The opening rate at take-off (the prototype is open then): sense x (module - body) rates on
  // the row after take-off's reset.
  ASSERT_TRUE(std::isfinite(r.epj_rate_takeoff));
  std::size_t after = 0;
  for (std::size_t i = 0; i < out.trajectory.size(); ++i)
    if (out.trajectory.t(i) == r.t_takeoff) after = i;
  const std::string module = m.bodies[m.epj.module].name, body = m.bodies[m.epj.body].name;
  EXPECT_NEAR(r.epj_rate_takeoff, e.sense * (out.trajectory.at(after, module + ".omega") - out.trajectory.at(after, body + ".omega")), 1e-9);
  // Without the EPJ's switch ever opening, there is no opening.
  const Result shut = simulate(model_from(test::with(test::prototype_document(), "/epj/enabled", false)));
  EXPECT_TRUE(std::isnan(shut.epj_max_opening));
  EXPECT_TRUE(std::isnan(shut.t_epj_max_opening));
  EXPECT_TRUE(std::isnan(shut.epj_rate_takeoff));
}

// ---------------------------------------------------------------------------------------------
// Status and outcomes: a jump that takes off and lands is ok whatever the EPJ did; how the EPJ
// ended (epj_end, relocked) and whether the robot is rigid in the air (omega_final) are outputs.

TEST(Simulate, ThePrototypeRelocksAndLandsOk) {
  const Result r = simulate(model_from(test::prototype_document()));
  ASSERT_EQ(r.status, Status::ok) << r.message;
  EXPECT_EQ(r.epj_end, EpjEnd::relocked);
  EXPECT_EQ(relocked(r), 1.0);
  EXPECT_TRUE(std::isfinite(r.omega_final));
  EXPECT_EQ(r.omega_landing_body, r.omega_final);  // rigid in the air: one rate
  EXPECT_NEAR(r.angular_momentum_landing, r.angular_momentum_takeoff, 1e-9);
  EXPECT_EQ(no_flip(r), std::abs(r.landing_pitch) < M_PI / 2 ? 1.0 : 0.0);
  const json j = result_to_json(model_from(test::prototype_document()), r);
  EXPECT_EQ(j.at("epj_end"), "relocked");
  EXPECT_EQ(j.at("relocked"), true);
  EXPECT_EQ(j.at("no_flip"), no_flip(r) == 1.0);
}

TEST(Simulate, AJumpThatLandsWithTheEpjOpenIsOkWithoutOmegaFinal) {
  const Result r = simulate(model_from(open_landing_prototype()));
  ASSERT_EQ(r.status, Status::ok) << r.message;
  EXPECT_EQ(r.epj_end, EpjEnd::open);
  EXPECT_EQ(relocked(r), 0.0);
  EXPECT_TRUE(std::isnan(r.omega_final));  // a joint is free: no one rate
  EXPECT_TRUE(std::isfinite(r.t_land));
  EXPECT_TRUE(std::isfinite(r.omega_landing_body));
  // Only internal forces act in the air: the angular momentum at landing is the take-off's.
  EXPECT_NEAR(r.angular_momentum_landing, r.angular_momentum_takeoff, 1e-6 * std::abs(r.angular_momentum_takeoff) + 1e-9);
  EXPECT_TRUE(std::isfinite(no_flip(r)));
  const json j = result_to_json(model_from(open_landing_prototype()), r);
  EXPECT_EQ(j.at("epj_end"), "open");
  EXPECT_TRUE(j.at("omega_final").is_null());
  EXPECT_TRUE(j.at("omega_landing_body").is_number());
  EXPECT_NE(verdict(r).find("EPJ still open at landing"), std::string::npos) << verdict(r);
}

TEST(Simulate, AModelWithoutItsEpjSwitchOpeningEndsShut) {
  const Result r = simulate(model_from(test::with(test::prototype_document(), "/epj/enabled", false)));
  ASSERT_EQ(r.status, Status::ok) << r.message;
  EXPECT_EQ(r.epj_end, EpjEnd::shut);
  EXPECT_EQ(relocked(r), 0.0);
  EXPECT_TRUE(std::isfinite(r.omega_final));
}

TEST(Simulate, TheVerdictSaysWhetherTheRobotFlips) {
  Result r;
  r.status = Status::ok;
  r.epj_end = EpjEnd::relocked;
  r.omega_final = -0.4;
  r.landing_pitch = -12 * M_PI / 180;
  EXPECT_EQ(verdict(r), "lands upright, pitch -12 deg; EPJ relocked in flight");
  r.landing_pitch = -1.3 * 2 * M_PI;
  EXPECT_EQ(verdict(r), "flips forward, 1.3 turns; EPJ relocked in flight");
  r.landing_pitch = 0.6 * 2 * M_PI;
  r.epj_end = EpjEnd::none;
  EXPECT_EQ(verdict(r), "flips backward, 0.6 turns");
  r.status = Status::slip;
  r.message = "the foot slipped";
  EXPECT_EQ(verdict(r), "fails: slip (the foot slipped)");
}

// The land: event names the point that touches the ground: on the landing's row it is at y = 0,
// the lowest of every contact candidate and the foot. At 2500 N/m the compression alternative
// lands on body.outline[0], contact 0 (a "td.contact > 0" would name the foot instead); the
// stiffer spring lands on its stop, the softer relocks.
TEST(Simulate, TheLandEventNamesThePointOnTheGroundAtTheEnd) {
  for (const double k : {2500.0, 1000.0, 3000.0}) {
    SCOPED_TRACE("stiffness " + format_number(k));
    const Model m = model_from(test::with(test::compression_prototype_document(), "/epj/stiffness", k));
    const RunOutput out = run_with_trajectory(m);
    ASSERT_EQ(out.result.status, Status::ok) << out.result.message;
    const EventRecord& last = out.result.events.back();
    ASSERT_EQ(last.name.rfind("land:", 0), 0u) << last.name;
    const std::string named = last.name.substr(5);
    const std::size_t row = out.trajectory.size() - 1;
    ASSERT_EQ(out.trajectory.t(row), out.result.t_land);
    Eigen::VectorXd q, v;
    state_of(m, out.trajectory, row, q, v);
    std::vector<BodyPoint> candidates = m.contacts;
    candidates.push_back(m.foot.point);
    double lowest = HUGE_VAL, named_y = HUGE_VAL;
    std::string lowest_name;
    for (const BodyPoint& p : candidates) {
      const double y = world_point(q, p.body, p.local).y();
      if (p.name == named) named_y = y;
      if (y < lowest) lowest = y, lowest_name = p.name;
    }
    ASSERT_TRUE(std::isfinite(named_y)) << "no contact point is named " << named;
    EXPECT_NEAR(named_y, 0.0, 1e-9) << named << " is not on the ground; " << lowest_name << " is lowest at " << lowest;
    EXPECT_EQ(named, lowest_name);
    if (k == 2500.0) {
      EXPECT_EQ(named, "body.outline[0]");  // the case the issue found
    }
  }
}

// ---------------------------------------------------------------------------------------------
// epj.module_origin: O is only the axis. Moving it moves no mass, so the rigid robot (EPJ
// off) jumps the same whatever the joint position; without module_origin the whole module
// moves with O and the rigid robot changes.

namespace module_origin {

Result run(json doc) { return simulate(model_from(doc)); }

// The prototype as the default element: the module's frame origin at O (the calibrated
// prototype has a module_origin; these tests add their own).
json without_module_origin() { return test::without_module_origin(test::prototype_document()); }

json at_joint(json doc, double joint_x, double joint_y) {
  doc["epj"]["joint_x"] = joint_x;
  doc["epj"]["joint_y"] = joint_y;
  return doc;
}

TEST(ModuleOrigin, AtTheJointItIsTheDefault) {
  json doc = without_module_origin();
  const Result plain = run(doc);
  doc["epj"]["module_origin"] = {doc["epj"]["joint_x"], doc["epj"]["joint_y"]};
  const Result same = run(doc);
  EXPECT_EQ(plain.omega_final, same.omega_final);
  EXPECT_EQ(plain.jump_height, same.jump_height);
  EXPECT_EQ(plain.steps, same.steps);
}

TEST(ModuleOrigin, MovingTheJointLeavesTheRigidRobotAlone) {
  json doc = without_module_origin();
  const double x0 = doc["epj"]["joint_x"], y0 = doc["epj"]["joint_y"];
  doc["epj"]["enabled"] = false;
  const Result moving_module_base = run(doc);
  ASSERT_EQ(moving_module_base.status, Status::ok) << moving_module_base.message;
  // Without module_origin the module, leg and foot move with O: another robot. A calibrated
  // crouch may rest close to the ground (fits have left the body's tail from nanometres to
  // 0.1 mm above it), so a move may push a point into the ground and the pose is refused; the
  // first of these 1 mm moves that assembles is the one compared.
  int compared = 0;
  for (const auto& [dx, dy] : std::vector<std::pair<double, double>>{{0, -0.001}, {0, 0.001}, {-0.001, 0}, {0.001, 0}}) {
    Result moved;
    try {
      moved = run(at_joint(doc, x0 + dx, y0 + dy));
    } catch (const InputError&) {
      continue;  // this move's pose cannot be assembled
    }
    ASSERT_EQ(moved.status, Status::ok) << dx << ", " << dy << ": " << moved.message;
    EXPECT_GT(std::abs(moved.omega_final - moving_module_base.omega_final), 1e-3) << dx << ", " << dy;
    ++compared;
    break;
  }
  ASSERT_EQ(compared, 1) << "no 1 mm move of O gives a pose that assembles";

  doc["epj"]["module_origin"] = {x0, y0};
  const Result base = run(doc);
  ASSERT_EQ(base.status, Status::ok) << base.message;
  for (const auto& [dx, dy] : std::vector<std::pair<double, double>>{{-0.005, 0.0}, {0.004, 0.002}, {0.0, -0.003}}) {
    SCOPED_TRACE(std::to_string(dx) + ", " + std::to_string(dy));
    const Result moved = run(at_joint(doc, x0 + dx, y0 + dy));
    ASSERT_EQ(moved.status, Status::ok) << moved.message;
    // The same rigid robot; only the welded joint's rows differ, so the results agree to the
    // integration tolerance.
    EXPECT_NEAR(moved.omega_final, base.omega_final, 1e-7) << dx << ", " << dy;
    EXPECT_NEAR(moved.jump_height, base.jump_height, 1e-9) << dx << ", " << dy;
    EXPECT_NEAR(moved.jump_distance, base.jump_distance, 1e-8) << dx << ", " << dy;
  }
}

TEST(ModuleOrigin, MovingTheJointChangesWhatTheEpjDoes) {
  json doc = without_module_origin();
  const double x0 = doc["epj"]["joint_x"], y0 = doc["epj"]["joint_y"];
  doc["epj"]["module_origin"] = {x0, y0};
  const Result base = run(doc);
  const Result moved = run(at_joint(doc, x0 - 0.004, y0));
  ASSERT_EQ(base.status, Status::ok) << base.message;
  ASSERT_TRUE(std::isfinite(moved.omega_final)) << moved.message;
  EXPECT_GT(std::abs(moved.omega_final - base.omega_final), 1e-3);
}

}  // namespace module_origin

}  // namespace
}  // namespace jumpsim
