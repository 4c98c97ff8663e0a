#pragma once
#include <limits>
// The simulated vehicle, the paper's "more accurate model" (section 6): a Newton–Euler rigid body with
// its own mass and a full inertia tensor (cross terms), so that plant ≠ nominal model.
//
//   ξ̇ = v,            m_p v̇ = R(q) e3 U1 − m_p g e3 + F_d          (F_d inertial)
//   q̇ = ½ q ⊗ [0, ω_B],  J_p ω̇_B + ω_B × J_p ω_B = τ_B + M_d      (M_d body)
//   ḟ_i = (f_cmd,i − f_i)/T_m                                       (rotors mode with motor lag)
//   ω̇_i = (ω_cmd,i − ω_i)/T_m,  f_i = k_F ω_i²                      (the datasheet speed model)
//
// The attitude is a unit quaternion q (body → inertial), so the plant has no gimbal singularity of its
// own: it can tumble through θ = ±π/2. Euler angles and rates are an observation (`observe`) for the
// controllers that use them; η̇ = W(η)⁻¹ ω_B is singular there, which a controller whose law needs it
// meets as its own limit. The plant only computes derivatives; the simulator integrates them (sim/)
// and renormalises q after each step (`normalize`).
#include <Eigen/Dense>

#include "math/rotations.hpp"
#include "model/actuator.hpp"
#include "model/disturbance.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

/// Flat plant state: [ξ(3) v(3) q(4: w x y z, body → inertial) ω_B(3) m(4)], SI units; the motor states m
/// are rotor thrusts f [N], or rotor speeds ω [rad/s] in the speed model (rotor_thrust() converts).
using PlantVector = Eigen::Matrix<double, 17, 1>;

struct PlantParams {
  double mass_kg = 0.74;
  double gravity_mps2 = 9.81;
  double arm_length_m = 0.21;
  Matrix3d inertia_kgm2 = Vector3d(0.004, 0.004, 0.0084).asDiagonal();  ///< full, symmetric
  ActuatorParams actuator;
  Vector3d linear_drag_nspm = Vector3d::Zero();  ///< F_drag = D ⊙ (wind − ξ̇), inertial axes [N·s/m]
  AeroParams aero;  ///< RotorPy's aerodynamics (vehicle.aero), acting on the airspeed ξ̇ − wind
  /// validate() asks of J's principal moments I_1 ≥ I_2 ≥ I_3 that I_1 ≤ max_principal_ratio·(I_2 + I_3):
  /// 1 is a rigid body's triangle inequality. The default (no limit) is only positive definiteness, for
  /// the default J, the paper's Table 1, whose Izz = 0.0084 exceeds Ixx + Iyy = 0.008 (no rigid body has
  /// it). The scenario loader sets 1 for a rigid body's inertia, and for a source's that is not, 1 % above
  /// that source's own ratio (Scenario::plant_params).
  double max_principal_ratio = std::numeric_limits<double>::infinity();

  /// Plant from the nominal vehicle: m_p = mass_scale·m, J_p = diag(inertia_scale ∘ [Ixx Iyy Izz]) + cross
  /// terms (J_p(0,1) = J_p(1,0) = xy, etc.; the cross terms are absolute, not scaled).
  static PlantParams from_nominal(const VehicleParams& nominal, double mass_scale, const Vector3d& inertia_scale,
                                  const Vector3d& cross_xy_xz_yz_kgm2, const ActuatorParams& actuator);
  static PlantParams from_nominal(const VehicleParams& nominal, double mass_scale, double inertia_scale,
                                  const Vector3d& cross_xy_xz_yz_kgm2, const ActuatorParams& actuator) {
    return from_nominal(nominal, mass_scale, Vector3d::Constant(inertia_scale), cross_xy_xz_yz_kgm2, actuator);
  }

  void validate() const;  ///< throws std::invalid_argument (mass > 0, J symmetric positive definite, ...)
};

class QuadrotorPlant {
 public:
  explicit QuadrotorPlant(const PlantParams& params);

  /// ẋ at state x under actuator command u, disturbance d = [F_d; M_d] and wind velocity [m/s]
  /// (acting through the linear drag).
  PlantVector derivative(const PlantVector& x, const ActuatorCommand& u, const Vector6d& d,
                         const Vector3d& wind_mps = Vector3d::Zero()) const;

  /// [U1; τ_B] actually acting at state x (rotor states in rotors mode with lag).
  Vector4d applied_body_wrench(const PlantVector& x, const ActuatorCommand& u) const;

  /// The controllers' view of the state: η̇ = W⁻¹ ω_B.
  static VehicleState observe(const PlantVector& x);
  /// The same, also handing back the sines and cosines of the observed η (for W(η) without recomputing them).
  static VehicleState observe(const PlantVector& x, EulerTrig& trig);

  /// Plant state from an observed state (q from η, ω_B = W η̇); rotor states set to `rotor_thrust_n`.
  static PlantVector from_state(const VehicleState& s, const Vector4d& rotor_thrust_n);

  /// Named parts of the state.
  static Eigen::Quaterniond attitude(const PlantVector& x) {
    return Eigen::Quaterniond(x[6], x[7], x[8], x[9]).normalized();
  }
  static Vector3d body_rate(const PlantVector& x) { return x.segment<3>(10); }
  /// Rotor thrusts [N] of the motor states (k_F,i ω_i² in the speed model).
  Vector4d rotor_thrust(const PlantVector& x) const;
  /// Rotor speeds [rad/s] acting at state x under command u (the speed model only): the motor states
  /// with a motor lag, the command's without one.
  Vector4d acting_rotor_speed(const PlantVector& x, const ActuatorCommand& u) const;
  /// The aerodynamic force and moment in the body frame (AeroParams) at state x, command u and wind.
  void aero_wrench(const PlantVector& x, const ActuatorCommand& u, const Vector3d& wind_mps, Vector3d& force_body_n,
                   Vector3d& moment_body_nm) const;
  /// The rotor thrusts acting at state x under command u (rotors mode): the motor states' with a motor
  /// lag, the command's without one.
  Vector4d acting_rotor_thrust(const PlantVector& x, const ActuatorCommand& u) const {
    return params_.actuator.motor_time_constant_s > 0 ? rotor_thrust(x) : u.rotor_thrust_cmd_n;
  }
  /// Sets the motor states to those giving rotor thrusts f.
  void set_rotor_thrust(PlantVector& x, const Vector4d& f) const;
  /// Projects q back onto the unit sphere (after each integration step; RK4 keeps |q| to ~1e-12 per step).
  static void normalize(PlantVector& x) { x.segment<4>(6).normalize(); }

  const PlantParams& params() const { return params_; }
  const Actuator& actuator() const { return actuator_; }

 private:
  PlantParams params_;
  /// aero_wrench with the body → inertial rotation R of x already computed.
  void aero_wrench(const PlantVector& x, const Matrix3d& R, const ActuatorCommand& u, const Vector3d& wind_mps,
                   Vector3d& force_body_n, Vector3d& moment_body_nm) const;

  Actuator actuator_;
  Vector4d thrust_coefficient_;  ///< each rotor's k_F (speed model)
  Matrix3d inertia_inverse_;
};

}  // namespace quadtrack
