// `jumpsim validate`: a model, with its assembled crouch on request, or a study.
#include "commands.hpp"

#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/load.hpp"
#include "core/outputs.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace jumpsim::cli {

namespace {

using nlohmann::json;

json xy(const Vec2& p) { return json::array({p.x(), p.y()}); }

// The robot as assembled at t = 0 (Model::initial_q), in the world frame: x forward, y up,
// ground at y = 0, m and rad. Everything a drawing needs, so that no script re-implements the
// kinematics.
json pose_to_json(const Model& m) {
  const Eigen::VectorXd& q = m.initial_q;
  json bodies = json::array();
  Vec2 com = Vec2::Zero();
  for (std::size_t i = 0; i < m.bodies.size(); ++i) {
    const Body& b = m.bodies[i];
    const int bi = static_cast<int>(i);
    json outline = json::array(), points = json::object();
    for (const Vec2& v : b.outline) outline.push_back(xy(world_point(q, bi, v - b.com)));
    for (const NamedPoint& p : b.points) points[p.name] = xy(world_point(q, bi, p.local - b.com));
    bodies.push_back({{"name", b.name}, {"mass", b.mass}, {"com", xy(body_com(q, bi))}, {"theta", body_angle(q, bi)},
                      {"outline", outline}, {"points", points}});
    com += b.mass * body_com(q, bi);
  }
  com /= m.total_mass();
  json joints = json::array();
  for (std::size_t i = 0; i < m.joints.size(); ++i) {
    const Joint& j = m.joints[i];
    joints.push_back({{"name", j.name}, {"parent", m.bodies[j.parent].name}, {"child", m.bodies[j.child].name},
                      {"at", xy(world_point(q, j.parent, j.parent_point))}, {"angle", joint_angle(m, q, static_cast<int>(i))}});
  }
  json contacts = json::array();
  for (std::size_t c = 0; c < m.contacts.size(); ++c) {
    bool initial = false;
    for (const int k : m.initial_contacts) initial = initial || k == static_cast<int>(c);
    contacts.push_back({{"name", m.contacts[c].name}, {"at", xy(world_point(q, m.contacts[c].body, m.contacts[c].local))},
                        {"initial", initial}});
  }
  json epj = nullptr;
  if (m.has_epj()) {
    const Epj& e = m.epj;
    const Vec2 o = world_point(q, e.body, e.joint_point() - m.bodies[e.body].com);
    const Vec2 c = world_point(q, e.module, epj_point_c(m)), d = world_point(q, e.body, epj_point_d(m));
    const SpringState spring = epj_spring(m, q, Eigen::VectorXd::Zero(q.size()));
    epj = {{"enabled", e.enabled}, {"body", m.bodies[e.body].name}, {"module", m.bodies[e.module].name},
           {"O", xy(o)}, {"C", xy(c)}, {"D", xy(d)}, {"phi", epj_phi(m, q)}, {"phi0", e.phi0},
           {"spring_length", spring.length}, {"natural_length", e.natural_length}, {"spring_force", spring.tension}};
  }
  return {{"model", m.source},
          {"frame", "world: x forward, y up, ground at y = 0; m, rad, kg, N"},
          {"mass", m.total_mass()},
          {"com", xy(com)},
          {"bodies", bodies},
          {"joints", joints},
          {"epj", epj},
          {"foot", {{"name", m.foot.point.name}, {"at", xy(world_point(q, m.foot.point.body, m.foot.point.local))}}},
          {"contacts", contacts}};
}

void print_pose_text(std::ostream& out, const Model& m) {
  const json p = pose_to_json(m);
  auto mm = [](const json& v) {
    const auto rounded = [](double m) { return std::abs(m) < 5e-6 ? 0.0 : m * 1e3; };  // no "-0.00" for a rounding error
    std::ostringstream s;
    s << std::fixed << std::setprecision(2) << "(" << rounded(v[0].get<double>()) << ", " << rounded(v[1].get<double>()) << ") mm";
    return s.str();
  };
  out << "assembled crouch (world frame, x forward, y up, ground at y = 0):\n";
  for (const json& b : p["bodies"]) {
    out << "  " << b["name"].get<std::string>() << ": CoM " << mm(b["com"]) << ", pitch " << std::fixed << std::setprecision(2)
        << b["theta"].get<double>() * 180.0 / M_PI << " deg\n";
    for (const auto& [name, at] : b["points"].items()) out << "    " << name << " " << mm(at) << "\n";
  }
  for (const json& j : p["joints"])
    out << "  joint " << j["name"].get<std::string>() << " at " << mm(j["at"]) << ", angle " << std::fixed << std::setprecision(2)
        << j["angle"].get<double>() * 180.0 / M_PI << " deg\n";
  if (!p["epj"].is_null()) {
    const double outside = epj_c_outside_module(m);
    std::ostringstream where;
    where << std::fixed << std::setprecision(2);
    const std::string module = p["epj"]["module"];
    if (outside > 0) where << outside * 1e3 << " mm outside the outline of " << module;
    else where << "on " << module << " (on or inside its outline)";
    out << "  EPJ spring ends: C " << mm(p["epj"]["C"]) << " " << where.str() << ", D "
        << mm(p["epj"]["D"]) << " on " << p["epj"]["body"].get<std::string>() << "\n";
  }
  if (!p["epj"].is_null())
    out << "  EPJ spring: length " << std::setprecision(2) << p["epj"]["spring_length"].get<double>() * 1e3 << " mm (natural "
        << p["epj"]["natural_length"].get<double>() * 1e3 << " mm), phi " << p["epj"]["phi"].get<double>() * 180.0 / M_PI << " deg\n";
  out << "  foot " << p["foot"]["name"].get<std::string>() << " at " << mm(p["foot"]["at"]) << "; robot CoM " << mm(p["com"]) << "\n";
  out.unsetf(std::ios::floatfield);
}

}  // namespace

void print_pose(std::ostream& out, const Model& model, bool json) {
  if (json) out << json_text(pose_to_json(model)) << "\n";
  else print_pose_text(out, model);
}

}  // namespace jumpsim::cli
