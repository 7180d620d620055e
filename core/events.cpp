#include "events.hpp"

#include "dynamics.hpp"
#include "forces.hpp"
#include "kinematics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace jumpsim {

GuardTable guard_table(const Model& m) {
  GuardTable g;
  g.epj = 0;
  g.contact0 = 1;
  g.stop0 = g.contact0 + static_cast<int>(m.contacts.size());
  g.foot = g.stop0 + static_cast<int>(m.stops.size());
  g.slip_forward = g.foot + 1;
  g.slip_backward = g.foot + 2;
  g.apex = g.foot + 3;
  g.count = g.apex + 1;
  return g;
}

Momentum momentum(const Model& m, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  Momentum p;
  p.com.setZero();
  p.linear.setZero();
  for (std::size_t i = 0; i < m.bodies.size(); ++i) {
    const int b = static_cast<int>(i);
    p.com += m.bodies[i].mass * body_com(q, b);
    p.linear += m.bodies[i].mass * Vec2(v[3 * b], v[3 * b + 1]);
  }
  p.com /= m.total_mass();
  p.com_velocity = p.linear / m.total_mass();
  for (std::size_t i = 0; i < m.bodies.size(); ++i) {
    const int b = static_cast<int>(i);
    p.angular += m.bodies[i].inertia * v[3 * b + 2] +
                 m.bodies[i].mass * cross(body_com(q, b) - p.com, Vec2(v[3 * b], v[3 * b + 1]) - p.com_velocity);
  }
  return p;
}

namespace {

constexpr double kOff = 1.0;  // value of a guard that cannot fire in this mode

double height(const Rotations& R, const Eigen::VectorXd& q, const BodyPoint& p) {
  return q[3 * p.body + 1] + R.arm(p.body, p.local).y();
}

// Its vertical velocity.
double height_rate(const Rotations& R, const Eigen::VectorXd& v, const BodyPoint& p) {
  return v[3 * p.body + 1] + v[3 * p.body + 2] * R.arm(p.body, p.local).x();
}

double distance_guard(double d, bool armed) { return armed ? d : d + kPenetration; }

double stop_distance(const Model& m, const Eigen::VectorXd& q, int s) {
  const JointStop& st = m.stops[s];
  return st.side * (st.limit - joint_angle(m, q, st.joint));
}

bool needs_forces(const Mode& mode) {
  if (mode.epj == EpjState::at_stop || mode.foot_pinned) return true;
  for (auto c : mode.contact_active)
    if (c) return true;
  for (auto s : mode.stops)
    if (s == StopState::at_stop) return true;
  return false;
}

}  // namespace

namespace {

// Fills g from the constraint forces `lambda` (null: the forces could not be solved, and the
// force guards are off); returns the smallest magnitude of a guard computed from them.
double fill_guards(const Workspace& ws, const HybridState& h, double t, const Rotations& R, const Eigen::VectorXd& q,
                   const Eigen::VectorXd& v, const double* lambda, double* g, double* rates) {
  const Model& m = *ws.model;
  const GuardTable gt = guard_table(m);
  const Mode& mode = ws.mode;
  const RowLayout& L = ws.layout;
  double closest = HUGE_VAL;
  auto from_forces = [&](double value) {
    closest = std::min(closest, std::abs(value));
    return value;
  };
  auto force = [&](int row) { return lambda ? from_forces(lambda[row]) : kOff; };

  switch (mode.epj) {
    case EpjState::shut:
      if (!m.has_epj() || !m.epj.enabled) g[gt.epj] = kOff;
      else if (m.epj.release.joint >= 0)
        g[gt.epj] = h.trigger_sign * (joint_angle(m, q, m.epj.release.joint) - m.epj.release.angle);
      else
        g[gt.epj] = m.epj.release.time - t;
      break;
    case EpjState::at_stop: g[gt.epj] = force(L.epj_row); break;
    case EpjState::open:
      g[gt.epj] = distance_guard(epj_opening(m, q), h.armed[gt.epj]);
      if (rates) rates[gt.epj] = m.epj.sense * joint_rate(m, v, m.epj_joint);
      break;
    case EpjState::relocked: g[gt.epj] = kOff; break;
  }
  for (std::size_t k = 0; k < m.contacts.size(); ++k) {
    if (mode.contact_active[k]) {
      g[gt.contact0 + k] = force(L.contact_row[k]);
      continue;
    }
    g[gt.contact0 + k] = distance_guard(height(R, q, m.contacts[k]), h.armed[gt.contact0 + k]);
    if (rates) rates[gt.contact0 + k] = height_rate(R, v, m.contacts[k]);
  }
  for (std::size_t s = 0; s < m.stops.size(); ++s) {
    switch (mode.stops[s]) {
      case StopState::free:
        g[gt.stop0 + s] = distance_guard(stop_distance(m, q, s), h.armed[gt.stop0 + s]);
        if (rates) rates[gt.stop0 + s] = -m.stops[s].side * joint_rate(m, v, m.stops[s].joint);
        break;
      case StopState::at_stop: g[gt.stop0 + s] = force(L.stop_row[s]); break;
      case StopState::locked: g[gt.stop0 + s] = kOff; break;
    }
  }
  if (mode.foot_pinned) {
    const double tangential = lambda ? lambda[L.foot_row] : kOff, normal = force(L.foot_row + 1);
    g[gt.foot] = normal;
    g[gt.slip_forward] = lambda ? from_forces(m.foot.mu * normal - tangential) : kOff;
    g[gt.slip_backward] = lambda ? from_forces(m.foot.mu * normal + tangential) : kOff;
  } else {
    g[gt.foot] = distance_guard(height(R, q, m.foot.point), h.armed[gt.foot]);
    if (rates) rates[gt.foot] = height_rate(R, v, m.foot.point);
    g[gt.slip_forward] = g[gt.slip_backward] = kOff;
  }
  g[gt.apex] = h.airborne ? momentum(m, q, v).com_velocity.y() : kOff;
  return closest;
}

}  // namespace

