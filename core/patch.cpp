#include "patch.hpp"

#include "assemble.hpp"
#include "load.hpp"

#include <cstdlib>
#include <string>
#include <vector>

namespace jumpsim {

namespace {

// An array index as the document spells it (digits, no leading zero), below size; else -1.
int index_of(const std::string& token, std::size_t size) {
  if (token.empty() || token.size() > 9 || (token.size() > 1 && token[0] == '0')) return -1;
  for (char c : token)
    if (c < '0' || c > '9') return -1;
  const int i = std::atoi(token.c_str());
  return static_cast<std::size_t>(i) < size ? i : -1;
}

// Whether the EPJ's pin is (to far within the loader's 1e-12 m) at a contact point or the foot
// on the body or the module: the loader merges a contact with the points a joint pins to it
// (add_contact), so there moving the pin may change the contacts.
bool epj_pin_meets_contact(const Model& m) {
  const Joint& j = m.joints[m.epj_joint];
  const auto at_pin = [&](const BodyPoint& p) {
    return (p.body == j.parent && (p.local - j.parent_point).norm() < 1e-9) ||
           (p.body == j.child && (p.local - j.child_point).norm() < 1e-9);
  };
  if (at_pin(m.foot.point)) return true;
  for (const BodyPoint& c : m.contacts)
    if (at_pin(c)) return true;
  for (int b : {j.parent, j.child})
    for (const Vec2& vertex : m.bodies[b].outline)
      if (at_pin({"", b, vertex - m.bodies[b].com})) return true;
  return false;
}

}  // namespace

ModelPatch::ModelPatch(const Model& base, const std::vector<PatchTarget>& targets) {
  for (const PatchTarget& t : targets) {
    Setter s{Field::gravity};
    if (!compile(base, t, s)) {
      refuse(t.pointer);
      return;
    }
    setters_.push_back(s);
  }
  if (places_epj_ && epj_pin_meets_contact(base)) refuse("/epj/joint_x");
}

void ModelPatch::refuse(const std::string& pointer) {
  patchable_ = places_epj_ = assembles_ = false;
  unpatchable_ = pointer;
  setters_.clear();
}

bool ModelPatch::compile(const Model& m, const PatchTarget& target, Setter& out) {
  std::vector<std::string> k;
  if (!pointer_tokens(target.pointer, k)) return false;
  const auto set = [&](Field field, int index = -1) {
    out = {field, index};
    return !target.boolean || field == Field::epj_enabled;
  };
  if (k.size() == 1 && k[0] == "gravity") return set(Field::gravity);
  if (k.size() == 2 && k[0] == "ground" && k[1] == "mu") return set(Field::friction);
  if (k.size() == 2 && k[0] == "epj" && m.has_epj()) {
    if (k[1] == "enabled") return target.boolean && set(Field::epj_enabled);
    if (k[1] == "stiffness") return set(Field::epj_stiffness);
    if (k[1] == "natural_length") return set(Field::epj_natural_length);
    if (k[1] == "damping") return set(Field::epj_damping);
    if (k[1] == "joint_x" || k[1] == "joint_y") {
      places_epj_ = assembles_ = true;
      return set(k[1] == "joint_x" ? Field::epj_joint_x : Field::epj_joint_y);
    }
    return false;
  }
  if (k.size() != 3) return false;
  if (k[0] == "torsion_springs") {
    const int i = index_of(k[1], m.torsion_springs.size());
    if (i < 0) return false;
    if (k[2] == "stiffness") return set(Field::torsion_stiffness, i);
    if (k[2] == "rest_angle") return set(Field::torsion_rest_angle, i);
    if (k[2] == "preload") return set(Field::torsion_preload, i);
    if (k[2] == "damping") return set(Field::torsion_damping, i);
    return false;
  }
  if (k[0] == "bodies") {
    const int i = index_of(k[1], m.bodies.size());
    if (i < 0) return false;
    if (k[2] == "mass") return set(Field::body_mass, i);
    if (k[2] == "inertia") return set(Field::body_inertia, i);
    return false;
  }
  if (k[0] == "joints" && k[2] == "angle") {
    // The document's joints come first in the model's, the EPJ's after them.
    const int i = index_of(k[1], m.joints.size());
    if (i < 0 || i == m.epj_joint || !m.joints[i].has_initial_angle) return false;
    assembles_ = true;
    return set(Field::joint_angle, i);
  }
  return false;
}

bool ModelPatch::apply(Model& m, const double* values) const {
  // The pose is derived again only when a value it depends on changes (a grid's inner axis
  // often leaves the pin where it was), or when a refused point left it half set (marked by
  // an empty initial_q): otherwise m's pose is already its values'.
  const bool derives_pose = places_epj_ || assembles_;
  bool pose_moved = derives_pose && m.initial_q.size() != m.dof_coordinates();
  const auto refused = [&] {
    if (derives_pose) m.initial_q.resize(0);
    return false;
  };
  for (std::size_t i = 0; i < setters_.size(); ++i) {
    const double v = values[i];
    const auto rule = [&](NumberRule r, double& field) {
      if (!obeys(r, v)) return false;
      field = v;
      return true;
    };
    const Setter& s = setters_[i];
    bool ok = true;
    switch (s.field) {
      case Field::gravity: ok = rule(NumberRule::non_negative, m.gravity); break;
      case Field::friction: ok = rule(NumberRule::positive, m.foot.mu); break;
      case Field::epj_enabled: m.epj.enabled = v != 0; break;
      case Field::epj_stiffness: ok = rule(NumberRule::positive, m.epj.stiffness); m.epj_spring.stiffness = v; break;
      case Field::epj_natural_length:
        ok = rule(NumberRule::positive, m.epj.natural_length);
        m.epj_spring.natural_length = v;
        break;
      case Field::epj_damping: ok = rule(NumberRule::non_negative, m.epj.damping); m.epj_spring.damping = v; break;
      case Field::epj_joint_x:
        pose_moved |= v != m.epj.joint_x;
        ok = rule(NumberRule::finite, m.epj.joint_x);
        break;
      case Field::epj_joint_y:
        pose_moved |= v != m.epj.joint_y;
        ok = rule(NumberRule::finite, m.epj.joint_y);
        break;
      case Field::torsion_stiffness: ok = rule(NumberRule::positive, m.torsion_springs[s.index].stiffness); break;
      case Field::torsion_rest_angle: ok = rule(NumberRule::finite, m.torsion_springs[s.index].rest_angle); break;
      case Field::torsion_preload: ok = rule(NumberRule::finite, m.torsion_springs[s.index].preload); break;
      case Field::torsion_damping: ok = rule(NumberRule::non_negative, m.torsion_springs[s.index].damping); break;
      case Field::body_mass: ok = rule(NumberRule::positive, m.bodies[s.index].mass); break;
      case Field::body_inertia: ok = rule(NumberRule::positive, m.bodies[s.index].inertia); break;
      case Field::joint_angle:
        pose_moved |= v != m.joints[s.index].initial_angle || v != m.joints[s.index].angle_guess;
        ok = rule(NumberRule::finite, m.joints[s.index].initial_angle);
        m.joints[s.index].angle_guess = v;  // the reader's default guess is the angle
        break;
    }
    if (!ok) return refused();
  }
  if (!pose_moved) return true;
  if (places_epj_) {
    place_epj(m);
    if (epj_pin_meets_contact(m)) return refused();
  }
  if (assembles_) {
    try {
      m.initial_q = assemble_initial_pose(m);
    } catch (const InputError&) {
      return refused();
    }
  }
  return true;
}

}  // namespace jumpsim
