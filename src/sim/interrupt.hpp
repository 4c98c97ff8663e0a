#pragma once
// A stop request from outside the process (Ctrl-C, SIGTERM from a scheduler's time limit). The CLI's
// signal handler records the signal here; every long loop polls it (the simulator every 256 steps, the
// sweep's workers between runs) and throws Interrupted, which unwinds to the command: its staging
// directory is removed or kept as an incomplete sibling, never committed over a complete result, and the
// process exits 128 + the signal. Nothing else sets it, so the library and the Python module never stop
// on their own.
#include <atomic>
#include <csignal>
#include <stdexcept>
#include <string>

namespace quadtrack {

/// The signal that asked the process to stop, or 0.
inline std::atomic<int>& interrupt_signal() {
  static std::atomic<int> signal{0};
  return signal;
}

class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal)
      : std::runtime_error(signal == SIGTERM ? "interrupted by SIGTERM" : signal == SIGHUP ? "interrupted by SIGHUP"
                                                                                          : "interrupted by SIGINT"),
        signal_(signal) {}
  int signal() const { return signal_; }
  int exit_code() const { return 128 + signal_; }

 private:
  int signal_;
};

inline void throw_if_interrupted() {
  if (const int s = interrupt_signal().load(std::memory_order_relaxed); s != 0) throw Interrupted(s);
}

}  // namespace quadtrack
