#pragma once
// The tuning protocol for the baseline's altitude weights (IMPLEMENTATION_NOTES §6).
//
// The paper tuned only the baseline's altitude controller, "to present a similar performance". We make
// that a reproducible search: with both controllers on the exactly nominal plant (scales 1, no cross
// inertia), find R_z (Q_z held at the scenario's value) such that the baseline's z ISE equals the
// proposed controller's within a relative tolerance. The search evaluates a log-spaced grid over
// [R_min, R_max] (4 points per decade); if the ISE crosses the target it bisects (in log R) inside the
// first bracket until the tolerance is met; if it never does, the grid point closest to the target is
// taken and the floor and the gap are reported — the baseline's structure is not changed to close it.
#include <vector>

#include "experiments/runner.hpp"

namespace quadtrack {

struct TuningPoint {
  double R_z = 0.0;
  double ise_z = 0.0;
  ExitCode status = ExitCode::ok;
};

struct BaselineTuning {
  double target_ise_z = 0.0;  ///< the proposed controller's z ISE on the nominal plant
  double tolerance = 0.0;     ///< relative
  double R_min = 0.0, R_max = 0.0;
  Vector3d Q_z_diag = Vector3d::Zero();
  std::vector<TuningPoint> evaluated;  ///< grid, then bisection points, in evaluation order
  double chosen_R_z = 0.0;
  double achieved_ise_z = 0.0;
  bool matched = false;
  double floor_ise_z = 0.0;  ///< the smallest z ISE seen over the search
  double relative_gap() const { return achieved_ise_z / target_ise_z - 1.0; }
};

BaselineTuning tune_baseline_z(const Scenario& proposed, const Scenario& baseline, double tolerance = 0.02,
                               double R_min = 1e-4, double R_max = 1e3, int threads = 2);

}  // namespace quadtrack
