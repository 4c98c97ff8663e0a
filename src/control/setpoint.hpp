#pragma once
// What a controller is asked to track: the setpoint at one instant (position with its derivatives up to
// snap, yaw with its rate and acceleration) and, for controllers that predict (the MPCs), a preview of
// the setpoints over their horizon. Controllers never sample a trajectory themselves: the simulator's
// sampler (sim/sampler.hpp) — or the user's own planner — hands them these.
#include <array>

#include "model/vehicle.hpp"

namespace quadtrack {

struct Setpoint {
  Vector3d position_m = Vector3d::Zero();         ///< ξ_d, inertial [m]
  Vector3d velocity_mps = Vector3d::Zero();       ///< ξ̇_d [m/s]
  Vector3d acceleration_mps2 = Vector3d::Zero();  ///< ξ̈_d [m/s²]
  Vector3d jerk_mps3 = Vector3d::Zero();          ///< ξ⃛_d [m/s³]
  Vector3d snap_mps4 = Vector3d::Zero();          ///< ξ⁗_d [m/s⁴]
  double yaw_rad = 0.0;                           ///< ψ_d [rad]
  double yaw_rate_radps = 0.0;                    ///< ψ̇_d [rad/s]
  double yaw_acceleration_radps2 = 0.0;           ///< ψ̈_d [rad/s²]

  /// The setpoint τ seconds later by its Taylor series to snap (what a controller that predicts uses
  /// when it is given no preview).
  Setpoint extrapolated(double tau_s) const {
    Setpoint s = *this;
    const double t2 = tau_s * tau_s / 2.0, t3 = t2 * tau_s / 3.0, t4 = t3 * tau_s / 4.0;
    s.position_m = position_m + tau_s * velocity_mps + t2 * acceleration_mps2 + t3 * jerk_mps3 + t4 * snap_mps4;
    s.velocity_mps = velocity_mps + tau_s * acceleration_mps2 + t2 * jerk_mps3 + t3 * snap_mps4;
    s.acceleration_mps2 = acceleration_mps2 + tau_s * jerk_mps3 + t2 * snap_mps4;
    s.jerk_mps3 = jerk_mps3 + tau_s * snap_mps4;
    s.yaw_rad = yaw_rad + tau_s * yaw_rate_radps + t2 * yaw_acceleration_radps2;
    s.yaw_rate_radps = yaw_rate_radps + tau_s * yaw_acceleration_radps2;
    return s;
  }
};

/// How many future setpoints a controller wants with its next update, and how far apart.
struct PreviewRequest {
  int count = 0;      ///< 0: none wanted at this time
  double dt_s = 0.0;  ///< spacing [s]
};

/// Setpoints at t + k·dt_s, k = 0 … count − 1. Fixed capacity (the MPC horizon N2 ≤ 200), so the loop
/// that fills it does not allocate.
struct SetpointPreview {
  static constexpr int kCapacity = 201;
  double dt_s = 0.0;
  int count = 0;
  std::array<Setpoint, kCapacity> at;
};

}  // namespace quadtrack