double evaluate_guards(Workspace& ws, const HybridState& h, double t, const Eigen::VectorXd& q,
                       const Eigen::VectorXd& v, double* g, const Eigen::VectorXd* step_forces, double* rates,
                       const Rotations* rotations) {
  Rotations computed;
  if (!rotations) computed.set(q);
  const Rotations& R = rotations ? *rotations : computed;
  if (!needs_forces(ws.mode)) return fill_guards(ws, h, t, R, q, v, nullptr, g, rates);
  // Forces far from zero decide the guards' signs as well as the exact ones would.
  if (step_forces) {
    const double closest = fill_guards(ws, h, t, R, q, v, step_forces->data(), g, rates);
    if (closest > kStepForceMargin) return closest;
  }
  const bool solved = solve_constraint_forces(ws, R, q, v);
  const double closest = fill_guards(ws, h, t, R, q, v, solved ? ws.lambda.data() : nullptr, g, rates);
  return solved ? closest : 0.0;
}

namespace {

// Calls visit(guard, distance) for every distance guard of the current mode.
template <class Visit>
void for_each_distance_guard(const Workspace& ws, const Eigen::VectorXd& q, Visit&& visit) {
  const Model& m = *ws.model;
  const GuardTable gt = guard_table(m);
  const Rotations R(q);
  if (ws.mode.epj == EpjState::open) visit(gt.epj, epj_opening(m, q));
  for (std::size_t k = 0; k < m.contacts.size(); ++k)
    if (!ws.mode.contact_active[k]) visit(gt.contact0 + static_cast<int>(k), height(R, q, m.contacts[k]));
  for (std::size_t s = 0; s < m.stops.size(); ++s)
    if (ws.mode.stops[s] == StopState::free) visit(gt.stop0 + static_cast<int>(s), stop_distance(m, q, static_cast<int>(s)));
  if (!ws.mode.foot_pinned) visit(gt.foot, height(R, q, m.foot.point));
}

}  // namespace

void rearm_guards(const Workspace& ws, HybridState& h, const Eigen::VectorXd& q) {
  h.armed.assign(guard_table(*ws.model).count, 1);
  for_each_distance_guard(ws, q, [&](int g, double d) { h.armed[g] = d >= kArmDistance; });
}

void arm_risen_guards(HybridState& h, const double* guards) {
  for (std::size_t g = 0; g < h.armed.size(); ++g)
    if (!h.armed[g] && guards[g] >= kArmDistance + kPenetration) h.armed[g] = 1;
}

