#pragma once
// Measured L2 gain of the H∞ inner loop (paper eq. 20):  sqrt(∫‖ζ‖²dt / ∫‖d‖²dt),  ζ = W [x_a; u],
// ‖ζ‖² = [x_a; u]ᵀ [[Q, S], [Sᵀ, R]] [x_a; u],  u = −R⁻¹ (Sᵀ + T) x_a  (eq. 26).
//
// Settings:
//  (a)  the error dynamics of eq. 18, I_aa T ẋ_a + C_aa T x_a = u + d, at hover (I_aa constant,
//       C_aa = 0): the linear time-invariant system the Theorem's bound applies to. Also its H∞ norm
//       from the frequency response, as a cross-check of the time-domain measurements.
//  (a′) the same error dynamics with I_aa(q(t)), C_aa(q(t), q̇(t)) along a prescribed attitude motion
//       (roll/pitch oscillation and a yaw sweep), where the Theorem's V still applies to the angular
//       block (Ṁ = C + Cᵀ) but not to the z row (İ_aa,zz ≠ 0 while C_aa,zz = 0).
//  (b)  the full nonlinear closed loop on the nominal model (eqs. 8–9) flown by the inner law (eqs. 27,
//       29) around hover, with d entering as the paper's δ_a = T1⁻¹ d on the active generalised forces.
// Signals: finite steps, finite sinusoids swept in frequency, band-limited random signals (seeded), and a
// worst-case search (frequency and direction from the frequency response of (a), refined by golden
// section). Each run continues after d ends until the response has decayed, so all of ζ's energy counts.
#include <string>
#include <vector>

#include "control/underactuated_hinf.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

struct L2Measurement {
  std::string setting;  ///< "a", "a'", "b"
  std::string family;   ///< "step", "sine", "random", "worst-case"
  std::string signal;   ///< human-readable parameters
  double frequency_radps = 0.0;  ///< for sine and worst-case
  double gain = 0.0;
  double gamma = 0.0;
};

struct L2GainReport {
  std::vector<L2Measurement> measurements;
  double hinf_norm_a = 0.0;              ///< sup_ω σ_max of the (a) system, frequency domain
  double hinf_norm_frequency_radps = 0.0;
  double gamma = 0.0;
  std::vector<std::pair<double, double>> sigma_max_a;  ///< (ω, σ_max(ω)) on the sweep grid
};

struct L2GainOptions {
  unsigned seed = 1;
  int sine_frequencies = 24;   ///< log-spaced over [0.05, 500] rad/s
  double amplitude_b = 0.05;   ///< |d| for the nonlinear setting (d = T1 δ_a)
  bool include_nonlinear = true;
};

/// sup over a log grid (1e-4 to 1e3 rad/s, 400 points) of σ_max of the setting-(a) frequency response.
double hinf_norm_at_hover(const VehicleParams& nominal, const InnerParams& inner);

L2GainReport measure_l2_gain(const VehicleParams& nominal, const InnerParams& inner, const L2GainOptions& options);

}  // namespace quadtrack
