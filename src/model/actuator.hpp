#pragma once
// The actuator stage (the allocator) between the controllers' body commands {U1, τ_B} and the rigid body.
// It belongs to the plant, so it may use the plant's true attitude η.
//
//  * wrench (the paper's mode): the paper's limits are on the generalised torques of its model, so the
//    request is expressed as τ_η = W(η)ᵀ·τ_B, U1 is clamped to [thrust_min_n, thrust_max_n] and each τ_η,i
//    to ±torque_max_nm[i], and τ_B = W(η)⁻ᵀ·τ_η is held until the next control update.
//  * rotors: allocation [U1; τ_B] = A·f to four rotor thrusts f, each within its limits, by priority
//    mixing: the thrust is clamped to what four rotors give, then the roll/pitch torque and then the yaw
//    torque are each scaled by the largest factor in [0, 1] that keeps every rotor inside its limits (yaw
//    is given up first, as in autopilot mixers: losing roll/pitch authority to a yaw demand flips the
//    vehicle). Then a first-order motor lag f' = (f_cmd − f)/T_m (on ω in the speed model), integrated with
//    the rigid body.
//
// The rotor table. A and the plant read only the table `rotors` (like PX4's control-allocation geometry):
// each rotor's hub position r_i in the body frame (x forward, y left, z up, from the centre of mass), its
// spin `direction` and, in the speed model, its own k_F and k_M. Every rotor thrusts along +z_B; column i
// of A is [1; (r_i × e3)_x; (r_i × e3)_y; direction_i·c_i] with c_i = k_M,i/k_F,i (drag_to_thrust_m in the
// thrust-level model). Spin convention (RotorPy's `rotor_directions`): direction +1 means the rotor's drag
// torque on the body is along +z_B, that is the rotor spins clockwise seen from above (about −z_B);
// −1 counter-clockwise. The shorthand `layout` expands to a table at the arm length l:
//    plus: rotors 1..4 at l on +x, +y, −x, −y;   x: at 45°, 135°, 225°, 315° (1 front-left, numbered
//    counter-clockwise seen from above); both with directions −1, +1, −1, +1.
// `layout: table` flies `rotors` as written; the presets taken from RotorPy carry their sources' tables.
#include <array>
#include <optional>
#include <utility>

#include <Eigen/Dense>

#include "math/rotations.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

enum class ActuatorMode { wrench, rotors };
enum class RotorLayout { plus, x, table };

/// One row of the rotor table, as a scenario writes it.
struct RotorSpec {
  Vector3d position_m = Vector3d::Zero();  ///< hub in the body frame (x forward, y left, z up) [m]
  int direction = 1;                       ///< +1: drag torque on the body along +z_B (spins clockwise seen from above)
  double thrust_coefficient = 0.0;         ///< k_F,i [N/(rad/s)²]; 0 = the actuator's (speed model only)
  double moment_coefficient = 0.0;         ///< k_M,i [N·m/(rad/s)²]; 0 = the actuator's (speed model only)
  bool operator==(const RotorSpec&) const = default;
};

/// A rotor with every coefficient resolved: what the mixer and the plant read.
struct Rotor {
  Vector3d position_m = Vector3d::Zero();
  int direction = 1;
  double thrust_coefficient = 0.0;  ///< k_F [N/(rad/s)²]; 0 in the thrust-level model
  double moment_coefficient = 0.0;  ///< k_M [N·m/(rad/s)²]; 0 in the thrust-level model
  double drag_to_thrust_m = 0.0;    ///< c = k_M/k_F (the speed model) or the actuator's drag_to_thrust_m
  double thrust_min_n = 0.0;        ///< k_F ω²_min, or the actuator's rotor_thrust_min_n
  double thrust_max_n = 0.0;
};
using RotorTable = std::array<Rotor, 4>;

