#include "experiments/timing.hpp"

#include <algorithm>
#include <cmath>

namespace quadtrack {

UpdateTiming::UpdateTiming(std::vector<LoopInfo> loops, double update_period_s, std::size_t max_updates)
    : loops_(std::move(loops)) {
  loops_.push_back({"update", update_period_s});
  samples_.resize(loops_.size());
  for (auto& s : samples_) s.reserve(max_updates);
}

void UpdateTiming::record(int loop, std::int64_t ns) {
  auto& s = samples_[static_cast<std::size_t>(loop)];
  if (s.size() == s.capacity()) {
    ++dropped_;
    return;
  }
  s.push_back(ns);
}

std::int64_t nearest_rank_quantile(std::vector<std::int64_t> v, double p) {
  if (v.empty()) return 0;
  const auto n = static_cast<double>(v.size());
  const std::size_t rank = static_cast<std::size_t>(std::max(1.0, std::ceil(p * n)));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(rank - 1), v.end());
  return v[rank - 1];
}

namespace {

// 40 logarithmic bins from the smallest to the largest sample: edges [ns] and counts.
nlohmann::json histogram(const std::vector<std::int64_t>& s) {
  nlohmann::json h = {{"edges_ns", nlohmann::json::array()}, {"counts", nlohmann::json::array()}};
  if (s.empty()) return h;
  const auto [lo_it, hi_it] = std::minmax_element(s.begin(), s.end());
  const double lo = std::max<double>(1.0, static_cast<double>(*lo_it)), hi = std::max(lo * 1.0001, static_cast<double>(*hi_it) + 1);
  const int n = 40;
  std::vector<long> counts(n, 0);
  for (std::int64_t v : s) {
    const double x = std::log(std::max<double>(1.0, static_cast<double>(v)) / lo) / std::log(hi / lo);
    counts[static_cast<std::size_t>(std::clamp(static_cast<int>(x * n), 0, n - 1))]++;
  }
  for (int i = 0; i <= n; ++i) h["edges_ns"].push_back(lo * std::pow(hi / lo, static_cast<double>(i) / n));
  for (long c : counts) h["counts"].push_back(c);
  return h;
}

}  // namespace

nlohmann::json UpdateTiming::report(double budget_fraction) const {
  nlohmann::json j;
  j["budget_fraction"] = budget_fraction;
  j["clock"] = "std::chrono::steady_clock";
  j["dropped_samples"] = dropped_;
  nlohmann::json loops = nlohmann::json::array();
  for (std::size_t i = 0; i < loops_.size(); ++i) {
    const auto& s = samples_[i];
    const double budget_ns = budget_fraction * loops_[i].period_s * 1e9;
    const auto over = std::count_if(s.begin(), s.end(), [&](std::int64_t v) { return static_cast<double>(v) > budget_ns; });
    loops.push_back({{"name", loops_[i].name}, {"period_s", loops_[i].period_s}, {"calls", s.size()},
                     {"budget_ns", budget_ns}, {"p50_ns", nearest_rank_quantile(s, 0.5)},
                     {"p99_ns", nearest_rank_quantile(s, 0.99)}, {"p999_ns", nearest_rank_quantile(s, 0.999)},
                     {"max_ns", s.empty() ? 0 : *std::max_element(s.begin(), s.end())}, {"overruns", over},
                     {"histogram", histogram(s)}});
  }
  j["loops"] = loops;
  return j;
}

}  // namespace quadtrack
