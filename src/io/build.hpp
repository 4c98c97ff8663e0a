#pragma once
// From a validated Scenario to a finished run: builds the reference, plant and controller, simulates,
// and computes the metrics from the full-rate record.
#include <memory>

#include "control/controller.hpp"
#include "io/scenario.hpp"
#include "metrics/metrics.hpp"

namespace quadtrack {

std::unique_ptr<Controller> make_controller(const Scenario& s, const Reference& reference);

struct RunOutput {
  Scenario scenario;
  PlantParams plant;
  SimResult sim;
  TrackingMetrics metrics;  ///< over the scenario's metrics window
  double wall_time_s = 0.0;
};

/// Runs a scenario. Throws ConfigError-free std::invalid_argument only for inconsistent scenarios that
/// escaped the loader; a diverged run is a normal result.
RunOutput run_scenario(const Scenario& s);

}  // namespace quadtrack
