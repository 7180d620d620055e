#include "flight.hpp"

#include "kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace jumpsim {

namespace {

Vec2 system_com(const Model& m, const Eigen::VectorXd& q) {
  Vec2 c = Vec2::Zero();
  for (std::size_t b = 0; b < m.bodies.size(); ++b) c += m.bodies[b].mass * body_com(q, static_cast<int>(b));
  return c / m.total_mass();
}

}  // namespace

Ballistic make_ballistic(const Model& m, double t0, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  Ballistic b;
  b.t0 = t0;
  b.q0 = q;
  b.gravity = m.gravity;
  b.com0 = system_com(m, q);
  b.vcom0 = system_com(m, v);  // linear in the coordinates, so the same weights give the CoM velocity
  // All bodies share one rate after the last lock; the mass-weighted mean is exact then and
  // the best rigid estimate otherwise.
  double L = 0, I = 0;
  for (std::size_t i = 0; i < m.bodies.size(); ++i) {
    const int k = static_cast<int>(i);
    const Body& body = m.bodies[i];
    const Vec2 r = body_com(q, k) - b.com0;
    const Vec2 u = Vec2(v[3 * k], v[3 * k + 1]) - b.vcom0;
    L += body.inertia * v[3 * k + 2] + body.mass * cross(r, u);
    I += body.inertia + body.mass * r.squaredNorm();
  }
  b.omega = L / I;
  return b;
}

Vec2 Ballistic::com_at(double t) const {
  const double s = t - t0;
  return com0 + vcom0 * s - Vec2(0.0, 0.5 * gravity * s * s);
}

void Ballistic::state_at(double t, Eigen::VectorXd& q, Eigen::VectorXd& v) const {
  const double s = t - t0;
  const Vec2 c = com_at(t);
  const Vec2 vc = vcom0 - Vec2(0.0, gravity * s);
  const int nb = static_cast<int>(q0.size() / 3);
  q.resize(q0.size());
  v.resize(q0.size());
  for (int k = 0; k < nb; ++k) {
    const Vec2 r = rotate(omega * s, body_com(q0, k) - com0);
    q.segment<2>(3 * k) = c + r;
    q[3 * k + 2] = q0[3 * k + 2] + omega * s;
    v.segment<2>(3 * k) = vc + omega * perp(r);
    v[3 * k + 2] = omega;
  }
}

double Ballistic::apex_time() const { return t0 + std::max(0.0, vcom0.y() / gravity); }

namespace {

// Each contact point as (CoM offset at t0): y(t) = com_y(t) + [R(omega s) r0]_y.
struct FlightPoint {
  int contact;
  Vec2 r0;
};

double largest_reach(const std::vector<FlightPoint>& pts) {
  double reach = 0;
  for (const FlightPoint& p : pts) reach = std::max(reach, p.r0.norm());
  return reach;
}

// No point is lower than the CoM minus its distance from it, so nothing can touch the
// ground while the CoM is higher than `reach` (plus a margin): the scan skips that window.
struct ClearWindow {
  double from = 0, to = 0;  // empty when from >= to
};
ClearWindow clear_window(const Ballistic& b, double reach) {
  ClearWindow w;
  if (b.gravity <= 0) return w;
  const double clearance = b.com0.y() - (reach + 1e-6);
  const double vy = b.vcom0.y();
  // com_y(t0 + s) - (reach + margin) = clearance + vy s - g/2 s^2, a downward parabola.
  const double disc = vy * vy + 2 * b.gravity * clearance;
  if (disc <= 0) return w;
  const double root = std::sqrt(disc);
  w.from = b.t0 + std::max(0.0, (vy - root) / b.gravity);
  w.to = b.t0 + (vy + root) / b.gravity;
  return w;
}

}  // namespace

