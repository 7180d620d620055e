// The discrete state of the hybrid system: which constraints hold right now.
#pragma once

#include "model.hpp"

#include <cstdint>
#include <vector>

namespace jumpsim {

enum class EpjState : std::uint8_t {
  shut,      // switch closed: the EPJ is a weld
  at_stop,   // switch open, phi = phi0 held by the one-sided stop
  open,      // phi > phi0, spring-loaded revolute joint
  relocked,  // switch closed again after the flight phase: a weld for good
};

enum class StopState : std::uint8_t { free, at_stop, locked };

struct Mode {
  bool foot_pinned = true;
  Vec2 foot_anchor = Vec2::Zero();  // world point the foot is pinned to
  EpjState epj = EpjState::shut;
  std::vector<std::uint8_t> contact_active;  // per Model::contacts
  std::vector<StopState> stops;              // per Model::stops

  bool on_ground() const {
    if (foot_pinned) return true;
    for (auto c : contact_active)
      if (c) return true;
    return false;
  }
};

// Where each constraint's rows sit in the stacked Jacobian for the current mode.
// A unilateral constraint has one row; its multiplier is the pushing force (>= 0 while it holds).
struct RowLayout {
  int rows = 0;
  int internal_rows = 0;  // rows [0, internal_rows) join bodies to each other, the rest hold them on the ground
  int epj_row = -1;
  int foot_row = -1;                // x row; y row (normal) is foot_row + 1
  std::vector<int> stop_row;        // -1 if inactive
  std::vector<int> contact_row;     // -1 if inactive
};

Mode initial_mode(const Model& model);
RowLayout layout_rows(const Model& model, const Mode& mode);
void layout_rows(const Model& model, const Mode& mode, RowLayout& out);  // reusing out's storage

}  // namespace jumpsim
