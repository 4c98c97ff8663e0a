#pragma once
// The flight stacks' side of a PIL flight through a hook (`quadtrack pil --hook crazyflie|px4`): what the
// stack would hand its controller hook, made from the plant's state and the reference, and what the hook's
// output does to the vehicle. Written from the stacks' documented conventions, independently of the hooks'
// own conversions (firmware/hooks/common/qt_hook_frames.*): no function of the hooks or of the core's
// kinematics is called here, so that a convention error on either side makes the flight fail rather than
// cancel out.
//
// Frames: the simulator's inertial frame is x north, y west, z up (the core's, z up), its body frame x
// forward, y left, z up (FLU), attitude as ZYX Euler angles R = Rz(ψ)·Ry(θ)·Rx(φ).
//   Crazyflie: state_t attitude in degrees with the pitch negated (the legacy CF2 frame), position and
//     velocity SI in the same z-up frame, gyro in deg/s about FLU axes; ForceTorque out: thrustSi [N] and
//     body torques [N m]; Force out: per-motor normalised forces, M1..M4 = rotors 2, 3, 4, 1 of the
//     crazyflie2 preset's table.
//   PX4: vehicle_local_position and trajectory_setpoint in NED, vehicle_attitude the quaternion (w first)
//     of the FRD body to NED, vehicle_angular_velocity in FRD [rad/s]; vehicle_thrust_setpoint FRD
//     normalised (z negative upwards), vehicle_torque_setpoint FRD normalised by the largest torques.
#include <Eigen/Dense>

#include "crazyflie/qt_crazyflie.h"
#include "model/vehicle.hpp"
#include "px4/qt_px4.h"
#include "control/setpoint.hpp"

namespace quadtrack::stacks {

/// R_WB of ZYX Euler angles [φ θ ψ], composed from the three elementary rotations.
Eigen::Matrix3d rotation_of_euler(const Eigen::Vector3d& euler_rad);
/// The body rates ω_B (FLU) [rad/s] of the Euler angles and their rates: the sum of each angle's rate about
/// its own axis, carried into the body frame by the rotations after it.
Eigen::Vector3d body_rates_of(const Eigen::Vector3d& euler_rad, const Eigen::Vector3d& euler_rate_radps);

/// What a stack's setpoint carries to its hook (the Crazyflie's setpoint_t, PX4's trajectory_setpoint):
/// position, velocity and acceleration, yaw and its rate; no jerk, snap or yaw acceleration (zero here)
/// and no preview. A controller given it without a preview extrapolates it, and so holds the present
/// acceleration over the MPC's horizon and for the feedforward lead, as the hooks do
/// (qt_hook_hold_acceleration): the reference information of a flight through a hook.
Setpoint carried_setpoint(const Setpoint& reference);

struct CrazyflieInputs {
  qt_cf_state_t state{};
  qt_cf_sensors_t sensors{};
  qt_cf_setpoint_t setpoint{};
};
/// What the Crazyflie's stabilizer hands controllerOutOfTree: the estimate and gyro in its units, a
/// position setpoint (modeAbs on x, y, z and yaw) with velocity and acceleration.
CrazyflieInputs crazyflie_inputs(const VehicleState& estimate, const Setpoint& reference);

struct Px4Inputs {
  qt_px4_local_position position{};
  qt_px4_attitude attitude{};
  qt_px4_angular_velocity rate{};
  qt_px4_trajectory_setpoint setpoint{};
};
/// PX4's messages of the estimate and reference; `timestamp_sample_us` goes into vehicle_angular_velocity.
Px4Inputs px4_inputs(const VehicleState& estimate, const Setpoint& reference, std::uint64_t timestamp_sample_us);

/// The rotor table the exported vehicle's mixer has: f = A⁻¹ [U1; τ_B], each rotor in [min, max] [N].
struct RotorTable {
  Eigen::Matrix4d allocation = Eigen::Matrix4d::Identity();  ///< A: [U1; τ_B] = A f
  Eigen::Vector4d rotor_min_n = Eigen::Vector4d::Zero(), rotor_max_n = Eigen::Vector4d::Zero();
};
/// The largest collective thrust [N] and the largest torque about each body axis [N m] rotors within
/// their ranges give: each row of A maximised over the box (what PX4's normalised 1 means for this vehicle).
Eigen::Vector4d rotor_authority(const RotorTable& table);

/// ForceTorque: thrustSi and the torques through the firmware's power distribution as it is documented
/// (docs/EMBEDDED.md): each motor's force f = A⁻¹ [U1; τ_B], all four shifted down by the largest excess
/// over the rotor's maximum, then each clipped at 0; the vehicle gets A f. Without a rotor table (all
/// maxima 0), thrustSi and the torques as they are.
BodyCommand crazyflie_force_torque(const qt_cf_control_t& control, const RotorTable& table);
/// Force: each motor's normalised force times its rotor's maximum, M1..M4 = rotors 2, 3, 4, 1, then A f.
BodyCommand crazyflie_forces(const qt_cf_control_t& control, const RotorTable& table);
/// PX4: U1 = −z·T_max along FRD z; τ_B = D (xyz ∘ τ_max), D = diag(1, −1, −1) from FRD to FLU.
BodyCommand px4_wrench(const qt_px4_thrust_setpoint& thrust, const qt_px4_torque_setpoint& torque,
                       const Eigen::Vector4d& authority);

}  // namespace quadtrack::stacks
