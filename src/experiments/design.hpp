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

/// Whether `v` is the paper's vehicle: Table 1's nominal mass and inertia (a preset or a file's own
/// vehicle that differs in either is another vehicle, whatever its rotors).
bool is_paper_vehicle(const VehicleParams& v);

/// controller.defaults applied to a loaded scenario (the loader calls it once every key is read): for an
/// H∞ structure whose file gives no weight key (`weights_given` false) and a rule that picks the design
/// (`design`, or `auto` on a vehicle that is not the paper's), the weights become `design_weights_report`'s
/// from the paper's with the default options; and, for underactuated_hinf with the exact inversion whose
/// file gives no attitude_update (`attitude_update_given` false), the attitude_update it recommends.
/// Throws as design_weights_report does.
void apply_controller_defaults(Scenario& s, bool weights_given, bool attitude_update_given);

}  // namespace quadtrack
