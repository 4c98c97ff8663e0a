#pragma once
// `quadtrack design`: the inner loop's H∞ weights chosen for a scenario's vehicle and actuator
// (control/hinf_design.hpp has the criterion), as a report and as the scenario that flies them.
#include <string>

#include <nlohmann/json.hpp>

#include "control/hinf_design.hpp"
#include "experiments/scenario.hpp"

namespace quadtrack {

struct DesignReport {
  nlohmann::json json;  ///< for `design --json`
  std::string text;     ///< for the terminal
  Scenario designed;    ///< the scenario with controller.inner.channel_weights set to the design
};

/// The options from the scenario (motor lag in rotors mode, inner rate) with the given envelope and fractions.
WeightDesignOptions design_options_for(const Scenario& s, WeightDesignOptions options);

/// Designs the weights for `s` (its nominal vehicle, its plant's actuator): per channel the authority,
/// the pole limit, the input and designed weights with their hover poles and peak step demands, and
/// the margin (authority / demand). Throws std::invalid_argument or HinfInfeasible.
DesignReport design_weights_report(const Scenario& s, const WeightDesignOptions& options);

}  // namespace quadtrack