struct ActuatorParams {
  ActuatorMode mode = ActuatorMode::wrench;
  // wrench mode
  double thrust_min_n = 0.0;
  double thrust_max_n = 20.0;
  Vector3d torque_max_nm{2.0, 2.0, 2.0};
  // rotors mode
  RotorLayout layout = RotorLayout::plus;
  std::array<RotorSpec, 4> rotors{};  ///< the table, flown when layout == table
  double rotor_thrust_min_n = 0.0;
  double rotor_thrust_max_n = 5.0;
  double motor_time_constant_s = 0.02;  ///< 0 = no lag
  double drag_to_thrust_m = 0.016;      ///< yaw reaction torque per unit thrust [N·m/N]
  // The datasheet model (used when thrust_coefficient > 0): thrust k_F·ω², drag torque k_M·ω², speed in
  // [ω_min, ω_max], and the motor lag acts on ω (ω' = (ω_cmd − ω)/T_m). The thrust limits and the
  // drag-to-thrust ratio above are then derived: f = k_F ω²_min..max, c = k_M/k_F (`derive_from_speed_model`).
  double thrust_coefficient = 0.0;      ///< k_F [N/(rad/s)²]; 0 = the thrust-level model above
  double moment_coefficient = 0.0;      ///< k_M [N·m/(rad/s)²]
  double rotor_speed_min_radps = 0.0;
  double rotor_speed_max_radps = 0.0;
  bool speed_model() const { return mode == ActuatorMode::rotors && thrust_coefficient > 0.0; }
  /// Sets rotor_thrust_min_n/max_n and drag_to_thrust_m from k_F, k_M and the speed range.
  void derive_from_speed_model();
  /// The rows of the table as written: `rotors` for layout table, else the shorthand's expansion at arm l.
  std::array<RotorSpec, 4> rotor_specs(double arm_length_m) const;
  /// The table with every coefficient and limit resolved.
  RotorTable rotor_table(double arm_length_m) const;
  /// The collective thrust range [N] the mixer gives with zero torque (each rotor at its share A⁻¹e1 of
  /// it, within its own limits): for four equal rotors 4·f_min .. 4·f_max; for a table whose centre of
  /// mass is off-centre, or one weak rotor, less. Rotors mode only.
  std::pair<double, double> collective_thrust_range(double arm_length_m) const;

  void validate() const;  ///< throws std::invalid_argument with the offending value

 private:
  void validate_table() const;
};

/// What the actuator stage hands the rigid body for one control period.
struct ActuatorCommand {
  double thrust_n = 0.0;                       ///< wrench mode: applied U1 [N]
  Vector3d torque_body_nm = Vector3d::Zero();  ///< wrench mode: applied τ_B [N·m]
  Vector4d rotor_thrust_cmd_n = Vector4d::Zero();  ///< rotors mode: clipped rotor commands [N]
  bool saturated = false;                      ///< any limit was active
  // Which part of the request was given up (the allocation feedback a controller's anti-windup uses):
  bool thrust_limited = false;      ///< U1 clamped to its range
  bool roll_pitch_limited = false;  ///< the roll/pitch torque was scaled down (rotors) or τ_φ/τ_θ clamped (wrench)
  bool yaw_limited = false;         ///< the yaw torque was scaled down (rotors) or τ_ψ clamped (wrench)
};

