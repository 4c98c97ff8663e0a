#pragma once
// Scenario YAML → Scenario, with validation. Every error is a ConfigError whose message names the
// file, the line and column, the dotted key, the offending value and what was expected, e.g.
//   scenarios/x.yaml:12:12: controller.inner.omega3: got -1, expected a finite number >= 0
// Values given with --set are reported as coming from `--set KEY`.
#include <stdexcept>
#include <string>
#include <vector>

#include "experiments/scenario.hpp"

namespace quadtrack {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A scenario file may be at most this large (it is read whole; a larger one is refused). [bytes]
inline constexpr std::size_t kMaxScenarioBytes = std::size_t{16} << 20;

/// A scenario name is data, never a path: 1–100 of [A-Za-z0-9._-], starting with a letter or digit
/// (so never "", ".", "..", "/abs", "../x", or anything a shell or a file system reads specially).
bool valid_scenario_name(const std::string& name);

/// Loads and validates a scenario file; `overrides` are "dotted.key=VALUE" strings (VALUE is YAML).
/// Only a regular file of at most kMaxScenarioBytes is read. The file must hold one YAML document of
/// UTF-8 text with no NUL byte, no key given twice and no key without a value. The controller is built
/// once (DARE, H∞ gains), so a design that cannot be built is a ConfigError here.
/// A controller's section (controller.inner, controller.cascade_pid, ...) is read only for a controller
/// that reads it and refused otherwise, unless `every_controller` (compare, which flies them all).
/// With `reference_optional` a scenario may leave out `reference` (Scenario::reference_given is then
/// false): a controller for another simulator's loop, whose every update brings its own setpoint, or a
/// plant an Env flies open loop.
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides = {},
                       bool every_controller = false, bool reference_optional = false);

/// Refuses (ConfigError) a campaign in which no sample gives a plant that can be flown: `validate`, `run`
/// and `sweep` call it on the plan they use (after --samples, --seed, --sampling), as does Python's sweep.
void check_campaign(const Scenario& s);

/// The same from text; `label` stands for the file name in messages.
Scenario load_scenario_text(const std::string& text, const std::string& label,
                            const std::vector<std::string>& overrides = {}, bool every_controller = false,
                            bool reference_optional = false);

}  // namespace quadtrack
