#pragma once
// compare.csv from finished comparison runs (compare.md and docs/COMPARISON.md are templates of compare.json).
#include <string>
#include <vector>

#include "experiments/compare.hpp"

namespace quadtrack {

std::string compare_csv(const std::vector<ComparisonRow>& rows);

}  // namespace quadtrack
