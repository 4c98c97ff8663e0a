#pragma once
// Tracking metrics from the full-rate record (never the decimated log), for x, y, z, φ, θ, ψ.
// Errors: position − ξ_d; φ − φ_d and θ − θ_d against the (prefiltered) setpoints the attitude loop
// was given; ψ − ψ_d wrapped to (−π, π]. Integrals by the trapezoidal rule over the record's steps.
//   ISE = ∫e² dt,  IAE = ∫|e| dt,  RMSE = √(ISE / T),  max |e|.
#include <array>
#include <string>
#include <vector>

#include "sim/simulator.hpp"

namespace quadtrack {

inline constexpr std::array<const char*, 6> kStateNames{"x", "y", "z", "phi", "theta", "psi"};

struct TrackingMetrics {
  std::array<double, 6> ise{}, iae{}, rmse{}, max_abs_error{};
  double t_start_s = 0.0, t_end_s = 0.0;  ///< the window actually covered
};

/// Error of each of the six states at one record row.
std::array<double, 6> tracking_errors(const Sample& s);

/// Metrics over samples with t_start ≤ t ≤ t_end (defaults: the whole record).
TrackingMetrics compute_metrics(const std::vector<Sample>& record, double t_start_s = 0.0,
                                double t_end_s = 1e300);

}  // namespace quadtrack
