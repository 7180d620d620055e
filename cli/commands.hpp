// Parts of the jumpsim executable that live outside main.cpp: `init` (a starter model) and the
// assembled pose that `validate --pose` prints. A user error is thrown as jumpsim::InputError
// (exit 2, one line).
#pragma once

#include "core/model.hpp"

#include <iosfwd>
#include <string>
#include <vector>

namespace jumpsim::cli {

// The names `jumpsim init --template` accepts, in the order its help lists them.
std::vector<std::string> template_names();

// Writes the starter model `name` to `path`, which must not exist yet (never overwritten).
int init_command(const std::string& name, const std::string& path);

// `validate --pose`: the model's assembled crouch (bodies, points, joints, the EPJ, the contacts,
// world frame) as text, or as one JSON object (SI units).
void print_pose(std::ostream& out, const Model& model, bool json);

}  // namespace jumpsim::cli
