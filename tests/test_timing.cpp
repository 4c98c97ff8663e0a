// `quadtrack run --timing` (experiments/timing.hpp): the quantiles, the count of timed calls per loop, and
// that timing a run does not change it.
#include <gtest/gtest.h>

#include "experiments/runner.hpp"
#include "experiments/timing.hpp"
#include "io/scenario_loader.hpp"

namespace qt = quadtrack;

// Nearest rank on 1..100: p50 is 50, p99 is 99, p99.9 is 100 (ceil(99.9) = 100), p0 is the smallest.
TEST(Timing, NearestRankQuantiles) {
  std::vector<std::int64_t> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  EXPECT_EQ(qt::nearest_rank_quantile(v, 0.5), 50);
  EXPECT_EQ(qt::nearest_rank_quantile(v, 0.99), 99);
  EXPECT_EQ(qt::nearest_rank_quantile(v, 0.999), 100);
  EXPECT_EQ(qt::nearest_rank_quantile(v, 0.0), 1);
  EXPECT_EQ(qt::nearest_rank_quantile({}, 0.5), 0);
}

// The paper helix (40 s, inner loop at 1 kHz, MPC every 0.1 s): 40,001 updates and inner-loop calls, 401
// MPC steps; each duration is positive and the overrun count never exceeds the calls. The metrics are the
// same to the last bit with and without the timer (it only reads a clock).
TEST(Timing, EveryUpdateAndLoopIsTimedAndTheRunIsUnchanged) {
  const qt::Scenario s = qt::load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/paper_helix.yaml");
  const auto ctl = qt::make_controller(s);
  qt::UpdateTiming timer(ctl->loops(), ctl->period_s(), 40010);
  const qt::RunOutput timed = qt::run_scenario(s, qt::Record::none, nullptr, &timer);
  const qt::RunOutput plain = qt::run_scenario(s, qt::Record::none);
  const nlohmann::json r = timer.report(0.1);
  ASSERT_EQ(r["loops"].size(), 3u);
  EXPECT_EQ(r["loops"][0]["name"], "mpc_xy");
  EXPECT_EQ(r["loops"][0]["calls"], 401);
  EXPECT_EQ(r["loops"][1]["calls"], 40001);
  EXPECT_EQ(r["loops"][2]["name"], "update");
  EXPECT_EQ(r["loops"][2]["calls"], 40001);
  EXPECT_EQ(r["dropped_samples"], 0);
  for (const auto& lp : r["loops"]) {
    EXPECT_GT(lp["p50_ns"].get<long>(), 0);
    EXPECT_LE(lp["p50_ns"].get<long>(), lp["p99_ns"].get<long>());
    EXPECT_LE(lp["p99_ns"].get<long>(), lp["max_ns"].get<long>());
    EXPECT_LE(lp["overruns"].get<long>(), lp["calls"].get<long>());
  }
  for (int i = 0; i < 6; ++i) EXPECT_EQ(timed.metrics.ise[i], plain.metrics.ise[i]) << i;
}
