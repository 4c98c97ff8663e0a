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

/// controller.defaults applied to a scenario: the loader calls it once every key is read, and whatever
/// changes the controller type or the vehicle of a loaded scenario calls it again (`compare`). What an
/// earlier call set is undone first. With a rule that picks the design (`design`, or `auto` on a vehicle
/// that is not the paper's), for an H∞ structure:
/// - when the file gives no weight key (Scenario::inner_weights_given), the weights become
///   `design_weights_report`'s from the paper's with the default options;
/// - for underactuated_hinf on a vehicle that is not the paper's, the outer loop's recommended settings,
///   each where the file gives none (Scenario::outer_given), as `design --write` writes them:
///   attitude_update `inner_feedforward` (with the exact inversion), reference_thrust `tilted`,
///   drag_feedforward `true` (Scenario::outer_from_rule says which it set).
/// Throws as design_weights_report does.
void apply_controller_defaults(Scenario& s);

/// Whether `options` are the default design options for `s` (the ones the rule designs with).
bool default_design_options(const Scenario& s, const WeightDesignOptions& options);

}  // namespace quadtrack
