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

std::string summary_json(const SweepSummary& s, const std::vector<SweepRow>& rows, bool interrupted);

}  // namespace quadtrack
