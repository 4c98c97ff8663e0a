#pragma once
// Rotations and Euler-angle kinematics of the paper (section 2.2).
//
// Convention (see docs/conventions.md): inertial frame I and body frame B both z-up, right-handed.
// η = [φ θ ψ]ᵀ (roll, pitch, yaw) [rad]; R_IB = Rz(ψ)·Ry(θ)·Rx(φ) maps body vectors to inertial (eq. 1).
// Body rates ω_B = W(η)·η̇ with W = [[1, 0, −sθ], [0, cφ, sφcθ], [0, −sφ, cφcθ]]; W⁻¹ is eq. 3.
// W is singular at θ = ±π/2 (the Euler singularity); callers must stay away from it.
#include <Eigen/Dense>

namespace quadtrack {

using Eigen::Matrix3d;
using Eigen::Vector3d;

/// The sines and cosines of η, computed once and shared by the functions below (the hot loop evaluates
/// R, W, W⁻¹, M and C at the same η).
struct EulerTrig {
  double cf = 1, sf = 0, ct = 1, st = 0, cp = 1, sp = 0;  ///< default: η = 0
  EulerTrig() = default;
  explicit EulerTrig(const Vector3d& euler_rad);
};

/// R_IB of eq. 1 (body → inertial), from η = [φ θ ψ] [rad].
Matrix3d rotation_body_to_inertial(const Vector3d& euler_rad);

/// W(η): ω_B = W·η̇.
Matrix3d euler_rate_to_body_rate(const Vector3d& euler_rad);

/// W(η)⁻¹ of eq. 3: η̇ = W⁻¹·ω_B. Undefined at cos θ = 0.
Matrix3d body_rate_to_euler_rate(const Vector3d& euler_rad);

/// Ẇ = dW/dt along η̇.
Matrix3d euler_rate_to_body_rate_dot(const Vector3d& euler_rad, const Vector3d& euler_rate_radps);

Matrix3d rotation_body_to_inertial(const EulerTrig& t);
Matrix3d euler_rate_to_body_rate(const EulerTrig& t);
Matrix3d body_rate_to_euler_rate(const EulerTrig& t);
/// Third column of R_IB: the thrust direction in the inertial frame.
Vector3d thrust_direction(const EulerTrig& t);

/// Roll and pitch [φ θ] of R = Rz(ψ)·Ry(θ)·Rx(φ) (eq. 1), the inverse of rotation_body_to_inertial for
/// |θ| < π/2; entries of R slightly outside [−1, 1] from rounding are clamped.
Eigen::Vector2d roll_pitch_of(const Matrix3d& R);

/// The unit quaternion of R_IB(η) (ZYX: q = q_z(ψ)·q_y(θ)·q_x(φ)).
Eigen::Quaterniond quaternion_from_euler(const Vector3d& euler_rad);
/// ZYX Euler angles of a rotation body→inertial: φ, ψ in (−π, π], θ in [−π/2, π/2].
Vector3d euler_from_rotation(const Matrix3d& R);

/// [v]× such that skew(a)·b = a × b.
Matrix3d skew(const Vector3d& v);

/// Wraps an angle to (−π, π].
double wrap_angle(double angle_rad);

}  // namespace quadtrack
