#pragma once
// Gain synthesis of the underactuated nonlinear H∞ controller (paper section 4.1).
//
// For the weights of eq. 28 (Q = diag(ω1², ω2², ω3²) ⊗ 1, S = 0, R = ωu²·1) the Riccati-type
// equation 25 has the closed-form solution of IMPLEMENTATION_NOTES §3, with s = √(ω2² + 2 ω1 ω3) and
// κ = 1/ωu² − 1/γ² > 0:
//     T1 = ω1/√κ, T2 = s/√κ, T3 = ω3/√κ,   X = ω1 ω3, Y = ω1 s, Z = ω3 (s − 2 ω1).
// The state-dependent gains of eq. 27 (K_I with the sign corrected, IMPLEMENTATION_NOTES §2.2) are
//     K_D = T1⁻¹ (T2 + I_aa⁻¹ C_aa T1 + I_aa⁻¹ R⁻¹ (S1ᵀ + T1))
//     K_P = T1⁻¹ (T3 + I_aa⁻¹ C_aa T2 + I_aa⁻¹ R⁻¹ (S2ᵀ + T2))
//     K_I = T1⁻¹ (     I_aa⁻¹ C_aa T3 + I_aa⁻¹ R⁻¹ (S3ᵀ + T3))
// γ cancels from the gains; it only fixes ρ = T1.
#include <Eigen/Dense>

namespace quadtrack {

using Eigen::Matrix4d;

/// The four scalar weights of eq. 28 and the attenuation level γ.
struct HinfWeights {
  double omega1 = 0.1;   ///< weight on the error rate
  double omega2 = 3.0;   ///< weight on the error
  double omega3 = 9.0;   ///< weight on the error integral (0 = the paper's ablation, no integral action)
  double omega_u = 1.5;  ///< weight on the additional control u
  double gamma = 3.0;    ///< attenuation level, must exceed ω_u

  void validate() const;  ///< throws std::invalid_argument with the offending value
};

/// Solution of eq. 25 in the structured form T = [T1 T2 T3] (each n_a×n_a) and X, Y, Z, with the
/// weight blocks needed by eq. 27.
struct HinfDesign {
  Matrix4d T1, T2, T3;
  Matrix4d X, Y, Z;
  Matrix4d S1, S2, S3;  ///< blocks of S (zero for eq. 28)
  Matrix4d R_inverse;
  double gamma = 0.0;
};

/// Closed-form design for the eq. 28 weights (IMPLEMENTATION_NOTES §3).
HinfDesign analytic_hinf_design(const HinfWeights& w);

struct HinfGains {
  Matrix4d K_D, K_P, K_I;
};

/// Eq. 27 gains at a state, from a design and the nominal I_aa, C_aa at that state.
HinfGains hinf_gains(const HinfDesign& design, const Matrix4d& I_aa, const Matrix4d& C_aa);

/// The printed closed forms under eq. 28 (used to check `hinf_gains`).
HinfGains analytic_eq28_gains(const HinfWeights& w, const Matrix4d& I_aa, const Matrix4d& C_aa);

}  // namespace quadtrack
