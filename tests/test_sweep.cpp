// Uncertainty campaigns: sampling plans, statistics, determinism.
#include <gtest/gtest.h>

#include <atomic>
#include <set>

#include "io/scenario_loader.hpp"
#include "io/campaign_files.hpp"
#include "experiments/runner.hpp"
#include "experiments/compare.hpp"

#include <algorithm>
#include <cstdio>

namespace quadtrack {
namespace {

UncertaintySet box(Sampling s, int n) {
  UncertaintySet u;
  u.names = {"mass", "Ixx", "Izz"};
  u.ranges = {{0.6, 1.4}, {0.5, 1.5}, {0.9, 1.1}};
  u.sampling = s;
  u.samples = n;
  u.seed = 7;
  return u;
}

TEST(Sweep, VerticesAreEveryCornerOfTheBox) {
  const std::vector<UncertaintySample> v = draw_samples(box(Sampling::vertices, 0));
  ASSERT_EQ(v.size(), 8u);
  std::set<std::vector<double>> corners;
  for (const UncertaintySample& s : v) corners.insert(s.factors);
  EXPECT_EQ(corners.size(), 8u);
  for (const UncertaintySample& s : v) {
    EXPECT_TRUE(s.factors[0] == 0.6 || s.factors[0] == 1.4);
    EXPECT_TRUE(s.factors[2] == 0.9 || s.factors[2] == 1.1);
  }
}

TEST(Sweep, LatinHypercubeUsesEveryStratumOnceAndIsSeeded) {
  const int n = 50;
  const std::vector<UncertaintySample> a = draw_samples(box(Sampling::lhs, n));
  for (std::size_t p = 0; p < 3; ++p) {
    const auto [lo, hi] = box(Sampling::lhs, n).ranges[p];
    std::set<int> strata;
    for (const UncertaintySample& s : a) strata.insert(static_cast<int>((s.factors[p] - lo) / (hi - lo) * n));
    EXPECT_EQ(strata.size(), static_cast<std::size_t>(n)) << "parameter " << p;
  }
  const std::vector<UncertaintySample> b = draw_samples(box(Sampling::lhs, n));
  for (int i = 0; i < n; ++i) EXPECT_EQ(a[i].factors, b[i].factors);  // same seed, same draw
  UncertaintySet other = box(Sampling::lhs, n);
  other.seed = 8;
  EXPECT_NE(draw_samples(other)[0].factors, a[0].factors);
}

TEST(Sweep, ClopperPearsonMatchesKnownIntervals) {
  // 0 of 10: [0, 1 − 0.025^(1/10)] = [0, 0.3085]; 5 of 100: [0.01643, 0.11284] (exact binomial interval).
  auto [l0, h0] = clopper_pearson_95(0, 10);
  EXPECT_EQ(l0, 0.0);
  EXPECT_NEAR(h0, 1 - std::pow(0.025, 0.1), 1e-9);
  auto [l5, h5] = clopper_pearson_95(5, 100);
  EXPECT_NEAR(l5, 0.01643, 5e-5);
  EXPECT_NEAR(h5, 0.11284, 5e-5);
  auto [ln, hn] = clopper_pearson_95(10, 10);
  EXPECT_EQ(hn, 1.0);
  EXPECT_NEAR(ln, std::pow(0.025, 0.1), 1e-9);
}

TEST(Sweep, SummaryStatistics) {
  std::vector<SweepRow> rows;
  for (int i = 1; i <= 40; ++i) {
    SweepRow r;
    r.index = i;
    r.ise.fill(static_cast<double>(i));
    r.status = i == 40 ? ExitCode::diverged : ExitCode::ok;
    rows.push_back(r);
  }
  const SweepSummary s = summarise(rows);
  EXPECT_EQ(s.runs, 40);
  EXPECT_EQ(s.failures, 1);
  EXPECT_DOUBLE_EQ(s.ise[0].mean, 20.0);    // 1..39
  EXPECT_DOUBLE_EQ(s.ise[0].median, 20.0);
  EXPECT_DOUBLE_EQ(s.ise[0].worst, 39.0);
  EXPECT_DOUBLE_EQ(s.ise[0].cvar95, 38.5);  // the worst ceil(0.05·39) = 2 values: 39, 38
  EXPECT_NEAR(s.ise[0].p95, 1 + 0.95 * 38, 1e-12);
}

TEST(Sweep, ResultsAreBitIdenticalWhateverTheThreadCount) {
  Scenario s = load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/circle_uncertainty.yaml", {"duration_s=2"});
  s.uncertainty.samples = 12;
  const std::vector<UncertaintySample> samples = draw_samples(s.uncertainty);
  std::atomic<bool> stop{false};
  std::atomic<int> p1{0}, p2{0};
  const std::vector<SweepRow> one = run_sweep(s, s.uncertainty, samples, 1, 0, 1, stop, p1);
  const std::vector<SweepRow> two = run_sweep(s, s.uncertainty, samples, 2, 0, 1, stop, p2);
  ASSERT_EQ(one.size(), 12u);
  EXPECT_EQ(runs_csv(s.uncertainty, one), runs_csv(s.uncertainty, two));
  EXPECT_EQ(p1.load(), 12);
  // A stop request ends the sweep with only finished runs, in index order.
  std::atomic<bool> stopped{true};
  std::atomic<int> p3{0};
  EXPECT_TRUE(run_sweep(s, s.uncertainty, samples, 2, 0, 1, stopped, p3).empty());
  // runs.csv round-trips exactly (what `merge` relies on).
  std::vector<std::string> names;
  const std::vector<SweepRow> parsed = parse_runs_csv(runs_csv(s.uncertainty, one), names, "runs.csv");
  EXPECT_EQ(names, s.uncertainty.names);
  EXPECT_EQ(runs_csv(s.uncertainty, parsed), runs_csv(s.uncertainty, one));
}

// Each row's `settled` is the verdict of the same sample flown alone (metrics.json's `settled`), and the
// summary counts the ok runs that settled. The tolerance is moved across the runs' own final-window
// errors, so the column must follow it: every run settles under a tolerance above the largest, none
// under one below the smallest.
TEST(Sweep, EachRowCarriesItsRunsSettlingVerdict) {
  Scenario s = load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/circle_uncertainty.yaml", {"duration_s=12", "disturbances=[]"});
  s.uncertainty.sampling = Sampling::lhs;
  s.uncertainty.samples = 4;
  const std::vector<UncertaintySample> samples = draw_samples(s.uncertainty);
  std::atomic<bool> stop{false};
  std::atomic<int> progress{0};
  const std::vector<SweepRow> rows = run_sweep(s, s.uncertainty, samples, 2, 0, 1, stop, progress);
  ASSERT_EQ(rows.size(), 4u);
  double lo = 1e300, hi = 0;
  for (const SweepRow& r : rows) {
    if (r.status == ExitCode::invalid_config) continue;
    const RunOutput alone = run_scenario(apply_sample(s, s.uncertainty, samples[r.index]), Record::none);
    EXPECT_EQ(r.settled, alone.settling.settled) << r.index;
    EXPECT_EQ(r.settle_max_error_m, alone.settling.max_position_error_m) << r.index;  // the same run: exact
    lo = std::min(lo, r.settle_max_error_m);
    hi = std::max(hi, r.settle_max_error_m);
  }
  ASSERT_GT(hi, 0.0) << "no sample was flown";
  for (const auto& [tolerance, expect_all] : {std::pair{hi * 1.01, true}, std::pair{lo * 0.99, false}}) {
    s.settle_tolerance_m = tolerance;
    std::atomic<int> p{0};
    const SweepSummary sum = summarise(run_sweep(s, s.uncertainty, samples, 2, 0, 1, stop, p));
    EXPECT_EQ(sum.settled_runs, expect_all ? sum.ok_runs : 0) << "tolerance " << tolerance;
  }
  // Ended 2 s after the paper's last step: no window is left after the recovery time, so settling is
  // not observed. runs.csv leaves both cells empty (never a 0 that reads as "bounded, not settled"),
  // merge reads that back, and the summary counts it apart.
  Scenario early = load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/circle_uncertainty.yaml", {"duration_s=12"});
  early.uncertainty = s.uncertainty;
  std::atomic<int> p{0};
  const std::vector<SweepRow> unobserved = run_sweep(early, early.uncertainty, samples, 2, 0, 1, stop, p);
  const SweepSummary sum = summarise(unobserved);
  EXPECT_EQ(sum.settled_runs, 0);
  EXPECT_EQ(sum.settling_not_observed_runs, sum.ok_runs);
  const std::string csv = runs_csv(early.uncertainty, unobserved);
  EXPECT_NE(csv.find(",ok,,,"), std::string::npos) << csv;
  std::vector<std::string> names;
  EXPECT_EQ(runs_csv(early.uncertainty, parse_runs_csv(csv, names, "runs.csv")), csv);
}

// merge reads runs.csv back: a `settled` that is not 0 or 1, or 1 on a run that did not end ok, is refused
// with the file, line and column.
TEST(Sweep, RunsCsvRefusesAnImpossibleSettledCell) {
  UncertaintySet u = box(Sampling::lhs, 1);
  SweepRow r;
  r.factors = {1, 1, 1};
  r.status = ExitCode::diverged;
  const std::string good = runs_csv(u, {r});
  std::vector<std::string> names;
  EXPECT_EQ(parse_runs_csv(good, names, "runs.csv").size(), 1u);
  const std::size_t at = good.find(",diverged,0,");
  ASSERT_NE(at, std::string::npos) << good;
  for (const char* cell : {"1", "2", "yes", ""}) {
    std::string bad = good;
    bad.replace(at + 10, 1, cell);
    try {
      parse_runs_csv(bad, names, "runs.csv");
      ADD_FAILURE() << "accepted settled '" << cell << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("runs.csv:2: sample 0: settled"), std::string::npos) << e.what();
    }
  }
  auto refused = [&](const std::string& text, const std::string& words) {
    try {
      parse_runs_csv(text, names, "runs.csv");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  // A negative error size; a verdict on a sample that was not flown; a column renamed.
  std::string negative = good;
  negative.replace(negative.find(",diverged,0,") + 12, negative.find(',', negative.find(",diverged,0,") + 12) - (negative.find(",diverged,0,") + 12), "-1");
  refused(negative, "runs.csv:2: sample 0: settle_max_error_m");
  SweepRow unflown = r;
  unflown.status = ExitCode::invalid_config;
  std::string planted = runs_csv(u, {unflown});
  planted.replace(planted.find(",invalid_config,,") + 16, 0, "0");
  refused(planted, "runs.csv:2: sample 0: settled");
  std::string renamed = good;
  renamed.replace(renamed.find("settle_max_error_m"), 18, "bogus");
  refused(renamed, "column 'bogus' where the writer puts 'settle_max_error_m'");
}

// compare flies a vertex only where sweep flies the same sample: a vertex whose plant fails the
// loader's checks (circle_uncertainty's box holds inertias no rigid body has) is not flown by either.
TEST(Sweep, CompareFliesTheVerticesThatSweepFlies) {
  Scenario s = load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/circle_uncertainty.yaml");
  s.uncertainty.sampling = Sampling::vertices;
  std::vector<std::string> not_flown;
  const std::vector<ComparisonVariant> v = comparison_variants(s, true, &not_flown);
  int valid = 0;
  for (const UncertaintySample& x : draw_samples(s.uncertainty)) {
    bool ok = true;
    try {
      apply_sample(s, s.uncertainty, x).plant_params().validate();
    } catch (const std::invalid_argument&) {
      ok = false;
    }
    valid += ok;
    char label[32];
    std::snprintf(label, sizeof label, "vertex_%02d", x.index);
    const bool flown = std::any_of(v.begin(), v.end(), [&](const ComparisonVariant& c) { return c.label == label; });
    EXPECT_EQ(flown, ok) << label;
  }
  EXPECT_EQ(static_cast<int>(v.size()), 1 + valid);  // as written, then the valid vertices
  EXPECT_EQ(not_flown.size(), 16u - valid);
  EXPECT_GT(not_flown.size(), 0u);  // the box does hold invalid vertices: the test can fail
}

TEST(Sweep, UnknownUncertainParametersAreRejectedAtLoad) {
  try {
    load_scenario_text("name: u\nreference: {type: hover}\nuncertainty: {parameters: {mass: [0.6, 1.4], wingspan: [1, 2]}}\n",
                       "u.yaml");
    FAIL() << "accepted an unknown parameter";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("uncertainty.parameters.wingspan"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadtrack
