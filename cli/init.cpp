#include "commands.hpp"

#include "core/load.hpp"
#include "sweep/files.hpp"
#include "jumpsim_templates.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>

namespace jumpsim::cli {

std::vector<std::string> template_names() {
  std::vector<std::string> names;
  for (const ModelTemplate& t : kModelTemplates) names.emplace_back(t.name);
  return names;
}

int init_command(const std::string& name, const std::string& path) {
  const ModelTemplate* chosen = nullptr;
  for (const ModelTemplate& t : kModelTemplates)
    if (name == t.name) chosen = &t;
  if (!chosen) throw InputError(path, "", "no template named '" + name + "'");
  // O_EXCL: an existing file (or a symlink, or a file made meanwhile) is never written over.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (errno == EEXIST) throw InputError(path, "", "already exists: jumpsim init never overwrites a file (choose another name)");
    throw InputError(path, "", std::string("cannot create: ") + std::strerror(errno));
  }
  const bool written = sweep::write_all(fd, chosen->text);
  const int write_errno = errno;
  const bool closed = ::close(fd) == 0;
  if (!written || !closed) {
    const int e = !written ? write_errno : errno;
    ::unlink(path.c_str());  // no half-written model left behind
    throw InputError(path, "", std::string("cannot write: ") + std::strerror(e));
  }
  std::cout << "wrote " << path << " (the " << name << " template, " << chosen->source << ")\n"
            << "next: jumpsim validate --pose " << path << "\n"
            << "      jumpsim run " << path << "\n";
  return 0;
}

}  // namespace jumpsim::cli
