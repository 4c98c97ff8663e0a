#pragma once
// The reports of `quadtrack gains`, one per kind of controller; the registry (experiments/controllers.hpp) says
// which one a controller uses.
#include <string>

#include <nlohmann/json.hpp>

#include "experiments/scenario.hpp"

namespace quadtrack {

struct GainsReport {
  nlohmann::json json;  ///< for `gains --json`
  std::string text;     ///< for the terminal
};

/// The inner loop's H∞ design (T, X, Y, Z, γ, the Theorem's conditions) and hover gains with poles.
GainsReport hinf_gains_report(const Scenario& s);
/// Every gain cascade_pid's triple-pole rule derives, with each loop's design-model poles.
GainsReport cascade_pid_gains_report(const Scenario& s);
/// Lee et al.'s gains from the two bandwidths.
GainsReport geometric_se3_gains_report(const Scenario& s);

}  // namespace quadtrack
