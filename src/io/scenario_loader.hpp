#pragma once
// Scenario YAML → Scenario, with validation. Every error is a ConfigError whose message names the
// file, the line and column, the dotted key, the offending value and what was expected, e.g.
//   scenarios/x.yaml:12:12: controller.inner.omega3: got -1, expected a finite number >= 0
// Values given with --set are reported as coming from `--set KEY`.
#include <stdexcept>
#include <string>
#include <vector>

#include "io/scenario.hpp"

namespace quadtrack {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads and validates a scenario file; `overrides` are "dotted.key=VALUE" strings (VALUE is YAML).
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides = {});

/// The same from text; `label` stands for the file name in messages.
Scenario load_scenario_text(const std::string& text, const std::string& label,
                            const std::vector<std::string>& overrides = {});

}  // namespace quadtrack
