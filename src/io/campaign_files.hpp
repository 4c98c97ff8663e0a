#pragma once
// The files of a campaign (`quadtrack sweep`, `quadtrack merge`).
#include <string>
#include <vector>

#include "experiments/campaign.hpp"

namespace quadtrack {

/// runs.csv text (full round-trip precision) and its parser (for `merge`). The parser refuses (with
/// std::invalid_argument naming file:line) a header that is not ours, an index that is not a whole number
/// >= 0, an unknown status, and a value that is not a finite number.
std::string runs_csv(const UncertaintySet& u, const std::vector<SweepRow>& rows);
/// runs.csv's text columns (runs.mat holds them as cell arrays; every other column is numbers, NaN where empty).
inline const std::vector<std::string> kRunsTextColumns{"status", "status_reason"};
std::vector<SweepRow> parse_runs_csv(const std::string& text, std::vector<std::string>& names, const std::string& label);

/// The scored window of a campaign's runs (MetricsAccumulator over sweep.yaml's metrics window): every
/// row is at k·dt for k = 0 … round(duration/dt), and a run that ended ok was scored from the first row at
/// or after metrics_window_start_s to the last at or before its end (or the run's end).
struct ScoredWindow {
  double full_s = 0.0;  ///< an ok run's scored duration T; a failed run's is at most this
};
ScoredWindow scored_window(double dt_s, double duration_s, double window_start_s, double window_end_s);

/// Why `row` cannot be what a sweep wrote (one sentence naming the column and its value and the rule),
/// or "" if it can be. The rules, from MetricsAccumulator: ISE, IAE and RMSE are >= 0; RMSE = sqrt(ISE / T)
/// with one T for all six columns (exactly `w.full_s` when the run ended ok, at most it otherwise); IAE <=
/// T·RMSE (Cauchy–Schwarz on the trapezoid sums: IAE² <= T·ISE); an ok row has no status_reason and a
/// failed one has one.
std::string impossible_row(const SweepRow& row, const ScoredWindow& w);

std::string summary_json(const SweepSummary& s, const std::vector<SweepRow>& rows, bool interrupted);

}  // namespace quadtrack
