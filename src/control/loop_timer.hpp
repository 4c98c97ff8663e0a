#pragma once
// Real-time budgets (`quadtrack run --timing`): the wall-clock cost of each loop of a controller.
//
// A controller names its loops (`Controller::loops()`: name and period) and wraps each in a `TimedLoop`;
// the simulator times whole updates the same way. With no timer attached (every run but `--timing`) a
// TimedLoop is one null-pointer test: the clock is never read.
#include <chrono>
#include <cstdint>
#include <string>

namespace quadtrack {

/// One loop of a controller: its name in timing.json and its period [s] (its budget is a fraction of it).
struct LoopInfo {
  std::string name;
  double period_s = 0.0;
};

/// Receives one measured duration of loop `loop` (an index into the controller's loops(), or the
/// whole update: index loops().size()). Implementations must not allocate in `record` (the simulation
/// loop makes no heap allocation): they reserve beforehand.
class LoopTimer {
 public:
  virtual ~LoopTimer() = default;
  virtual void record(int loop, std::int64_t nanoseconds) = 0;
};

/// Times its scope into `timer` as loop `loop`; does nothing when `timer` is null.
class TimedLoop {
 public:
  TimedLoop(LoopTimer* timer, int loop) : timer_(timer), loop_(loop) {
    if (timer_) start_ = std::chrono::steady_clock::now();
  }
  ~TimedLoop() {
    if (timer_)
      timer_->record(loop_, std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start_).count());
  }
  TimedLoop(const TimedLoop&) = delete;
  TimedLoop& operator=(const TimedLoop&) = delete;

 private:
  LoopTimer* timer_;
  int loop_;
  std::chrono::steady_clock::time_point start_{};
};

}  // namespace quadtrack
