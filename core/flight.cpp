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
  auto add = [&](int contact, const BodyPoint& p) {
    pts.push_back({contact, world_point(b.q0, p.body, p.local) - b.com0});
  };
  for (std::size_t k = 0; k < m.contacts.size(); ++k) add(static_cast<int>(k), m.contacts[k]);
  add(-1, m.foot.point);

  auto height = [&](const FlightPoint& p, double t) { return b.com_at(t).y() + rotate(b.omega * (t - b.t0), p.r0).y(); };
  auto rate = [&](const FlightPoint& p, double t) {
    return b.vcom0.y() - b.gravity * (t - b.t0) + b.omega * perp(rotate(b.omega * (t - b.t0), p.r0)).y();
  };
  auto bisect = [](auto&& f, double lo, double hi) {  // f(lo) > 0 >= f(hi)
    for (int i = 0; i < 200 && hi - lo > 1e-15 * std::max(1.0, std::abs(hi)); ++i) {
      const double mid = 0.5 * (lo + hi);
      (f(mid) > 0 ? lo : hi) = mid;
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
    for (const FlightPoint& p : pts) {
      const double ya = height(p, a), yc = height(p, c);
      double hit = -1;
      if (ya > 0 && yc <= 0) {
        hit = bisect([&](double t) { return height(p, t); }, a, c);
      } else if (ya > 0 && yc > 0 && rate(p, a) < 0 && rate(p, c) > 0) {  // a dip inside the interval
        const double tmin = bisect([&](double t) { return -rate(p, t); }, a, c);
        if (height(p, tmin) <= 0) hit = bisect([&](double t) { return height(p, t); }, a, tmin);
      }
      if (hit >= 0 && (!td.found || hit < td.t)) td = {true, hit, p.contact};
    }
    a = c;
  }
  return td;
}

}  // namespace jumpsim
