#include "files.hpp"

#include "core/load.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace jumpsim::sweep {

namespace {

std::string reason() { return std::strerror(errno); }

// A lock over the whole file, without waiting; on refusal the holder's pid, if the kernel says.
bool try_lock(int fd, pid_t& holder) {
  struct flock fl {};
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  if (fcntl(fd, F_SETLK, &fl) == 0) return true;
  holder = 0;
  struct flock probe {};
  probe.l_type = F_WRLCK;
  probe.l_whence = SEEK_SET;
  if (fcntl(fd, F_GETLK, &probe) == 0 && probe.l_type != F_UNLCK) holder = probe.l_pid;
  return false;
}

}  // namespace

void refuse_input_as_output(const std::string& output, const Inputs& inputs) {
  struct stat out {};
  if (stat(output.c_str(), &out) != 0) return;  // not there yet: no input can be it
  for (const auto& [what, path] : inputs) {
    struct stat in {};
    if (stat(path.c_str(), &in) == 0 && in.st_dev == out.st_dev && in.st_ino == out.st_ino)
      throw InputError(output, "", "is the " + what + " file '" + path + "' this command reads; choose another output");
  }
}

bool replaceable(const std::string& path) {
  struct stat st {};
  if (lstat(path.c_str(), &st) != 0) return errno == ENOENT;
  return S_ISREG(st.st_mode);
}

LockedFile::LockedFile(const std::string& path) : path_(path) {
  struct stat st {};
  created_ = lstat(path.c_str(), &st) != 0 && errno == ENOENT;
  fd_ = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0 && errno == EACCES) fd_ = open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(path, "", "cannot open for writing: " + reason());
  pid_t holder = 0;
  if (!try_lock(fd_, holder)) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    if (e == EACCES || e == EAGAIN)
      throw InputError(path, "", "is being written by another jumpsim" + (holder > 0 ? " (pid " + std::to_string(holder) + ")" : std::string()) +
                                     "; wait for it to finish or write elsewhere");
    errno = e;
    throw InputError(path, "", "cannot lock for writing: " + reason());
  }
}

LockedFile::~LockedFile() {
  if (fd_ >= 0) ::close(fd_);
}

void LockedFile::close_checked() {
  const int fd = fd_;
  fd_ = -1;
  if (fd >= 0 && ::close(fd) != 0) throw InputError(path_, "", "cannot write: " + reason());
}

void LockedFile::discard() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (created_) std::remove(path_.c_str());
  created_ = false;
}

bool write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

void write_whole_file(const std::string& path, const std::string& text) {
  if (!replaceable(path)) {  // a device, FIFO or symlink: its target, in place
    const int fd = open(path.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
    if (fd < 0) throw InputError(path, "", "cannot open for writing: " + reason());
    const bool ok = write_all(fd, text);
    const int e = errno;
    if (::close(fd) != 0 && ok) throw InputError(path, "", "cannot write: " + reason());
    errno = e;
    if (!ok) throw InputError(path, "", "cannot write: " + reason());
    return;
  }
  LockedFile lock(path);
  const std::string tmp = path + ".tmp";
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const std::string why = reason();
    lock.discard();
    throw InputError(path, "", "cannot write " + tmp + ": " + why);
  }
  bool ok = write_all(fd, text);
  int e = errno;
  if (::close(fd) != 0 && ok) ok = false, e = errno;
  if (ok && std::rename(tmp.c_str(), path.c_str()) != 0) ok = false, e = errno;
  if (!ok) {
    std::remove(tmp.c_str());
    lock.discard();
    errno = e;
    throw InputError(path, "", "cannot write: " + reason());
  }
  lock.close_checked();
}

}  // namespace jumpsim::sweep
