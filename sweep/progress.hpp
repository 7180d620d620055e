// Progress on stderr: points done of total, rate and ETA. On a terminal a bar redrawn in
// place (\r) five times a second; otherwise (a log file, Slurm) one plain line every
// 5 seconds. Disabled: prints nothing.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace jumpsim::sweep {

std::string format_duration(double seconds);  // "12s", "3m05s", "2h07m"

class Progress {
 public:
  // total: points this run ends with; already: of those, done before it started (resume).
  Progress(std::uint64_t total, std::uint64_t already, bool enabled);
  void update(std::uint64_t done);  // cheap when nothing is due
  void finish(std::uint64_t done);  // the last state; ends the bar's line

 private:
  void draw(std::uint64_t done, double elapsed);

  bool enabled_, tty_;
  std::uint64_t total_, already_;
  std::chrono::steady_clock::time_point start_, last_;
  double interval_;
  bool drawn_ = false;
};

}  // namespace jumpsim::sweep
