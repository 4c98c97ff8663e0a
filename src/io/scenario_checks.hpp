#pragma once
// Checks of the scenario loader (io/scenario_loader.cpp) that join keys of one section once it is read,
// each failing as a ConfigError with the file, line, key and value (yaml_reading::fail).
#include "experiments/scenario.hpp"
#include "trajectory/reference.hpp"
#include "io/yaml_reader.hpp"

namespace quadtrack {

/// initial_state.body_rate_radps beside euler_rate_radps: one of the two (a --set of one replaces the
/// other given by the file; a file that gives both is refused), and the body rates converted to the Euler
/// rates the plant starts from, η̇ = W(η)⁻¹ ω, which must be finite and inside ±kMaxRateRadps.
/// `i`: the reader of initial_state, after its keys.
void check_initial_rates(const yaml_reading::Context& c, yaml_reading::MapReader& i, Scenario& s);

/// wind.steady_mps that is not zero needs drag it reaches (the rule in the function's comment).
/// `wind`: the reader of the wind section, after its keys.
void check_steady_wind(const yaml_reading::Context& c, yaml_reading::MapReader& wind, const Scenario& s);

/// controller.defaults (experiments/design.hpp, apply_controller_defaults), once every key is read: records
/// which of the rule's keys the file (after --set) gives, then applies the rule; a design the rule cannot
/// make is a ConfigError naming controller.defaults. `root`: the scenario's YAML after the overrides.
void apply_defaults(Scenario& s, const YAML::Node& root, const yaml_reading::Context& c);

/// The reference `reference` built from s.reference, sampled over the run: its position within
/// kMaxPositionM, the spline through the waypoints' yaws within kMaxAngleRad, and its position, yaw and
/// their first four derivatives finite (or a run would be scored against NaN). `ref_node`: the reference's
/// YAML, for the message's place.
void check_reference_path(const Scenario& s, const Reference& reference, const YAML::Node& ref_node,
                          const yaml_reading::Context& c);

}  // namespace quadtrack