void list_root_slots(const Workspace& ws, const HybridState& h, RootSlots& slots) {
  const Model& m = *ws.model;
  const GuardTable gt = guard_table(m);
  const Mode& mode = ws.mode;
  slots.begin.clear();
  slots.members.clear();
  slots.approach.clear();
  slots.forces.clear();
  // One slot for the guards g of [first, end) that `take` accepts, if any does.
  auto group = [&](int first, int end, auto&& take) {
    const int begin = static_cast<int>(slots.members.size());
    for (int g = first; g < end; ++g)
      if (take(g)) slots.members.push_back(g);
    if (static_cast<int>(slots.members.size()) > begin) slots.begin.push_back(begin);
  };
  auto single = [&](int g) { group(g, g + 1, [](int) { return true; }); };
  // A slot of distances, if the last group made one, gets its closest-approach slot.
  auto watch_distances = [&](std::size_t slots_before) {
    if (slots.begin.size() > slots_before) slots.approach.push_back(static_cast<int>(slots_before));
  };
  // The guards grouped since members_before are computed from constraint forces.
  auto of_forces = [&](std::size_t members_before) {
    slots.forces.insert(slots.forces.end(), slots.members.begin() + members_before, slots.members.end());
  };
  auto contact_on_ground = [&](int g) { return mode.contact_active[g - gt.contact0] != 0; };
  auto stop_is = [&](StopState state) { return [&, state](int g) { return mode.stops[g - gt.stop0] == state; }; };
  // A free stop on a joint a weld holds (the EPJ's opening stop while it is shut) cannot be
  // reached, and its distance's rate is zero to the last bit, so its closest approach would be
  // a root function stuck at zero.
  const Clusters& clusters = ws.merged.clusters;
  auto free_and_movable = [&](int g) {
    const Joint& j = m.joints[m.stops[g - gt.stop0].joint];
    return stop_is(StopState::free)(g) && clusters.of_body[j.parent] != clusters.of_body[j.child];
  };
  if (m.has_epj() && m.epj.enabled && mode.epj != EpjState::relocked) {
    const std::size_t before = slots.begin.size(), members = slots.members.size();
    single(gt.epj);
    if (mode.epj == EpjState::open) watch_distances(before);  // phi - phi0
    if (mode.epj == EpjState::at_stop) of_forces(members);     // its moment on the stop
  }
  std::size_t before = slots.begin.size();
  group(gt.contact0, gt.stop0, [&](int g) { return !contact_on_ground(g); });  // heights
  watch_distances(before);
  std::size_t members = slots.members.size();
  group(gt.contact0, gt.stop0, contact_on_ground);                              // normal forces
  of_forces(members);
  before = slots.begin.size();
  group(gt.stop0, gt.foot, free_and_movable);                                  // distances to the limits
  watch_distances(before);
  members = slots.members.size();
  group(gt.stop0, gt.foot, stop_is(StopState::at_stop));                        // stop moments
  of_forces(members);
  before = slots.begin.size();
  members = slots.members.size();
  single(gt.foot);
  if (!mode.foot_pinned) watch_distances(before);                              // its height
  if (mode.foot_pinned) {                                                       // its normal force, the slips
    group(gt.slip_forward, gt.slip_backward + 1, [](int) { return true; });
    of_forces(members);
  }
  if (h.airborne) single(gt.apex);
  slots.begin.push_back(static_cast<int>(slots.members.size()));
  if (slots.guard_slots() > kMaxGuardSlots) throw std::logic_error("list_root_slots: more guard slots than kinds of guard");
}

int lowest_member(const RootSlots& slots, int s, const double* guards) {
  int lowest = slots.members[slots.begin[s]];
  for (int i = slots.begin[s] + 1; i < slots.begin[s + 1]; ++i)
    if (guards[slots.members[i]] < guards[lowest]) lowest = slots.members[i];
  return lowest;
}

void gather_root_slots(const RootSlots& slots, const double* guards, const double* rates, const std::uint8_t* armed,
                       double* out) {
  const int n = slots.guard_slots();
  std::array<int, kMaxGuardSlots> lowest;
  for (int s = 0; s < n; ++s) out[s] = guards[lowest[s] = lowest_member(slots, s, guards)];
  for (std::size_t i = 0; i < slots.approach.size(); ++i) {
    const int g = lowest[slots.approach[i]];
    out[n + i] = armed[g] ? -rates[g] : kApproachOff;
  }
}

