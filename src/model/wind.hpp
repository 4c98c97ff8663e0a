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
// sampled once per simulation step as the run goes: the filters' states and generators are all a series
// keeps, so its memory does not grow with the run (and the loop stays allocation-free).
#include <array>
#include <cstddef>
#include <random>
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

/// One component's shaping filter driven by its own seeded white noise: next() is the next sample.
class DrydenFilter {
 public:
  DrydenFilter() = default;
  DrydenFilter(const DrydenScales& s, double airspeed_mps, int component, double dt_s, unsigned long seed);
  double next();

 private:
  std::mt19937_64 gen_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  int component_ = 0;
  double a_ = 0, gain_ = 0, amplitude_ = 0, dt_over_T_ = 0;
  double x1_ = 0, x2_ = 0;
};

/// A wind-velocity series generated as the run goes: a steady wind (the scenario's wind.steady_mps,
/// inertial frame) plus the sum of its dryden disturbances, each active from its t_s for its duration_s
/// (0: to the end), sampled every `dt_s` over [0, duration_s]. It keeps two samples and the filters,
/// whatever the duration; the gust samples are the same, bit for bit, as a series drawn in full before
/// the run. The plant's drag acts on the airspeed ξ̇ − wind, as RotorPy's wind does on its drag.
class WindSeries {
 public:
  WindSeries() = default;
  WindSeries(const std::vector<Disturbance>& disturbances, double dt_s, double duration_s,
             const Eigen::Vector3d& steady_mps = Eigen::Vector3d::Zero());
  /// No gusts (the steady part aside).
  bool empty() const { return sources_.empty(); }
  /// steady + gusts, the gusts linearly interpolated between samples: zero before 0 and without dryden
  /// disturbances, the last sample after the end. Times are asked in order as a run goes; an earlier
  /// time than the last one replays from the start. [m/s]
  Eigen::Vector3d at(double t_s) { return steady_ + gust_at(t_s); }
  /// The gusts alone. [m/s]
  Eigen::Vector3d gust_at(double t_s);

 private:
  struct Source {
    std::array<DrydenFilter, 3> filters;
    double t_s = 0, duration_s = 0;
  };
  void restart();
  Eigen::Vector3d generate();  ///< the sample of index next_, then next_ + 1
  std::vector<Disturbance> dryden_;
  std::vector<Source> sources_;
  Eigen::Vector3d steady_ = Eigen::Vector3d::Zero();
  double dt_ = 1.0;
  std::size_t n_ = 0;      ///< samples in the series
  std::size_t next_ = 0;   ///< index of the next sample generate() makes
  // Samples k_, k_ + 1 and k_ + 2 (those that exist). Three, not two: a step's first time k·dt can round
  // to just below the previous step's last, (k−1)·dt + dt, and must not send the series back to its start.
  std::size_t k_ = 0;
  std::array<Eigen::Vector3d, 3> window_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
};

/// One component's Dryden series with unit-variance noise driving the shaping filter at step dt (for tests).
std::vector<double> dryden_component(const DrydenScales& s, double airspeed_mps, int component, double dt_s, std::size_t n,
                                     unsigned long seed);

}  // namespace quadtrack
