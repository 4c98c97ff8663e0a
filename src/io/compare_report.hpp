#pragma once
// compare.csv and compare.md (and docs/COMPARISON.md's body) from finished comparison runs.
#include <string>
#include <vector>

#include "experiments/compare.hpp"

namespace quadtrack {

std::string compare_csv(const std::vector<ComparisonRow>& rows);
std::string compare_markdown(const std::vector<ComparisonRow>& rows, const std::vector<BandwidthTuning>& tunings,
                             const std::string& figures_dir);

}  // namespace quadtrack