void fired_guards(const RootSlots& slots, const int* roots, const double* guards, std::vector<std::uint8_t>& fired) {
  std::fill(fired.begin(), fired.end(), 0);
  for (int s = 0, n = slots.guard_slots(); s < n; ++s) {
    if (roots[s] == 0) continue;
    const int first = slots.begin[s], end = slots.begin[s + 1];
    if (!slots.grouped(s)) {
      fired[slots.members[first]] = 1;
      continue;
    }
    // CVODE stops at the first time the lowest is at or below zero; should rounding put
    // all of them above, the lowest is the one that crossed.
    double lowest = HUGE_VAL;
    for (int i = first; i < end; ++i) lowest = std::min(lowest, guards[slots.members[i]]);
    for (int i = first; i < end; ++i)
      if (guards[slots.members[i]] <= std::max(lowest, 0.0)) fired[slots.members[i]] = 1;
  }
}

bool is_observer(const Workspace& ws, int g) { return g == guard_table(*ws.model).apex; }

namespace {

void terminate(HybridState& h, Status s, std::string message) {
  h.terminal = true;
  h.status = s;
  h.message = std::move(message);
}

// A landing ends the run: it completed (ok), whatever the EPJ did. In integrated flight a
// joint is still free, so the robot has no one rate (omega_final stays NaN).
void landing(HybridState& h, Result& r, const Workspace& ws, double t, const std::string& what) {
  r.events.push_back({"land:" + what, t});
  r.t_land = t;
  if (ws.mode.epj == EpjState::open)
    terminate(h, Status::ok, "landed on " + what + " with the EPJ open (no single rate: omega_final undefined)");
  else
    terminate(h, Status::ok, "landed on " + what + " with a joint still free (no single rate: omega_final undefined)");
}

}  // namespace

bool apply_reset(Workspace& ws, HybridState& h, int g, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                 Result& r) {
  const Model& m = *ws.model;
  const GuardTable gt = guard_table(m);
  Mode mode = ws.mode;
  bool impact = false;
  if (g == gt.apex) {
    r.events.push_back({"apex", t});
    return false;
  }
  if (g == gt.epj) {
    switch (mode.epj) {
      case EpjState::shut:
        mode.epj = EpjState::at_stop;
        r.t_release = t;
        r.events.push_back({"epj_release", t});
        break;
      case EpjState::at_stop:
        mode.epj = EpjState::open;
        r.events.push_back({"epj_open", t});
        break;
      case EpjState::open:
        mode.epj = EpjState::relocked;
        r.t_relock = t;
        r.events.push_back({"epj_relock", t});
        impact = true;
        break;
      case EpjState::relocked: break;
    }
  } else if (g >= gt.contact0 && g < gt.stop0) {
    const int k = g - gt.contact0;
    if (mode.contact_active[k]) {
      mode.contact_active[k] = 0;
      r.events.push_back({"lift:" + m.contacts[k].name, t});
    } else if (h.airborne) {
      landing(h, r, ws, t, m.contacts[k].name);
      return false;
    } else {
      mode.contact_active[k] = 1;
      r.events.push_back({"touch:" + m.contacts[k].name, t});
      impact = true;
    }
  } else if (g >= gt.stop0 && g < gt.foot) {
    const int s = g - gt.stop0;
    if (mode.stops[s] == StopState::free) {
      mode.stops[s] = m.stops[s].lock ? StopState::locked : StopState::at_stop;
      r.events.push_back({"stop:" + m.stops[s].name, t});
      impact = true;
    } else if (mode.stops[s] == StopState::at_stop) {
      mode.stops[s] = StopState::free;
      r.events.push_back({"stop_release:" + m.stops[s].name, t});
    }
  } else if (g == gt.foot) {
    if (mode.foot_pinned) {
      mode.foot_pinned = false;
      r.events.push_back({"foot_lift", t});
    } else if (h.airborne) {
      landing(h, r, ws, t, m.foot.point.name);
      return false;
    } else {
      mode.foot_pinned = true;
      mode.foot_anchor = Vec2(world_point(q, m.foot.point.body, m.foot.point.local).x(), 0.0);
      r.events.push_back({"foot_touch", t});
      impact = true;
    }
  } else if (g == gt.slip_forward || g == gt.slip_backward) {
    r.events.push_back({"slip", t});
    terminate(h, Status::slip, "the foot's ground reaction left the friction cone (mu = " + format_number(m.foot.mu) + ")");
    return false;
  }
  (void)v;
  ws.set_mode(mode);
  return impact;
}

