// jumpsim: command line. User errors print one line and exit 2; a physically failed
// simulation is a result (exit 0) with its status; any other exception is a bug, reported
// in one line with exit 3.
#include "core/load.hpp"
#include "core/outputs.hpp"
#include "core/simulate.hpp"

#include <CLI/CLI.hpp>

#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace {

constexpr int kExitUserError = 2;
constexpr int kExitInternalError = 3;

// Every message is one line on stderr: line breaks (from a --set value, say) are escaped.
std::string one_line(const std::string& message) {
  std::string out;
  for (const char c : message) {
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else out += c;
  }
  return out;
}

std::vector<jumpsim::Override> parse_overrides(const std::vector<std::string>& sets, const std::string& file) {
  std::vector<jumpsim::Override> out;
  for (const auto& s : sets) out.push_back(jumpsim::parse_override(s, file));
  return out;
}

int run_command(const std::string& model_path, const std::vector<std::string>& sets, bool json, const std::string& trajectory) {
  const jumpsim::Model model = jumpsim::load_model_file(model_path, parse_overrides(sets, model_path));
  std::ofstream traj_file;
  std::unique_ptr<jumpsim::TrajectoryWriter> writer;
  jumpsim::SimulationOptions options;
  if (!trajectory.empty()) {
    traj_file.open(trajectory);
    if (!traj_file) throw jumpsim::InputError(trajectory, "", "cannot write trajectory file");
    writer = std::make_unique<jumpsim::TrajectoryWriter>(traj_file, model);
    options.trajectory = writer.get();
  }
  const jumpsim::Result r = jumpsim::simulate(model, options);
  if (json)
    std::cout << jumpsim::result_to_json(model, r).dump(2) << "\n";
  else
    jumpsim::print_summary(std::cout, model, r);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"jumpsim: simulate and design small jumping robots with an elastic passive joint (EPJ)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(JUMPSIM_VERSION) + " (" + JUMPSIM_GIT_COMMIT + ")");

  std::string model_path, trajectory;
  std::vector<std::string> sets;
  bool json = false;
  auto* run = app.add_subcommand("run", "simulate one jump of MODEL.json");
  run->add_option("model", model_path, "model file (JSON)")->required();
  run->add_option("--set", sets, "override a model value: /json/pointer=VALUE (VALUE is JSON; repeatable)");
  run->add_flag("--json", json, "print the result as one JSON object");
  run->add_option("--trajectory", trajectory, "write the trajectory to this CSV file");

  std::string validate_path;
  std::vector<std::string> validate_sets;
  auto* validate = app.add_subcommand("validate", "load, check and assemble MODEL.json (exit 0 or 2)");
  validate->add_option("model", validate_path, "model file (JSON)")->required();
  validate->add_option("--set", validate_sets, "override a model value: /json/pointer=VALUE");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << one_line(std::string("jumpsim: ") + e.what()) << "\n";
    return kExitUserError;
  }

  try {
    if (*run) return run_command(model_path, sets, json, trajectory);
    if (*validate) {
      const jumpsim::Model m = jumpsim::load_model_file(validate_path, parse_overrides(validate_sets, validate_path));
      std::cout << validate_path << ": ok (" << m.bodies.size() << " bodies, " << m.joints.size() << " joints, "
                << m.contacts.size() << " contact points)\n";
      return 0;
    }
  } catch (const jumpsim::InputError& e) {
    std::cerr << one_line(e.what()) << "\n";
    return kExitUserError;
  } catch (const std::exception& e) {
    std::cerr << one_line(std::string("jumpsim: internal error: ") + e.what()) << "\n";
    return kExitInternalError;
  } catch (...) {
    std::cerr << "jumpsim: internal error: unknown exception\n";
    return kExitInternalError;
  }
  return 0;
}
