// `quadtrack run --timing` (experiments/timing.hpp): the quantiles, the count of timed calls per loop, and
// that timing a run does not change it.
#include <gtest/gtest.h>

#include "experiments/runner.hpp"
#include "experiments/timing.hpp"
#include "io/scenario_loader.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace qt = quadtrack;

namespace {

/// The nearest-rank p-quantile of v, from the sorted samples: the oracle for the histogram's.
std::int64_t exact_quantile(std::vector<std::int64_t> v, double p) {
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::max(1.0, std::ceil(p * static_cast<double>(v.size()))));
  return v[rank - 1];
}

}  // namespace

// Nearest rank on 1..100 (below 128 ns every nanosecond is a bucket, so exact): p50 is 50, p99 is 99,
// p99.9 is 100 (ceil(99.9) = 100), p0 is the smallest.
TEST(Timing, NearestRankQuantilesAreExactBelow128Ns) {
  qt::LatencyHistogram h;
  for (int i = 100; i >= 1; --i) h.add(i);
  EXPECT_EQ(h.quantile(0.5), 50);
  EXPECT_EQ(h.quantile(0.99), 99);
  EXPECT_EQ(h.quantile(0.999), 100);
  EXPECT_EQ(h.quantile(0.0), 1);
  EXPECT_EQ(h.max(), 100);
  EXPECT_EQ(qt::LatencyHistogram().quantile(0.5), 0);
}

// Every bucket's edges tile the line without gaps, each duration falls in its bucket, and above 128 ns a
// bucket spans at most 1/64 of its lower edge: the stated resolution.
TEST(Timing, HistogramBucketsTileTheRangeAtTheStatedResolution) {
  using H = qt::LatencyHistogram;
  for (std::size_t b = 0; b + 1 < H::kBuckets; ++b) {
    ASSERT_EQ(H::upper_edge(b), H::lower_edge(b + 1)) << b;
    ASSERT_EQ(H::bucket(H::lower_edge(b)), b);
    ASSERT_EQ(H::bucket(H::upper_edge(b) - 1), b);
    if (H::lower_edge(b) >= H::kExactBelow) {
      ASSERT_LE(64 * (H::upper_edge(b) - H::lower_edge(b)), H::lower_edge(b)) << b;
    }
  }
  EXPECT_EQ(H::bucket(-5), 0u);  // a clock that went backwards counts as 0
  EXPECT_EQ(H::bucket(std::int64_t{1} << 62), H::kBuckets - 1);  // beyond 39 hours: the last bucket
}

// Against the sorted samples (log-uniform durations from 10 ns to 10 ms, and a heavy tail): each
// quantile is never below the exact nearest-rank value and at most 1/64 above it; the max is exact.
TEST(Timing, HistogramQuantilesMatchTheSortedSamplesToTheResolution) {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> U(std::log(10.0), std::log(1e7));
  for (int trial = 0; trial < 20; ++trial) {
    qt::LatencyHistogram h;
    std::vector<std::int64_t> v;
    const int n = 1 + trial * 997;
    for (int i = 0; i < n; ++i) {
      const auto x = static_cast<std::int64_t>(std::exp(U(gen)) * (i % 97 == 0 ? 50.0 : 1.0));
      v.push_back(x);
      h.add(x);
    }
    for (double p : {0.0, 0.5, 0.9, 0.99, 0.999, 1.0}) {
      const std::int64_t exact = exact_quantile(v, p), got = h.quantile(p);
      EXPECT_GE(got, exact) << p;
      EXPECT_LE(static_cast<double>(got - exact), static_cast<double>(exact) / 64.0) << p;
    }
    EXPECT_EQ(h.max(), *std::max_element(v.begin(), v.end()));
    EXPECT_EQ(h.count(), static_cast<std::uint64_t>(n));
  }
}

// The paper helix (40 s, inner loop at 1 kHz, MPC every 0.1 s): 40,001 updates and inner-loop calls, 401
// MPC steps; each duration is positive and the overrun count never exceeds the calls. The metrics are the
// same to the last bit with and without the timer (it only reads a clock).
TEST(Timing, EveryUpdateAndLoopIsTimedAndTheRunIsUnchanged) {
  const qt::Scenario s = qt::load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/paper_helix.yaml");
  const auto ctl = qt::make_controller(s);
  qt::UpdateTiming timer(ctl->loops(), ctl->period_s(), 0.1);
  const qt::RunOutput timed = qt::run_scenario(s, qt::Record::none, nullptr, &timer);
  const qt::RunOutput plain = qt::run_scenario(s, qt::Record::none);
  const nlohmann::json r = timer.report();
  ASSERT_EQ(r["loops"].size(), 3u);
  EXPECT_EQ(r["loops"][0]["name"], "mpc_xy");
  EXPECT_EQ(r["loops"][0]["calls"], 401);
  EXPECT_EQ(r["loops"][1]["calls"], 40001);
  EXPECT_EQ(r["loops"][2]["name"], "update");
  EXPECT_EQ(r["loops"][2]["calls"], 40001);
  for (const auto& lp : r["loops"]) {
    EXPECT_GT(lp["p50_ns"].get<long>(), 0);
    EXPECT_LE(lp["p50_ns"].get<long>(), lp["p99_ns"].get<long>());
    EXPECT_LE(lp["p99_ns"].get<long>(), lp["max_ns"].get<long>());
    EXPECT_LE(lp["overruns"].get<long>(), lp["calls"].get<long>());
  }
  for (int i = 0; i < 6; ++i) EXPECT_EQ(timed.metrics.ise[i], plain.metrics.ise[i]) << i;
}