namespace {

// Unilateral rows of the current mode and how to release each.
struct Release {
  int row = -1;
  double value = 0;
};

// The most negative multiplier among the rows that may only push, if any is negative.
Release most_pulling(const Workspace& ws) {
  const RowLayout& L = ws.layout;
  Release worst;
  auto consider = [&](int row) {
    if (row >= 0 && ws.lambda[row] < worst.value) worst = {row, ws.lambda[row]};
  };
  if (ws.mode.epj == EpjState::at_stop) consider(L.epj_row);
  for (std::size_t s = 0; s < ws.mode.stops.size(); ++s)
    if (ws.mode.stops[s] == StopState::at_stop) consider(L.stop_row[s]);
  if (ws.mode.foot_pinned) consider(L.foot_row + 1);
  for (int row : L.contact_row) consider(row);
  return worst;
}

void release_row(Workspace& ws, int row, double t, Result& r) {
  const Model& m = *ws.model;
  const RowLayout& L = ws.layout;
  Mode mode = ws.mode;
  if (row == L.epj_row) {
    mode.epj = EpjState::open;
    r.events.push_back({"epj_open", t});
  } else if (L.foot_row >= 0 && row == L.foot_row + 1) {
    mode.foot_pinned = false;
    r.events.push_back({"foot_lift", t});
  } else {
    for (std::size_t s = 0; s < L.stop_row.size(); ++s)
      if (L.stop_row[s] == row) {
        mode.stops[s] = StopState::free;
        r.events.push_back({"stop_release:" + m.stops[s].name, t});
      }
    for (std::size_t k = 0; k < L.contact_row.size(); ++k)
      if (L.contact_row[k] == row) {
        mode.contact_active[k] = 0;
        r.events.push_back({"lift:" + m.contacts[k].name, t});
      }
  }
  ws.set_mode(mode);
}

// Whether the reset in progress touched a contact or the foot down through its disarmed
// guard: rearm_guards arms the guard of every constraint that holds, so a held one still
// disarmed was touched by this reset (before the first rearm nothing is armed or touched).
bool touched_while_disarmed(const Workspace& ws, const HybridState& h) {
  if (h.armed.empty()) return false;
  const GuardTable gt = guard_table(*ws.model);
  for (std::size_t k = 0; k < ws.mode.contact_active.size(); ++k)
    if (ws.mode.contact_active[k] && !h.armed[gt.contact0 + k]) return true;
  return ws.mode.foot_pinned && !h.armed[gt.foot];
}

}  // namespace

void settle(Workspace& ws, HybridState& h, double t, Eigen::VectorXd& q, Eigen::VectorXd& v, bool impact, Result& r) {
  const Model& m = *ws.model;
  const int max_passes = 4 + 2 * static_cast<int>(m.contacts.size() + m.stops.size());
  if (impact) {
    const double ke_before = energy(m, q, v).kinetic;
    const Eigen::VectorXd v_before = v;
    const bool grazing = touched_while_disarmed(ws, h);
    for (int pass = 0; pass < max_passes; ++pass) {
      v = v_before;
      apply_impulse(ws, q, v);
      const Release pull = most_pulling(ws);
      if (pull.row < 0 || grazing) break;
      release_row(ws, pull.row, t, r);
    }
    r.energy_dissipated += ke_before - energy(m, q, v).kinetic;
  }
  for (int pass = 0; pass < max_passes; ++pass) {
    if (!solve_dynamics(ws, q, v)) {
      h.terminal = true;
      h.status = Status::solver_failure;
      h.message = "degenerate constraint set at t = " + format_number(t) + " (dependent constraint rows)";
      return;
    }
    const Release pull = most_pulling(ws);
    if (pull.row < 0) {
      // The slip guards only see a crossing: a reaction that starts outside the friction cone
      // (at t = 0, or right after a reset) would otherwise never be caught.
      if (ws.mode.foot_pinned &&
          std::abs(ws.lambda[ws.layout.foot_row]) > m.foot.mu * ws.lambda[ws.layout.foot_row + 1]) {
        r.events.push_back({"slip", t});
        terminate(h, Status::slip, "the foot's ground reaction is outside the friction cone (mu = " + format_number(m.foot.mu) + ")");
      }
      break;
    }
    release_row(ws, pull.row, t, r);
  }
}

}  // namespace jumpsim
