#pragma once
// `quadtrack run --timing`: every controller update of a run and every loop inside it, timed with a
// steady clock, reduced to latency percentiles and budget overruns (timing.json).
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "control/loop_timer.hpp"

namespace quadtrack {

class UpdateTiming : public LoopTimer {
 public:
  /// `loops` from Controller::loops(); the whole update is timed as one more loop, "update", of period
  /// `update_period_s`. Reserves room for `max_updates` samples per loop, so `record` never allocates.
  UpdateTiming(std::vector<LoopInfo> loops, double update_period_s, std::size_t max_updates);
  void record(int loop, std::int64_t nanoseconds) override;
  /// Per loop: calls, p50/p99/p99.9/max [ns], and the calls over `budget_fraction` × its period.
  nlohmann::json report(double budget_fraction) const;
  /// The raw samples of loop i (for the histogram), in call order.
  const std::vector<std::int64_t>& samples(std::size_t i) const { return samples_[i]; }
  const std::vector<LoopInfo>& loops() const { return loops_; }
  /// Samples that found no reserved room (0 when max_updates covered the run).
  std::size_t dropped() const { return dropped_; }

 private:
  std::vector<LoopInfo> loops_;  ///< the controller's, then "update"
  std::vector<std::vector<std::int64_t>> samples_;
  std::size_t dropped_ = 0;  ///< samples beyond the reserved room (none in a run: the room is the update count)
};

/// The p-quantile (0..1) of `v` by the nearest-rank rule (the smallest value with at least p·n values at
/// or below it), 0 for an empty v.
std::int64_t nearest_rank_quantile(std::vector<std::int64_t> v, double p);

}  // namespace quadtrack
