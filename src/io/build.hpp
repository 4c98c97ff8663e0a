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

/// Runs a scenario (validated by the loader; a diverged run is a normal result). With
/// `keep_record = false` the full-rate record is dropped once the metrics are computed (campaigns).
RunOutput run_scenario(const Scenario& s, bool keep_record = true);

/// Runs independent scenarios on up to `threads` threads. Results are in input order and identical to
/// running them one by one (each run is deterministic and shares nothing).
std::vector<RunOutput> run_scenarios(const std::vector<Scenario>& scenarios, int threads, bool keep_record);

/// The same scenario with the plant made exactly the nominal model: scales 1, no cross inertia.
Scenario nominal_plant(Scenario s);
/// The same scenario with plant mass and inertia scales set (cross terms kept).
Scenario scaled_plant(Scenario s, double mass_scale, const Vector3d& inertia_scale);

}  // namespace quadtrack
