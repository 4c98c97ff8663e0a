#include "experiments/timing.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace quadtrack {

std::size_t LatencyHistogram::bucket(std::int64_t ns) {
  if (ns < kExactBelow) return static_cast<std::size_t>(std::max<std::int64_t>(ns, 0));
  const auto v = static_cast<std::uint64_t>(ns);
  const int octave = std::bit_width(v) - 1 - (kSubBits + 1);  // 0 for [128, 256)
  if (octave >= kOctaves) return kBuckets - 1;
  const std::uint64_t sub = (v >> (octave + 1)) - (std::uint64_t{1} << kSubBits);  // 0..63
  return static_cast<std::size_t>(kExactBelow + (static_cast<std::int64_t>(octave) << kSubBits) + static_cast<std::int64_t>(sub));
}

std::int64_t LatencyHistogram::lower_edge(std::size_t b) {
  if (b < static_cast<std::size_t>(kExactBelow)) return static_cast<std::int64_t>(b);
  const std::size_t k = b - static_cast<std::size_t>(kExactBelow);
  const int octave = static_cast<int>(k >> kSubBits);
  const std::int64_t sub = static_cast<std::int64_t>(k & ((1u << kSubBits) - 1));
  return ((std::int64_t{1} << kSubBits) + sub) << (octave + 1);
}

std::int64_t LatencyHistogram::upper_edge(std::size_t b) {
  if (b < static_cast<std::size_t>(kExactBelow)) return static_cast<std::int64_t>(b) + 1;
  const int octave = static_cast<int>((b - static_cast<std::size_t>(kExactBelow)) >> kSubBits);
  return lower_edge(b) + (std::int64_t{1} << (octave + 1));
}

void LatencyHistogram::add(std::int64_t ns) {
  ++counts_[bucket(ns)];
  ++count_;
  max_ = std::max(max_, ns);
  min_ = std::min(min_, ns);
}

std::int64_t LatencyHistogram::quantile(double p) const {
  if (count_ == 0) return 0;
  const auto rank = static_cast<std::uint64_t>(std::max(1.0, std::ceil(p * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < kBuckets; ++b) {
    seen += counts_[b];
    // The rank-th value lies in bucket b, so it is below its upper edge (and at most the maximum).
    if (seen >= rank) return std::min(upper_edge(b) - 1, max_);
  }
  return max_;
}

UpdateTiming::UpdateTiming(std::vector<LoopInfo> loops, double update_period_s, double budget_fraction)
    : loops_(std::move(loops)), budget_fraction_(budget_fraction) {
  loops_.push_back({"update", update_period_s});
  histograms_.resize(loops_.size());
  overruns_.assign(loops_.size(), 0);
  for (const LoopInfo& l : loops_) budget_ns_.push_back(budget_fraction * l.period_s * 1e9);
}

void UpdateTiming::record(int loop, std::int64_t ns) {
  const auto i = static_cast<std::size_t>(loop);
  histograms_[i].add(ns);
  overruns_[i] += static_cast<double>(ns) > budget_ns_[i];
}

namespace {

// 40 logarithmic bins from the smallest to the largest duration: edges [ns] and counts, each histogram
// bucket counted in the bin that holds its middle.
nlohmann::json figure_bins(const LatencyHistogram& h) {
  nlohmann::json j = {{"edges_ns", nlohmann::json::array()}, {"counts", nlohmann::json::array()}};
  if (h.count() == 0) return j;
  const double lo = std::max<double>(1.0, static_cast<double>(h.min()));
  const double hi = std::max(lo * 1.0001, static_cast<double>(h.max()) + 1);
  const int n = 40;
  std::vector<std::uint64_t> counts(n, 0);
  for (std::size_t b = 0; b < LatencyHistogram::kBuckets; ++b) {
    if (h.counts()[b] == 0) continue;
    const double mid = 0.5 * static_cast<double>(LatencyHistogram::lower_edge(b) + LatencyHistogram::upper_edge(b) - 1);
    const double x = std::log(std::clamp(mid, lo, hi) / lo) / std::log(hi / lo);
    counts[static_cast<std::size_t>(std::clamp(static_cast<int>(x * n), 0, n - 1))] += h.counts()[b];
  }
  for (int i = 0; i <= n; ++i) j["edges_ns"].push_back(lo * std::pow(hi / lo, static_cast<double>(i) / n));
  for (std::uint64_t c : counts) j["counts"].push_back(c);
  return j;
}

}  // namespace

nlohmann::json UpdateTiming::report() const {
  nlohmann::json j;
  j["budget_fraction"] = budget_fraction_;
  j["clock"] = "std::chrono::steady_clock";
  j["quantile_resolution"] =
      "nearest rank over a log-linear histogram: exact below 128 ns, else rounded up to a bucket of at most 1/64 "
      "(1.6 %) of the value; max, calls and overruns exact";
  nlohmann::json loops = nlohmann::json::array();
  for (std::size_t i = 0; i < loops_.size(); ++i) {
    const LatencyHistogram& h = histograms_[i];
    loops.push_back({{"name", loops_[i].name}, {"period_s", loops_[i].period_s}, {"calls", h.count()},
                     {"budget_ns", budget_ns_[i]}, {"p50_ns", h.quantile(0.5)}, {"p99_ns", h.quantile(0.99)},
                     {"p999_ns", h.quantile(0.999)}, {"max_ns", h.max()}, {"overruns", overruns_[i]},
                     {"histogram", figure_bins(h)}});
  }
  j["loops"] = loops;
  return j;
}

}  // namespace quadtrack
