#pragma once
// The yaw limit of the field baselines on rotors (cascade_pid, geometric_se3). Yaw torque on a quadrotor
// is rotor drag, a few per cent of its roll/pitch torque, while both baselines size their attitude gains
// by the roll/pitch bandwidth: from a large yaw error they ask for a yaw rate the rotors can neither
// reach nor brake, the yaw channel stays saturated, and — worse — the attitude error of the whole
// rotation (quaternion or SO(3)) puts its tilt part about axes that are right only if the body turns in
// yaw as fast as asked: with the yaw ~π off, a tilt about y is asked about x. The vehicle tilts the
// wrong way and falls (docs/ROTOR_FLIGHT.md). So, as PX4's attitude controller does (its reduced
// attitude: the thrust axis first, the yaw about it after, with less weight), the desired attitude is
// split into the tilt and the yaw about the thrust axis,
//   R_d = R_tilt · R_z(ψ_e),  R_tilt = the current R turned by the shortest rotation taking R e3 to R_d e3,
// and the yaw error ψ_e the law sees is limited so that the yaw rate it asks for is one the rotors can
// stop within the yaw error that is left:
//   r(ψ_e') ≤ r_max = √(2 α |ψ_e|),   α = kYawBrakingFraction · τ_z,max(U1) / I_zz,
// (r² = 2 α d: a yaw rate r brakes to rest at the angular deceleration α over the angle d), with r(ψ) the
// law's own yaw rate at a pure yaw error ψ, τ_z,max(U1) the yaw torque the mixer gives at the commanded
// collective U1 with no roll/pitch torque (RotorAuthority::yaw_torque_max_nm) and I_zz the controller's
// nominal inertia. The law then flies R_tilt · R_z(ψ_e'). Where the limit does not bind R_d is used as it
// is, so a small yaw error (r(ψ) ≈ k ψ below √(2 α ψ), i.e. ψ < 2α/k²) is flown with unchanged gains; in
// wrench mode (no RotorAuthority) there is no limit.
#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "math/rotations.hpp"
#include "model/actuator.hpp"

namespace quadtrack {

/// The share of the rotors' yaw acceleration the limit plans with: the rest is kept for what the
/// controller does not know, the roll/pitch torque that shares the rotors' headroom and a plant heavier
/// or with more inertia than its nominal model (the rotor scenarios' +40 % inertia alone leaves 1/1.4 of
/// the nominal acceleration).
inline constexpr double kYawBrakingFraction = 0.5;

/// α [rad/s²]: `fraction` of the yaw acceleration the rotors give at collective thrust `thrust_n` [N]
/// about the nominal `inertia_zz_kgm2` [kg·m²]; 0 when there is no yaw authority at that thrust.
inline double yaw_braking_acceleration(const RotorAuthority& authority, double thrust_n, double inertia_zz_kgm2,
                                       double fraction = kYawBrakingFraction) {
  return fraction * authority.yaw_torque_max_nm(thrust_n) / inertia_zz_kgm2;
}

/// r_max = √(2 α |e_ψ|) [rad/s] for a yaw error `yaw_error_rad` in [−π, π] and α ≥ 0 [rad/s²]; 0 at α = 0
/// (no authority: the law is asked for no yaw rate it could not stop).
inline double yaw_braking_rate_limit(double yaw_error_rad, double alpha_radps2) {
  return std::sqrt(2.0 * std::max(0.0, alpha_radps2) * std::abs(yaw_error_rad));
}

/// R_d = R_tilt · R_z(yaw_rad): R_tilt is R turned (in the inertial frame) by the shortest rotation that
/// takes its thrust axis R e3 onto R_d e3, yaw_rad ∈ [−π, π] the rotation about that axis left to R_d.
struct TiltYawSplit {
  Matrix3d R_tilt;
  double yaw_rad = 0.0;
};
inline TiltYawSplit split_tilt_yaw(const Matrix3d& R, const Matrix3d& R_d) {
  TiltYawSplit s;
  // For opposite thrust axes the shortest rotation is any half turn about a horizontal axis; Eigen picks one.
  s.R_tilt = Eigen::Quaterniond::FromTwoVectors(R.col(2), R_d.col(2)).toRotationMatrix() * R;
  const Matrix3d yaw = s.R_tilt.transpose() * R_d;  // a rotation about e3 (both share the thrust axis)
  s.yaw_rad = std::atan2(yaw(1, 0), yaw(0, 0));
  return s;
}

/// R_z(ψ) [3×3].
inline Matrix3d rotation_about_z(double yaw_rad) {
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace quadtrack
