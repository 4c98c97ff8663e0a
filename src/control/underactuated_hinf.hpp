#pragma once
// Inner loop: the underactuated nonlinear H∞ controller of section 4 on the active coordinates
// q_a = [z φ θ ψ].
//
//  1. Error x_a = [q̇_a − q̇_a^d; q_a − q_a^d; ∫(q_a − q_a^d)dt] (eq. 13), ψ error wrapped to (−π, π].
//  2. Control acceleration (eq. 27, error rate per IMPLEMENTATION_NOTES §2.1):
//        q̈_c = q̈_a^d − K_D (q̇_a − q̇_a^d) − K_P q̃_a − K_I ∫q̃_a dt,   gains at the current state,
//     evaluated without forming the gain matrices: with v1 = T1 ė + T2 e + T3 ∫e and
//     v2 = (S1ᵀ+T1) ė + (S2ᵀ+T2) e + (S3ᵀ+T3) ∫e,
//        q̈_c = q̈_a^d − T1⁻¹ [T2 ė + T3 e + I_aa⁻¹ (C_aa v1 + R⁻¹ v2)]
//     (the same expression regrouped; a test checks it against the gains of hinf_gains()).
//  3. Applied forces (eq. 29, general partitioned form):
//        Γ_a = (I_aa − I_ap I_pp⁻¹ I_pa) q̈_c + b_a − I_ap I_pp⁻¹ b_p
//     which equals U1 = m (z̈_c + g)/(cφ cθ), τ_η = M(η) η̈_c + C(η, η̇) η̇ (IMPLEMENTATION_NOTES §2.4).
// Uses the nominal model only. The integral is advanced by forward Euler after the law is evaluated.
#include <array>
#include <limits>
#include <optional>

#include "control/hinf_gains.hpp"
#include "control/hinf_synthesis.hpp"
#include "model/actuator.hpp"
#include "model/lagrangian.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

struct InnerParams {
  HinfWeights weights;                        ///< the eq. 28 weights (used when `general` is empty)
  std::optional<HinfGeneralWeights> general;  ///< general W'W = [[Q, S], [S', R]] and γ (eqs. 21, 25)
  /// Per-channel eq. 28 weights (`controller.inner.channel_weights`, written by `quadtrack design`); when
  /// set, `general` holds their general form, which the design is synthesised from.
  std::optional<HinfChannelWeights> channels;
  double rate_hz = 1000.0;                    ///< inner-loop rate [Hz]
};

/// The design the inner loop uses: synthesised from `general` if given (throws HinfInfeasible), else the
/// closed form for the eq. 28 weights (which also covers the paper's ω3 = 0 ablation, outside the
/// Theorem's conditions).
HinfDesign inner_design(const InnerParams& params);

/// Desired active coordinates [z φ θ ψ] and their first two derivatives.
struct ActiveReference {
  Vector4d q = Vector4d::Zero();
  Vector4d q_dot = Vector4d::Zero();
  Vector4d q_ddot = Vector4d::Zero();
};

struct InnerOutput {
  GeneralizedForce gamma_a = GeneralizedForce::Zero();  ///< [U1 τ_φ τ_θ τ_ψ]
  Vector4d q_ddot_c = Vector4d::Zero();                 ///< control acceleration of eq. 27
  Vector4d error = Vector4d::Zero();                    ///< q_a − q_a^d
  EulerTrig trig;  ///< sines and cosines of the estimate's η (the caller's W(η̂) needs no more)
};

/// Eq. 29 in its general form. `q_ddot_c` are the control accelerations of the active coordinates.
GeneralizedForce applied_forces_eq29(const PartitionedModel& pm, const VehicleState& s,
                                     const Vector4d& q_ddot_c);

/// The yaw error limit on rotors. The law drives the yaw rate towards −(K_P/K_D)·e_ψ (its sliding line,
/// hover gains of `design`), so with |e_ψ| ≤ e_max the yaw rate it asks for is at most r = (K_P/K_D)·e_max.
/// e_max is the smaller of two limits on r:
///  * braking: the vehicle can stop from r within e_max at the yaw authority's acceleration
///    α = τ_z,max(mg)/I_zz when r²/(2α) ≤ e_max, i.e. e_max ≤ 2α(K_D/K_P)²;
///  * motor lag: r·T_m ≤ kYawLagTurnRad, i.e. e_max ≤ kYawLagTurnRad·(K_D/K_P)/T_m. A torque the law
///    changes acts about T_m later (the rotors' first-order lag), so at a yaw rate r the body turns by
///    r·T_m before a braking torque takes hold — and the roll/pitch set-points, the thrust direction seen
///    from the yawing body, turn by r·T_m before the tilt torque that follows them acts: the tilt is
///    delivered that angle away from where it is asked (the feed-forward of the set-points' rates cannot
///    undo a lag the law does not model). On a small vehicle, whose yaw authority is large for its inertia
///    (the Crazyflie: α ≈ 330 rad/s², braking allows 26 rad) and whose motors are slow for it (72 ms), a
///    π rad yaw error otherwise spins it up to ~20 rad/s (1.4 rad per T_m), and from a start 3.1 rad off
///    it turned more than a full revolution past the target and, on the lemniscate, diverged (docs/ROTOR_FLIGHT.md).
/// A π rad yaw error is then flown at the rate r instead of a spin-up the rotors cannot brake or the
/// tilt cannot follow (docs/CONTROLLERS.md, "Saturation"). Infinity when neither limit applies (no yaw
/// authority at hover and no lag, or no yaw stiffness in the design).
inline constexpr double kYawLagTurnRad = 0.25;  ///< the turn per motor time constant the limit allows [rad] (14°: cos = 0.97)
double rotor_yaw_error_limit(const HinfDesign& design, const VehicleParams& nominal, const RotorAuthority& authority);

class UnderactuatedHinf {
 public:
  UnderactuatedHinf(const VehicleParams& nominal, const InnerParams& params);

  /// One inner-loop step of length dt_s [s]: evaluates the law, then advances ∫q̃_a. A channel of
  /// `saturated` ([z φ θ ψ]) set integrates conditionally (its integral may shrink, never grow).
  InnerOutput update(const VehicleState& s, const ActiveReference& r, double dt_s,
                     const std::array<bool, 4>& saturated = {});

  void reset() { error_integral_.setZero(); }
  /// Limits |q̃_a,i| as the law sees it (default: no limit). On rotors the cascade limits the yaw error
  /// so that the yaw rate the law drives towards stays within what the yaw authority can stop.
  void set_error_limit(const Vector4d& limit) { error_limit_ = limit; }
  const Vector4d& error_integral() const { return error_integral_; }
  const HinfDesign& design() const { return design_; }

 private:
  VehicleParams nominal_;
  HinfDesign design_;
  Matrix4d t1_inverse_, p1_, p2_, p3_;  ///< T1⁻¹ and S_iᵀ + T_i, fixed by the design
  Vector4d error_integral_ = Vector4d::Zero();
  Vector4d error_limit_ = Vector4d::Constant(std::numeric_limits<double>::infinity());
};

}  // namespace quadtrack
