#pragma once
// Eq. 34 inverted along a trajectory (controller.outer.attitude_update: inner; docs/CONTROLLERS.md,
// "Fast yaw"). The paper's cascade inverts eq. 34 once per MPC step, with the yaw measured then, and the
// reconstruction prefilters the resulting φ_d, θ_d. Both are body-frame angles: while the vehicle yaws at
// ψ̇, holding them for Δt and delaying them by the prefilter's 2/ω turns the thrust direction they stand
// for by ψ̇·(Δt/2 + 2/ω) away from the MPC's (0.785 rad at ψ̇ = 3.14 rad/s with the paper's Δt = 0.1 s and
// ω = 10 rad/s). `inner` instead prefilters the MPC's inertial thrust directions u = (u_x, u_y) and inverts
// eq. 34 at every inner step with the present yaw:
//   w = Rz(−ψ)·u = (cφ sθ, −sφ),   φ_d = asin(−w_y),   θ_d = asin(w_x / cφ_d),
// with the angles' rates and accelerations from the chain rule (S = [[0, −1], [1, 0]]):
//   ẇ = Rz(−ψ)(u̇ − ψ̇ S u),   ẅ = Rz(−ψ)(ü − ψ̈ S u − 2ψ̇ S u̇ − ψ̇² u),
//   φ̇ = −ẇ_y / cφ,   φ̈ = (−ẅ_y + φ̇² sφ) / cφ,
//   θ̇ = (ẇ_x + sφ sθ φ̇) / (cφ cθ),
//   θ̈ = (ẅ_x + cφ sθ (φ̇² + θ̇²) + 2 sφ cθ φ̇ θ̇ + sφ sθ φ̈) / (cφ cθ).
#include <Eigen/Dense>

#include "control/setpoint.hpp"
#include "control/virtual_vehicle.hpp"

namespace quadtrack {

/// [φ_d θ_d] with their first two time derivatives [rad, rad/s, rad/s²].
struct AttitudeTrajectory {
  Eigen::Vector2d angle = Eigen::Vector2d::Zero();
  Eigen::Vector2d rate = Eigen::Vector2d::Zero();
  Eigen::Vector2d acceleration = Eigen::Vector2d::Zero();
  bool clamped = false;  ///< u was scaled into the tilt disk ‖u‖ ≤ sin(max_tilt) (its derivatives with it)
};

/// The feedforward thrust directions of eq. 35, u_d = m·ä_xy / U1d = ä_xy / (g + ä_z), at a setpoint, with
/// their first two time derivatives from its jerk j and snap σ (D = g + ä_z):
///   u̇_d = j_xy/D − ä_xy j_z/D²,   ü_d = σ_xy/D − (2 j_xy j_z + ä_xy σ_z)/D² + 2 ä_xy j_z²/D³.
/// (controller.outer.attitude_update: inner_feedforward.) D ≤ 0 (free fall or below) gives non-finite values.
/// With ReferenceThrust::tilted, D is instead n = ‖ä + g e_z‖ (virtual_vehicle.hpp), with ṅ = (ä + g e_z)·j / n
/// and n̈ = (‖j‖² + (ä + g e_z)·σ) / n − ṅ²/n:
///   u_d = ä_xy/n,  u̇_d = j_xy/n − ä_xy ṅ/n²,  ü_d = σ_xy/n − 2 j_xy ṅ/n² − ä_xy n̈/n² + 2 ä_xy ṅ²/n³.
struct DirectionTrajectory {
  Eigen::Vector2d u = Eigen::Vector2d::Zero(), u_dot = Eigen::Vector2d::Zero(), u_ddot = Eigen::Vector2d::Zero();
};
DirectionTrajectory reference_directions(const Setpoint& r, double gravity_mps2,
                                         ReferenceThrust thrust = ReferenceThrust::hover);

/// Eq. 34 inverted for the thrust directions u(t) [−] with u̇ [1/s], ü [1/s²] and the yaw ψ [rad], ψ̇ [rad/s],
/// ψ̈ [rad/s²], as in the header. A u beyond the tilt disk is scaled onto it (radially: its derivatives are
/// scaled by the same factor, the tangential motion kept). Finite for every finite input with
/// max_tilt_rad in (0, π/2).
AttitudeTrajectory attitude_trajectory_from_directions(const Eigen::Vector2d& u, const Eigen::Vector2d& u_dot,
                                                       const Eigen::Vector2d& u_ddot, double yaw_rad,
                                                       double yaw_rate_radps, double yaw_acceleration_radps2,
                                                       double max_tilt_rad);

}  // namespace quadtrack
