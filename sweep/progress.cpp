#include "progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace jumpsim::sweep {

std::string format_duration(double s) {
  char buf[32];
  if (!(s >= 0) || s > 1e9) return "?";
  const auto t = static_cast<long long>(s + 0.5);
  if (t < 60) std::snprintf(buf, sizeof buf, "%llds", t);
  else if (t < 3600) std::snprintf(buf, sizeof buf, "%lldm%02llds", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%lldh%02lldm", t / 3600, (t % 3600) / 60);
  return buf;
}

Progress::Progress(std::uint64_t total, std::uint64_t already, bool enabled)
    : enabled_(enabled), tty_(enabled && isatty(STDERR_FILENO)), total_(total), already_(already),
      start_(std::chrono::steady_clock::now()), last_(start_), interval_(tty_ ? 0.2 : 5.0) {}

void Progress::update(std::uint64_t done) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < interval_) return;
  last_ = now;
  draw(done, std::chrono::duration<double>(now - start_).count());
}

void Progress::finish(std::uint64_t done) {
  if (!enabled_ || (!drawn_ && !tty_)) return;  // a short run in a log: the summary says it all
  draw(done, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
  if (tty_) std::fputc('\n', stderr);
  std::fflush(stderr);
}

void Progress::draw(std::uint64_t done, double elapsed) {
  drawn_ = true;
  const double fraction = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  const double rate = elapsed > 0 ? static_cast<double>(done - already_) / elapsed : 0.0;
  const std::string eta = rate > 0 ? format_duration(static_cast<double>(total_ - done) / rate) : "?";
  char line[160];
  if (tty_) {
    constexpr int width = 30;
    char bar[width + 1];
    const int filled = static_cast<int>(fraction * width);
    for (int i = 0; i < width; ++i) bar[i] = i < filled ? '#' : '.';
    bar[width] = '\0';
    std::snprintf(line, sizeof line, "\r[%s] %5.1f%%  %llu/%llu  %.0f/s  ETA %s\033[K", bar, 100 * fraction,
                  static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_), rate, eta.c_str());
  } else {
    std::snprintf(line, sizeof line, "sweep: %llu/%llu points (%.1f%%), %.0f/s, ETA %s\n", static_cast<unsigned long long>(done),
                  static_cast<unsigned long long>(total_), 100 * fraction, rate, eta.c_str());
  }
  std::fputs(line, stderr);
  std::fflush(stderr);
}

}  // namespace jumpsim::sweep
