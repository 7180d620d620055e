// The initial crouched pose: from the joint angles of the model to body coordinates, by
// solving every closure of the initial mode (joints, couplings, shut EPJ, foot pinned,
// initial contacts on the ground) together with the given joint angles.
#pragma once

#include "model.hpp"

#include <Eigen/Core>

namespace jumpsim {

// Returns q at t = 0 (robot at rest). Throws InputError if the pose cannot be assembled:
// the angles leave the robot under- or over-determined, Newton does not converge, or the
// pose puts an outline point below the ground or a joint beyond its stop.
Eigen::VectorXd assemble_initial_pose(const Model& model);

}  // namespace jumpsim
