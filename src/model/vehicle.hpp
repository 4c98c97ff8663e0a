#pragma once
// Nominal vehicle parameters (the controllers' model) and the signal types shared by every layer.
#include <cmath>

#include <Eigen/Dense>

namespace quadtrack {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

/// Nominal parameters, paper Table 1. J is diagonal in the nominal model (section 2.1).
struct VehicleParams {
  double mass_kg = 0.74;
  double arm_length_m = 0.21;
  double gravity_mps2 = 9.81;
  Vector3d inertia_kgm2{0.004, 0.004, 0.0084};  ///< [Ixx, Iyy, Izz]

  /// Throws std::invalid_argument naming the offending value.
  void validate() const;
};

/// What the controllers observe: full state, as the paper assumes ("all states are accessible").
struct VehicleState {
  Vector3d position_m = Vector3d::Zero();         ///< ξ, inertial frame
  Vector3d velocity_mps = Vector3d::Zero();       ///< ξ̇, inertial frame
  Vector3d euler_rad = Vector3d::Zero();          ///< η = [φ θ ψ]
  Vector3d euler_rate_radps = Vector3d::Zero();   ///< η̇
};

/// Generalised forces of the active coordinates, Γ_a = [U1 τ_φ τ_θ τ_ψ] (eq. 10):
/// U1 [N] along body z, τ_η [N·m] generalised torques conjugate to η (τ_η = Wᵀ·τ_B).
using GeneralizedForce = Vector4d;

/// What a controller asks of the vehicle, in the body frame: collective thrust U1 [N] along body z and
/// body torques τ_B [N·m]. A distinct type from GeneralizedForce, so the two cannot be mixed up.
struct BodyCommand {
  double thrust_n = 0.0;
  Vector3d torque_nm = Vector3d::Zero();
  bool allFinite() const { return std::isfinite(thrust_n) && torque_nm.allFinite(); }
};

}  // namespace quadtrack
