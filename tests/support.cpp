#include "support.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace jumpsim::test {

std::string source_path(const std::string& relative) { return std::string(JUMPSIM_SOURCE_DIR) + "/" + relative; }

nlohmann::json read_document(const std::string& relative) { return read_json_file(source_path(relative)); }

nlohmann::json prototype_document() { return read_document("configs/prototype.json"); }
nlohmann::json compression_prototype_document() { return read_document("configs/alternatives/prototype_compression.json"); }

Model model_from(const nlohmann::json& document, const std::string& name) { return load_model(document, name); }

nlohmann::json box_document() {
  return {{"gravity", 9.81},
          {"bodies", nlohmann::json::array({{{"name", "box"}, {"mass", 2.0}, {"inertia", 0.05}, {"com", {0.0, 0.0}},
                                   {"angle", 0.0}, {"points", {{"foot", {0.02, -0.05}}}},
                                   {"outline", {{-0.1, -0.05}, {0.1, -0.05}, {0.1, 0.05}, {-0.1, 0.05}}}}})},
          {"ground", {{"foot", "box.foot"}}}};
}

std::string write_temp(const std::string& text, const std::string& suffix) {
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/jumpsim_test_XXXXXX" + suffix;
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const int fd = mkstemps(buf.data(), static_cast<int>(suffix.size()));
  if (fd < 0) throw std::runtime_error("mkstemps failed");
  close(fd);
  std::ofstream(buf.data()) << text;
  return buf.data();
}

nlohmann::json without_opening_stops(nlohmann::json doc) {
  nlohmann::json& stops = doc["stops"];
  for (std::size_t i = stops.size(); i-- > 0;)
    if (stops[i]["joint"] == "epj") stops.erase(i);
  return doc;
}

nlohmann::json without_module_origin(nlohmann::json doc) {
  nlohmann::json& epj = doc["epj"];
  if (!epj.contains("module_origin")) return doc;
  const double dx = epj["module_origin"][0].get<double>() - epj["joint_x"].get<double>();
  const double dy = epj["module_origin"][1].get<double>() - epj["joint_y"].get<double>();
  for (nlohmann::json& body : doc["bodies"]) {
    if (body["name"] != epj["module"]) continue;
    const auto shift = [&](nlohmann::json& p) { p[0] = p[0].get<double>() + dx, p[1] = p[1].get<double>() + dy; };
    shift(body["com"]);
    for (auto& [name, p] : body["points"].items()) shift(p);
    for (nlohmann::json& p : body["outline"])
      if (!p.is_string()) shift(p);  // a named vertex moves with its point
  }
  epj.erase("module_origin");
  return doc;
}

nlohmann::json with(nlohmann::json doc, const std::string& pointer, const nlohmann::json& value) {
  doc[nlohmann::json::json_pointer(resolve_names(doc, pointer))] = value;
  return doc;
}

nlohmann::json without(nlohmann::json doc, const std::string& pointer) {
  const nlohmann::json::json_pointer p(resolve_names(doc, pointer));
  if (doc.at(p.parent_pointer()).erase(p.back()) != 1) throw std::runtime_error(pointer + " is not in the document");
  return doc;
}

std::string prototype_text_with_literal(const std::string& pointer, const std::string& literal) {
  const std::string marker = "@@literal@@";
  std::string text = with(prototype_document(), pointer, marker).dump(2);
  const auto at = text.find("\"" + marker + "\"");
  if (at == std::string::npos) throw std::runtime_error("marker not found for " + pointer);
  return text.replace(at, marker.size() + 2, literal);
}

TempFile::~TempFile() { std::remove(path.c_str()); }

TempDir::TempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "jumpsim_test_XXXXXX").string();
  if (!mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
  path = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path, ec);
}

std::string TempDir::file(const std::string& name) const { return (std::filesystem::path(path) / name).string(); }

std::string TempDir::write(const std::string& name, const std::string& text) const {
  std::filesystem::create_directories(std::filesystem::path(file(name)).parent_path());
  std::ofstream(file(name)) << text;
  return file(name);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace {
}  // namespace

CliResult run_cli(const std::vector<std::string>& args) {
  const std::string out_path = write_temp("", ".out"), err_path = write_temp("", ".err");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    if (!freopen(out_path.c_str(), "w", stdout) || !freopen(err_path.c_str(), "w", stderr)) _exit(127);
    std::vector<char*> argv;
    std::string exe = JUMPSIM_CLI;
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  std::remove(out_path.c_str());
  std::remove(err_path.c_str());
  return r;
}

}  // namespace jumpsim::test
