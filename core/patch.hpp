// A sweep's values set straight into a loaded model, instead of into its JSON document that
// is then read again: the values a study varies most (the EPJ's spring, its joint's position
// and whether it is on; the torsion springs; the bodies' mass and inertia; gravity, friction
// and the given joint angles). Each is checked by the reader's own rule (obeys), and what
// depends on it is derived again by the loader's own functions (place_epj, the assembly of
// the initial pose), so a patched model is the model load_model would give.
//
// A value the patch refuses is not an error of the patch: the caller loads the document
// instead, and load_model then either reports what is wrong, as it would have anyway, or
// loads a model the patch was too strict for.
#pragma once

#include "model.hpp"

#include <string>
#include <vector>

namespace jumpsim {

struct PatchTarget {
  std::string pointer;   // a JSON pointer into the model document, arrays by index (resolve_names)
  bool boolean = false;  // the value is true/false (as 1/0), else a number
};

class ModelPatch {
 public:
  // The patch of `targets` into models loaded like `base`. patchable() is false when one of
  // them is not a value this patch sets, or not of its type (then every point is loaded).
  ModelPatch(const Model& base, const std::vector<PatchTarget>& targets);
  bool patchable() const { return patchable_; }
  const std::string& unpatchable() const { return unpatchable_; }  // why not: the first pointer it cannot set

  // Sets values[i] at targets[i] into `model`, a copy of the base model (or a model this patch
  // has set before), and derives what depends on them: the pose only if a value it depends
  // on differs from the model's. False, leaving the model to be discarded, when load_model
  // might refuse one of the values or its pose: the caller loads the document then (a model
  // patched again after a refusal is still right: its pose is marked to be derived again).
  bool apply(Model& model, const double* values) const;

 private:
  enum class Field {
    gravity, friction, epj_enabled, epj_stiffness, epj_natural_length, epj_damping, epj_joint_x, epj_joint_y,
    torsion_stiffness, torsion_rest_angle, torsion_preload, torsion_damping, body_mass, body_inertia, joint_angle
  };
  struct Setter {
    Field field;
    int index = -1;  // the body, joint or torsion spring
  };
  bool compile(const Model& base, const PatchTarget& target, Setter& out);
  void refuse(const std::string& pointer);  // every point is loaded

  std::vector<Setter> setters_;
  bool patchable_ = true, places_epj_ = false, assembles_ = false;
  std::string unpatchable_;
};

}  // namespace jumpsim