/// What four rotors can give, for a controller that limits its requests to it (rotors mode).
struct RotorAuthority {
  double rotor_thrust_min_n = 0.0;
  double rotor_thrust_max_n = 0.0;
  double drag_to_thrust_m = 0.0;  ///< c: yaw reaction torque per unit rotor thrust
  double thrust_min_n() const { return 4.0 * rotor_thrust_min_n; }
  double thrust_max_n() const { return 4.0 * rotor_thrust_max_n; }
  /// The largest |τ_B,z| the mixer gives at collective thrust U1 with no roll/pitch torque:
  /// c·min(U1 − 4 f_min, 4 f_max − U1) (two diagonal rotors up, two down, each within its limits), ≥ 0.
  double yaw_torque_max_nm(double thrust_n) const;
  /// The rotor table's A⁻¹ (f = A⁻¹ [U1; τ_B]) and the rotors' own limits, for the roll/pitch-before-thrust
  /// limit below; a zero matrix (the default, and rotor_authority without an arm length) disables it.
  Eigen::Matrix4d allocation_inverse = Eigen::Matrix4d::Zero();
  Vector4d rotor_max_n = Vector4d::Zero();
  /// The largest collective [N] at which the roll/pitch torque `torque_xy_nm` [N·m] (body x, y) is mixed
  /// whole: min over rotors of (f_max,i − (A⁻¹)_i,xy τ_xy) / (A⁻¹)_i,0, never below the middle of the
  /// collective range (where the roll/pitch authority is largest, so cutting further buys no torque) and at
  /// most thrust_max_n(); thrust_max_n() when the table is not known.
  double collective_for_torque_n(const Eigen::Vector2d& torque_xy_nm) const;
  /// T_m of the rotors' first-order lag [s] (0: none), for the yaw error limit of the H∞ structures
  /// (rotor_yaw_error_limit): a yaw rate r turns the body by r·T_m before a change of torque acts.
  double motor_time_constant_s = 0.0;
};

/// The rotors' authority in rotors mode; empty in wrench mode (the paper's actuator, whose controllers
/// ask as the paper does).
std::optional<RotorAuthority> rotor_authority(const ActuatorParams& params);
/// The same with the rotor table at arm length `arm_length_m` [m] resolved into allocation_inverse and
/// rotor_max_n (for RotorAuthority::collective_for_torque_n).
std::optional<RotorAuthority> rotor_authority(const ActuatorParams& params, double arm_length_m);

class Actuator {
 public:
  Actuator(const ActuatorParams& params, double arm_length_m);

  /// Body command [U1; τ_B] at the plant's attitude η → what is applied. Non-finite entries are replaced
  /// by the hover-neutral value 0 torque / thrust_min and flagged as saturated.
  ActuatorCommand command(const BodyCommand& body_cmd, const Vector3d& euler_rad) const;
  /// The same with the plant's W(η) and W(η)⁻¹ already computed (only wrench mode uses them; the
  /// simulator has both from the step's sines and cosines of η).
  ActuatorCommand command_given_w(const BodyCommand& body_cmd, const Matrix3d& euler_rate_to_body_rate,
                                  const Matrix3d& body_rate_to_euler_rate) const;

  /// The rotors, in the table's order and spin convention (rotors mode).
  const RotorTable& rotors() const { return rotors_; }
  /// [U1; τ_B] produced by rotor thrusts f (rotors mode).
  Vector4d wrench_from_rotors(const Vector4d& rotor_thrust_n) const { return allocation_ * rotor_thrust_n; }

  const ActuatorParams& params() const { return params_; }
  const Eigen::Matrix4d& allocation() const { return allocation_; }
  /// What the priority mixer uses (rotors mode; the firmware core's mixer is exported from these).
  const Eigen::Matrix4d& allocation_inverse() const { return allocation_inverse_; }
  const Vector4d& rotor_thrust_min() const { return thrust_min_n_; }
  const Vector4d& rotor_thrust_max() const { return thrust_max_n_; }
  std::pair<double, double> collective_range() const { return collective_; }

 private:
  ActuatorParams params_;
  RotorTable rotors_;
  Vector4d thrust_min_n_, thrust_max_n_;  ///< each rotor's limits
  /// The limits widened by qt_core::mixer_slack: an excess within them is rounding, not saturation
  Vector4d rounding_min_n_, rounding_max_n_;
  std::pair<double, double> collective_{0.0, 0.0};  ///< the zero-torque collective range (rotors mode)
  Eigen::Matrix4d allocation_;          ///< [U1; τ_B] = A f
  Eigen::Matrix4d allocation_inverse_;  ///< f = A⁻¹ [U1; τ_B]
};

}  // namespace quadtrack
