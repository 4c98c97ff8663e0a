#pragma once
// `quadtrack run --timing`: every controller update of a run and every loop inside it, timed with a
// steady clock, reduced to latency percentiles and budget overruns (timing.json).
//
// Memory is fixed, whatever the run's length: each loop keeps a log-linear histogram (as HdrHistogram
// does), not its samples. Durations below 128 ns have a bucket each; above, every power of two is cut
// into 64 buckets, so a bucket spans at most 1/64 (1.6 %) of its lower edge. The quantiles are nearest-
// rank over the histogram, reported as the upper edge of their bucket (capped at the exact maximum): at
// most 1.6 % above the exact nearest-rank value and never below it. The maximum, the call count and the
// overruns (calls over the budget) are exact.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "control/loop_timer.hpp"

namespace quadtrack {

/// A fixed-size latency histogram [ns]; see the header comment for its resolution.
class LatencyHistogram {
 public:
  static constexpr int kSubBits = 6;                      ///< 64 buckets per power of two
  static constexpr std::int64_t kExactBelow = 2 << kSubBits;  ///< 128 ns: one bucket per nanosecond
  static constexpr int kOctaves = 40;                     ///< up to 2^47 ns (about 39 hours)
  static constexpr std::size_t kBuckets = kExactBelow + (kOctaves << kSubBits);

  void add(std::int64_t ns);
  std::uint64_t count() const { return count_; }
  std::int64_t max() const { return max_; }
  std::int64_t min() const { return count_ ? min_ : 0; }
  /// The nearest-rank p-quantile (0..1), as the upper edge of its bucket capped at the maximum; 0 if empty.
  std::int64_t quantile(double p) const;
  /// Bucket index of a duration, and the bucket's [lower, upper) edges.
  static std::size_t bucket(std::int64_t ns);
  static std::int64_t lower_edge(std::size_t b);
  static std::int64_t upper_edge(std::size_t b);
  const std::array<std::uint64_t, kBuckets>& counts() const { return counts_; }

 private:
  std::array<std::uint64_t, kBuckets> counts_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ = 0, min_ = INT64_MAX;
};

class UpdateTiming : public LoopTimer {
 public:
  /// `loops` from Controller::loops(); the whole update is timed as one more loop, "update", of period
  /// `update_period_s`. A call over `budget_fraction` × its loop's period is an overrun. Its memory is
  /// fixed here (one histogram per loop): `record` never allocates.
  UpdateTiming(std::vector<LoopInfo> loops, double update_period_s, double budget_fraction = 0.1);
  void record(int loop, std::int64_t nanoseconds) override;
  /// Per loop: calls, p50/p99/p99.9/max [ns], the overruns, and a 40-bin histogram for the figure.
  nlohmann::json report() const;
  const std::vector<LoopInfo>& loops() const { return loops_; }
  const LatencyHistogram& histogram(std::size_t i) const { return histograms_[i]; }

 private:
  std::vector<LoopInfo> loops_;  ///< the controller's, then "update"
  std::vector<LatencyHistogram> histograms_;
  std::vector<double> budget_ns_;
  std::vector<std::uint64_t> overruns_;
  double budget_fraction_;
};

}  // namespace quadtrack