Touchdown find_touchdown(const Model& m, const Ballistic& b, double t_end) {
  std::vector<FlightPoint> pts;
  pts.reserve(m.contacts.size() + 1);
  auto add = [&](int contact, const BodyPoint& p) {
    pts.push_back({contact, world_point(b.q0, p.body, p.local) - b.com0});
  };
  for (std::size_t k = 0; k < m.contacts.size(); ++k) add(static_cast<int>(k), m.contacts[k]);
  add(-1, m.foot.point);

  // The rigid motion at t, shared by every point: its CoM's height and vertical velocity and
  // the turn since t0. A point's height is com_y + [R r0]_y; d/dt [R r0]_y = omega [R r0]_x and
  // d/dt [R r0]_x = -omega [R r0]_y give its rate and acceleration.
  struct Pose {
    double com_y, vy;
    SinCos turn;
  };
  auto pose_at = [&](double t) {
    const double s = t - b.t0;
    return Pose{b.com_at(t).y(), b.vcom0.y() - b.gravity * s, sin_cos(b.omega * s)};
  };
  auto height = [](const FlightPoint& p, const Pose& x) { return x.com_y + (x.turn.s * p.r0.x() + x.turn.c * p.r0.y()); };
  auto rate = [&](const FlightPoint& p, const Pose& x) {
    return x.vy + b.omega * (x.turn.c * p.r0.x() - x.turn.s * p.r0.y());
  };
  auto acceleration = [&](const FlightPoint& p, const Pose& x) {
    return -b.gravity - b.omega * b.omega * (x.turn.s * p.r0.x() + x.turn.c * p.r0.y());
  };
  // The first time at which f <= 0 in (lo, hi], given f(lo) > 0 >= f(hi) and df = f', to
  // 1e-15 relative: Newton steps kept inside the bracket (a bisection when one would leave it),
  // and once a step falls below the tolerance the other side of the root is probed, so that the
  // bracket closes around it. Returns the bracket's upper end, where f <= 0.
  auto first_crossing = [](auto&& f, auto&& df, double lo, double hi) {
    const double tol = 1e-15 * std::max(1.0, std::abs(hi));
    double t = 0.5 * (lo + hi);
    for (int i = 0; i < 200 && hi - lo > tol; ++i) {
      const double ft = f(t);
      (ft > 0 ? lo : hi) = t;
      double next = t - ft / df(t);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (std::abs(next - t) <= 0.5 * tol) {  // converged: probe just across the root
        const double across = ft > 0 ? std::min(next + tol, hi) : std::max(next - tol, lo);
        (f(across) > 0 ? lo : hi) = across;
        next = 0.5 * (lo + hi);
      }
      t = next;
    }
    return hi;
  };

  // Each height is a parabola plus rho sin(omega s + phase): its second derivative,
  // -g - rho omega^2 sin(.), hardly changes over a tenth of a radian of turn, so an interval
  // that short holds at most one extremum of each height (a dip we then bracket).
  const double dt = std::min(2e-3, 0.1 / std::max(std::abs(b.omega), 1e-9));
  Touchdown td;
  const ClearWindow clear = clear_window(b, largest_reach(pts));
  double a = b.t0;
  while (a < t_end && !td.found) {
    if (a >= clear.from && a < clear.to) {
      a = clear.to;
      continue;
    }
    double c = std::min(a + dt, t_end);
    if (a < clear.from) c = std::min(c, clear.from);
    const Pose pa = pose_at(a), pc = pose_at(c);
    for (const FlightPoint& p : pts) {
      const double ya = height(p, pa), yc = height(p, pc);
      double hit = -1;
      auto h = [&](double t) { return height(p, pose_at(t)); };
      auto dh = [&](double t) { return rate(p, pose_at(t)); };
      if (ya > 0 && yc <= 0) {
        hit = first_crossing(h, dh, a, c);
      } else if (ya > 0 && yc > 0 && rate(p, pa) < 0 && rate(p, pc) > 0) {  // a dip inside the interval
        const double tmin = first_crossing([&](double t) { return -rate(p, pose_at(t)); },
                                           [&](double t) { return -acceleration(p, pose_at(t)); }, a, c);
        if (height(p, pose_at(tmin)) <= 0) hit = first_crossing(h, dh, a, tmin);
      }
      if (hit >= 0 && (!td.found || hit < td.t)) td = {true, hit, p.contact};
    }
    a = c;
  }
  return td;
}

}  // namespace jumpsim
