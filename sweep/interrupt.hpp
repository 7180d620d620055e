// SIGINT and SIGTERM ask a running sweep to stop: the first one sets a flag (the sweep stops
// handing out points, finishes the ones in flight, flushes and writes the manifest); the
// handler is one-shot (SA_RESETHAND), so a second Ctrl-C kills at once (--resume still works).
#pragma once

#include <atomic>

namespace jumpsim::sweep {

class InterruptHandler {
 public:
  InterruptHandler();   // installs the handlers and clears the flag
  ~InterruptHandler();  // restores the previous handlers
  InterruptHandler(const InterruptHandler&) = delete;
  InterruptHandler& operator=(const InterruptHandler&) = delete;

  const std::atomic<bool>& flag() const;
  int signal() const;  // the signal received, 0 if none
};

}  // namespace jumpsim::sweep
