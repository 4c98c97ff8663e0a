#pragma once
// Uncertainty campaigns (`quadtrack sweep`, `quadtrack merge`).
//
// A scenario's `uncertainty` section names relative factors on plant parameters, each with a range
// [lo, hi], and a sampling plan: `vertices` (every corner of the box, 2^P runs), `lhs` (Latin hypercube:
// each parameter's range cut into N equal strata, each stratum used once, a uniform point inside it) or
// `monte_carlo` (independent uniform draws). All samples are drawn up front from the seed, so a sample's
// parameters depend only on (seed, plan, its index) — never on threads or shards — and every run is
// deterministic; hence a sweep's outputs are bit-identical for any thread count, and the union of its
// shards is the unsharded sweep.
#include <array>
#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "experiments/runner.hpp"

namespace quadtrack {

struct UncertaintySample {
  int index = 0;
  std::vector<double> factors;  ///< one per UncertaintySet::names
};

/// Every sample of the plan, in index order.
std::vector<UncertaintySample> draw_samples(const UncertaintySet& u);

/// How many samples draw_samples(u) gives (2^P for vertices, else u.samples), without drawing them;
/// throws as draw_samples does for vertices of more than 20 parameters.
std::size_t sample_count(const UncertaintySet& u);

/// The scenario with one sample's factors applied to its plant.
Scenario apply_sample(const Scenario& s, const UncertaintySet& u, const UncertaintySample& sample);

struct SweepRow {
  int index = 0;
  std::vector<double> factors;
  ExitCode status = ExitCode::ok;
  std::string reason;  ///< why a run is not ok (invalid_config: which check the sampled plant failed)
  std::array<double, 6> ise{}, iae{}, rmse{};  ///< not flown (zeros, empty in runs.csv) for invalid_config
  /// The run's final-window verdict (RunOutput::settling): settled only when it ended ok and its largest
  /// position error after the last disturbance's recovery stayed within metrics.settle_tolerance_m.
  bool settled = false;
  bool settle_observed = false;     ///< false: the window held no row (runs.csv leaves `settled` empty)
  double settle_max_error_m = 0.0;  ///< the largest position error in that window (0 when not flown)
};

struct StateSummary {
  double mean = 0, median = 0, p95 = 0, worst = 0, cvar95 = 0;
};

struct SweepSummary {
  std::array<StateSummary, 6> ise;  ///< over the runs that ended ok
  int runs = 0;             ///< every sample, flown or not
  int invalid_configs = 0;  ///< samples whose plant failed validation: not flown, not controller failures
  int failures = 0;         ///< flown runs that did not end ok (the controller's failures)
  int ok_runs = 0;          ///< runs that ended ok: the statistics are over these (none: no statistics)
  int settled_runs = 0;     ///< of the ok runs, those that settled (the rest stayed bounded, no more) ...
  int settling_not_observed_runs = 0;  ///< ... but for these, whose final window held no row
  double failure_rate_ci_low = 0, failure_rate_ci_high = 0;  ///< Clopper–Pearson 95 % over the flown runs
};

/// Exact (Clopper–Pearson) 95 % interval for k failures in n runs.
std::pair<double, double> clopper_pearson_95(int k, int n);

/// Mean of the worst 5 % (at least one value), the conditional value at risk at 95 %.
double cvar95(std::vector<double> values);

SweepSummary summarise(const std::vector<SweepRow>& rows);

/// Whether any of `samples` gives a plant that passes validation (stopping at the first that does);
/// if none does, the reason of the first, for the message of a campaign that cannot fly at all.
std::optional<std::string> no_sample_flies(const Scenario& s, const UncertaintySet& u,
                                           const std::vector<UncertaintySample>& samples);

/// Runs the samples with index % shard_count == shard_index (0-based) on `threads` threads; stops early
/// (returning the finished rows, in index order) when `stop` becomes true. `progress` counts finished runs.
/// Each sampled plant is validated like a written one: one that fails gets status invalid_config with the
/// reason and is not flown. An exception in a worker stops the others and is rethrown here.
std::vector<SweepRow> run_sweep(const Scenario& s, const UncertaintySet& u, const std::vector<UncertaintySample>& samples,
                                int threads, int shard_index, int shard_count, const std::atomic<bool>& stop,
                                std::atomic<int>& progress);

}  // namespace quadtrack
