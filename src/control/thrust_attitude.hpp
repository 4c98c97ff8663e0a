#pragma once
// Shared pieces of the field's standard controllers (cascade_pid, geometric_se3): the measured body
// frame, the desired attitude from a thrust vector and a yaw, and the SO(3) error maps.
#include <Eigen/Dense>

#include "math/rotations.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

using Eigen::Matrix3d;
using Eigen::Vector3d;

/// What the body-frame laws start from: R_IB, W(η) and the body rate ω = W η̇ of a measured state.
struct BodyFrame {
  Matrix3d R, W;
  Vector3d omega;
  explicit BodyFrame(const VehicleState& s) {
    const EulerTrig trig(s.euler_rad);
    R = rotation_body_to_inertial(trig);
    W = euler_rate_to_body_rate(trig);
    omega = W * s.euler_rate_radps;
  }
};

/// R_d = [b1 b2 b3] with b3 = F/‖F‖, b2 = b3 × b1c/‖b3 × b1c‖, b1 = b2 × b3, b1c = [cos ψ, sin ψ, 0]
/// (Lee, Leok & McClamroch 2010, with z up). Requires F not parallel to b1c.
Matrix3d attitude_from_thrust(const Vector3d& force, double yaw_rad);

/// vee: the inverse of skew(), for a skew-symmetric matrix.
inline Vector3d vee(const Matrix3d& s) { return Vector3d(s(2, 1), s(0, 2), s(1, 0)); }

/// Lee's attitude error e_R = ½ vee(R_dᵀ R − Rᵀ R_d).
inline Vector3d so3_error(const Matrix3d& R, const Matrix3d& R_d) {
  return 0.5 * vee(R_d.transpose() * R - R.transpose() * R_d);
}

/// Tilt-limited thrust vector: if the angle of F from +z exceeds `max_tilt`, the horizontal part is scaled
/// down so the tilt equals it (the vertical part is kept, at least `min_vertical`). Returns true if limited.
bool limit_tilt(Vector3d& force, double max_tilt_rad, double min_vertical);

}  // namespace quadtrack
