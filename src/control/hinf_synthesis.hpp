#pragma once
// Synthesis of the underactuated nonlinear H∞ controller from general weights (the Theorem, eqs. 24–25).
//
// Given W'W = [[Q, S], [Sᵀ, R]] (eq. 21; Q 3n×3n, S 3n×n, R n×n, n = n_a = 4) and γ, find
// T = [T1 T2 T3] and symmetric X, Y, Z with
//   [[0, Y, X], [Y, 2X, Z + 2X], [X, Z + 2X, 0]] + Q + γ⁻² TᵀT − (Sᵀ + T)ᵀ R⁻¹ (Sᵀ + T) = 0.     (25)
//
// Method (derived in docs/HINF.md). With K = R⁻¹ − γ⁻² 1 > 0 and F = K⁻¹ R⁻¹ Sᵀ, eq. 25 is
//   UᵀU = N + blocks(X, Y, Z),   U = K^{1/2} (T + F),   N = Q − S R⁻¹ Sᵀ + S R⁻¹ K⁻¹ R⁻¹ Sᵀ.
// Block by block, with U = [U1 U2 U3] and U1 = N11^{1/2} (the symmetric root, which gives T1 = ρ·1
// whenever N11 is a multiple of 1, as in eq. 28):
//   (1,3), (3,3):  (N13 + X)ᵀ N11⁻¹ (N13 + X) = N33            → a CARE in X (stabilising root)
//   (1,2), (2,2):  (N12 + Y)ᵀ N11⁻¹ (N12 + Y) = N22 + 2X       → a CARE in Y
//   (2,3):         Z = U2ᵀ U3 − N23 − 2X, which must be symmetric.
// The last condition holds when the weight blocks commute (e.g. Q_ij = V D_ij Vᵀ, S_i = V E_i Vᵀ,
// R = V F Vᵀ with a common V); otherwise eq. 25 has no solution of the Theorem's form and the synthesis
// says so. Every condition of the Theorem is checked and a failure names the condition and the values.
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "control/hinf_gains.hpp"

namespace quadtrack {

using Eigen::Vector4d;
using Matrix12d = Eigen::Matrix<double, 12, 12>;
using Matrix12x4d = Eigen::Matrix<double, 12, 4>;

struct HinfGeneralWeights {
  Matrix12d Q = Matrix12d::Identity();
  Matrix12x4d S = Matrix12x4d::Zero();
  Matrix4d R = Matrix4d::Identity();
  double gamma = 2.0;
};

/// The weights of eq. 28 in general form: Q = diag(ω1², ω2², ω3²) ⊗ 1, S = 0, R = ωu² 1.
HinfGeneralWeights eq28_weights(const HinfWeights& w);

/// Eq. 28 with one set of weights per active coordinate [z φ θ ψ] (`controller.inner.channel_weights`):
/// Q = blkdiag(diag(ω1,i²), diag(ω2,i²), diag(ω3,i²)), S = 0, R = diag(ω_u,i²), one γ. The blocks are
/// diagonal, so they commute and eq. 25 has the Theorem's form (solved by synthesize_hinf). γ is one
/// number because the Theorem has one attenuation level; it cancels from the gains.
struct HinfChannelWeights {
  Vector4d omega1 = Vector4d::Constant(0.1);
  Vector4d omega2 = Vector4d::Constant(3.0);
  Vector4d omega3 = Vector4d::Constant(9.0);
  Vector4d omega_u = Vector4d::Constant(1.5);
  double gamma = 3.0;

  static HinfChannelWeights uniform(const HinfWeights& w);
  /// Channel i as eq. 28 weights (its ω's and the common γ).
  HinfWeights channel(int i) const;
  void validate() const;  ///< each channel as HinfWeights::validate; throws std::invalid_argument
};

HinfGeneralWeights channel_general_weights(const HinfChannelWeights& w);

class HinfInfeasible : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct HinfSynthesis {
  HinfDesign design;
  double residual = 0.0;  ///< ‖lhs of eq. 25‖_F / max(1, ‖Q‖_F)
  double min_eig_X = 0, min_eig_Y = 0, min_eig_Z = 0, min_eig_coupling = 0;  ///< Z − X Y⁻¹ X + 2X
  double min_eig_Q_minus_SRS = 0;  ///< Q − S R⁻¹ Sᵀ
  double sqrt_sigma_max_R = 0;
};

/// Solves eq. 25; throws HinfInfeasible naming the failed condition.
HinfSynthesis synthesize_hinf(const HinfGeneralWeights& w);

/// Left-hand side of eq. 25 for a design and weights (for checks).
Matrix12d eq25_lhs(const HinfDesign& d, const HinfGeneralWeights& w);

}  // namespace quadtrack
