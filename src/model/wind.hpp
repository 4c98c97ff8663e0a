#pragma once
// Dryden turbulence, MIL-F-8785C / MIL-HDBK-1797 low-altitude forms (h < 1000 ft), as a wind velocity in
// the inertial frame (x, y horizontal along the mean wind's longitudinal and lateral axes, z vertical).
//
// With h and W20 in feet and ft/s inside the formulas (converted from SI here):
//   L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2,   σ_w = 0.1 W20,  σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4
// and the one-sided temporal spectra (rad/s) at airspeed V, each of variance σ²:
//   Φ_u(ω) = σ_u² (2 L_u / (π V)) / (1 + (L_u ω / V)²)
//   Φ_v(ω) = σ_v² (L_v / (π V)) (1 + 3 (L_v ω / V)²) / (1 + (L_v ω / V)²)²,   Φ_w likewise with L_w, σ_w.
// Realised by the shaping filters H_u = σ_u √(2L_u/(πV)) / (1 + (L_u/V) s) and
// H_v = σ_v √(L_v/(πV)) (1 + √3 (L_v/V) s) / (1 + (L_v/V) s)², driven by seeded Gaussian white noise, and
// sampled once per simulation step before the run (so the loop stays allocation-free).
#include <vector>

#include <Eigen/Dense>

#include "model/disturbance.hpp"

namespace quadtrack {

struct DrydenScales {
  double L_u_m, L_v_m, L_w_m;
  double sigma_u_mps, sigma_v_mps, sigma_w_mps;
};

DrydenScales dryden_scales(double altitude_m, double wind_speed_20ft_mps);

/// Analytic one-sided PSD [(m/s)²/(rad/s)] of component 0 (u), 1 (v) or 2 (w) at ω [rad/s].
double dryden_psd(const DrydenScales& s, double airspeed_mps, int component, double omega_radps);

/// A precomputed wind-velocity series: the sum of a scenario's dryden disturbances, each active from its
/// t_s for its duration_s (0: to the end), sampled every `dt_s` over [0, duration_s].
class WindSeries {
 public:
  WindSeries() = default;
  WindSeries(const std::vector<Disturbance>& disturbances, double dt_s, double duration_s);
  bool empty() const { return samples_.empty(); }
  /// Linear interpolation between samples; zero outside the series or when empty.
  Eigen::Vector3d at(double t_s) const;

 private:
  double dt_ = 1.0;
  std::vector<Eigen::Vector3d> samples_;
};

/// One component's Dryden series with unit-variance noise driving the shaping filter at step dt (for tests).
std::vector<double> dryden_component(const DrydenScales& s, double airspeed_mps, int component, double dt_s, std::size_t n,
                                     unsigned long seed);

}  // namespace quadtrack
