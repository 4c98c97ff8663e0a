#pragma once
// Fair comparison of controllers on the same plants, references and disturbances (`quadtrack compare`).
//
// Tuning protocol for the field's controllers (cascade_pid, geometric_se3): each has one bandwidth
// scalar (cascade_pid: the rate-loop ω_r of its gain rule; geometric_se3: the attitude bandwidth ω_a with
// ω_p = ω_a/12). On the tuning scenario with its plant made exactly nominal and no disturbances, the scalar
// is chosen on a log grid over [10, 400] rad/s (25 points) so that the position ISE (x + y + z) is
// closest to the paper controller's on the same run. Every controller then flies every scenario with
// the same actuator limits.
//
// A scenario with an `uncertainty` section is flown as written ("as_written") and at every vertex of its
// uncertainty box (whatever its own sampling plan); compare.md then adds, per controller, the worst ISE
// over the vertices.
#include <string>
#include <vector>

#include "experiments/runner.hpp"
#include "experiments/campaign.hpp"

namespace quadtrack {

struct BandwidthTuning {
  std::string controller;
  double target_position_ise = 0.0;
  double chosen_radps = 0.0;
  double achieved_position_ise = 0.0;
  std::vector<std::pair<double, double>> grid;  ///< (bandwidth, position ISE)
};

/// Sets the controller type (and, for the field controllers, the bandwidth) of a scenario.
Scenario with_controller(Scenario s, std::string type, double bandwidth_radps = 0.0);

BandwidthTuning tune_bandwidth(const Scenario& tuning_scenario, std::string type, int threads);

/// The uncertain parameters of one vertex and their factors (empty for the scenario as written).
using VertexFactors = std::vector<std::pair<std::string, double>>;

/// The variant label of a scenario flown on its own plant. Not "nominal": a scenario's plant may carry
/// scales and cross inertia (paper_circle's +40 %), and "nominal" means on every page exactly the
/// controllers' model (scales 1, no cross inertia).
inline constexpr const char* kAsWritten = "as_written";

/// One plant a scenario is flown on: as written (kAsWritten) or one vertex of its uncertainty box.
struct ComparisonVariant {
  std::string label;  ///< "as_written", "vertex_00", ...
  VertexFactors factors;
  Scenario scenario;
};

/// The scenario as written, then (unless `vertices` is false or it has no uncertainty set) every vertex.
/// A vertex whose plant fails the loader's checks (PlantParams::validate, e.g. an inertia no rigid body
/// has) is not flown, as `sweep` does not fly it: its label and reason go to `not_flown`.
std::vector<ComparisonVariant> comparison_variants(const Scenario& s, bool vertices,
                                                   std::vector<std::string>* not_flown = nullptr);

struct ComparisonRow {
  std::string scenario;
  std::string controller;
  const RunOutput* run = nullptr;
  std::string variant = kAsWritten;
  VertexFactors factors;  ///< written to compare.csv as "mass=0.6;Ixx=1.4;..."
};

}  // namespace quadtrack
