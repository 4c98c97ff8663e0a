#pragma once
// Nominal vehicle parameters (the controllers' model) and the signal types shared by every layer.
#include <cmath>

#include <Eigen/Dense>

namespace quadtrack {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

/// The vehicle's aerodynamics, as RotorPy models them (rotorpy/vehicles/multirotor.py,
/// `compute_body_wrench`; docs/ROTOR_FLIGHT.md gives the equations and their sources). With airspeed
/// v_a = Rᵀ(ξ̇ − wind) in the body frame and rotor i's local airspeed v_i = v_a + ω_B × r_i:
///   parasitic drag  D = −|v_a| diag(c_D) v_a                 (at the centre of mass)
///   rotor drag      H_i = −ω_i diag(k_d, k_d, k_z) v_i        (at the hub: the H force and the induced inflow)
///   translational lift  T_i += k_h (v_i,x² + v_i,y²)          (along z_B)
///   flapping moment M_i = −k_flap ω_i (v_i × e3)
/// The rotor terms need the rotor speeds ω_i, so they fly only with the speed model (k_F). The paper's
/// experiments never use it (enabled = false).
struct AeroParams {
  bool enabled = false;
  Vector3d parasitic_drag{0.0, 0.0, 0.0};  ///< c_D,x/y/z [N/(m/s)²]
  double rotor_drag = 0.0;                 ///< k_d [N/((rad/s)·(m/s))]
  double induced_inflow = 0.0;             ///< k_z [N/((rad/s)·(m/s))]
  double translational_lift = 0.0;         ///< k_h [N/(m/s)²]
  double flapping_moment = 0.0;            ///< k_flap [N·m/((rad/s)·(m/s))]
  bool rotor_terms() const {
    return rotor_drag != 0 || induced_inflow != 0 || translational_lift != 0 || flapping_moment != 0;
  }
  bool operator==(const AeroParams&) const = default;
};

/// Nominal parameters, paper Table 1. J is diagonal in the nominal model (section 2.1).
struct VehicleParams {
  double mass_kg = 0.74;
  double arm_length_m = 0.21;
  double gravity_mps2 = 9.81;
  Vector3d inertia_kgm2{0.004, 0.004, 0.0084};  ///< [Ixx, Iyy, Izz]
  AeroParams aero;  ///< the plant's aerodynamics (the controllers model them only with drag_feedforward)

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
