// Output files a user names: never one of the inputs (compared by device and inode, not by
// name), locked against a second jumpsim writing the same file (an advisory POSIX record lock,
// whose holder's pid the refusal names), written whole with every write and close checked,
// and replaced atomically only where that is safe: a regular file through PATH.tmp renamed
// over it, a device, FIFO or symlink's target written in place (a rename would replace the
// device node or the link with a regular file). Every problem is an InputError (exit 2) naming
// the file and the reason.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace jumpsim::sweep {

// (what, path) of a command's inputs, e.g. {"study", "s.json"}, {"model", "prototype.json"}.
using Inputs = std::vector<std::pair<std::string, std::string>>;

// Throws if `output` exists and is the same file as one of the inputs.
void refuse_input_as_output(const std::string& output, const Inputs& inputs);

// Whether path names a regular file or nothing yet (so that it may be replaced by a rename).
bool replaceable(const std::string& path);

// An open file descriptor holding a write lock on a file (created if missing, never truncated
// here), released when the object goes. A file that another process has locked is refused,
// naming that process.
class LockedFile {
 public:
  explicit LockedFile(const std::string& path);
  ~LockedFile();
  LockedFile(const LockedFile&) = delete;
  LockedFile& operator=(const LockedFile&) = delete;
  int fd() const { return fd_; }
  // Closes the descriptor (releasing the lock), reporting a failed close.
  void close_checked();
  // After a failure: closes it, and removes the file if this object created it (so that a
  // refused or failed command leaves no empty output behind).
  void discard();

 private:
  std::string path_;
  int fd_ = -1;
  bool created_ = false;
};

// Writes `text` to path as a whole: locked, through PATH.tmp renamed over it for a regular file
// (the temporary removed if anything fails), in place for anything else.
void write_whole_file(const std::string& path, const std::string& text);

// Writes all of `text` to fd (retrying short writes and EINTR); false with errno set on failure.
bool write_all(int fd, const std::string& text);

}  // namespace jumpsim::sweep
