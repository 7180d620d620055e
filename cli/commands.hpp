// Subcommands of the jumpsim executable that live outside main.cpp: `init` (a starter model)
// and `validate` (a model, with its assembled pose on request, or a study). Each returns the
// exit code; a user error is thrown as jumpsim::InputError (exit 2, one line).
#pragma once

#include <string>
#include <vector>

namespace jumpsim::cli {

// The names `jumpsim init --template` accepts, in the order its help lists them.
std::vector<std::string> template_names();

// Writes the starter model `name` to `path`, which must not exist yet (never overwritten).
int init_command(const std::string& name, const std::string& path);

struct ValidateArgs {
  std::string file;
  std::vector<std::string> sets;
  bool pose = false;  // print the assembled crouch: bodies, points, joints, EPJ, contacts
  bool json = false;  // the pose as one JSON object (world frame, SI units)
};

// A model (loaded, checked and assembled) or a study (a file with a "sweep" or "optimize"
// block: checked as `sweep` or `optimize` would before their first simulation).
int validate_command(const ValidateArgs& a);

}  // namespace jumpsim::cli
