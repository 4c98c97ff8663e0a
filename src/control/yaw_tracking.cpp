#include "control/yaw_tracking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quadtrack {

DirectionTrajectory reference_directions(const Setpoint& r, double g, ReferenceThrust thrust) {
  const Eigen::Vector2d a = r.acceleration_mps2.head<2>(), j = r.jerk_mps3.head<2>(), sn = r.snap_mps4.head<2>();
  // u = ä_xy / n with n the specific thrust's measure: its vertical part g + z̈ (hover, the paper's) or its
  // norm ‖ä + g e_z‖ (tilted); one quotient rule for both, with (ṅ, n̈) = (j_z, σ_z) at hover.
  const Eigen::Vector3d f = r.acceleration_mps2 + Eigen::Vector3d(0, 0, g);
  DirectionTrajectory out;
  if (!(f.z() > 0.0)) {  // free fall or below: no thrust direction tilted less than π/2 gives it
    out.u.setConstant(std::numeric_limits<double>::quiet_NaN());
    return out;
  }
  double n = f.z(), n_dot = r.jerk_mps3.z(), n_ddot = r.snap_mps4.z();
  if (thrust == ReferenceThrust::tilted) {
    n = f.norm();
    n_dot = f.dot(r.jerk_mps3) / n;
    n_ddot = (r.jerk_mps3.squaredNorm() + f.dot(r.snap_mps4)) / n - n_dot * n_dot / n;
  }
  out.u = a / n;
  out.u_dot = j / n - a * (n_dot / (n * n));
  out.u_ddot = sn / n - (2.0 * n_dot * j + n_ddot * a) / (n * n) + a * (2.0 * n_dot * n_dot / (n * n * n));
  return out;
}

AttitudeTrajectory attitude_trajectory_from_directions(const Eigen::Vector2d& u_in, const Eigen::Vector2d& u_dot_in,
                                                       const Eigen::Vector2d& u_ddot_in, double psi, double psi_dot,
                                                       double psi_ddot, double max_tilt) {
  AttitudeTrajectory out;
  Eigen::Vector2d u = u_in, u_dot = u_dot_in, u_ddot = u_ddot_in;
  const double limit = std::sin(max_tilt), horizontal = u.norm();
  if (horizontal > limit) {
    const double k = limit / horizontal;
    u *= k, u_dot *= k, u_ddot *= k;
    out.clamped = true;
  }
  const double c = std::cos(psi), s = std::sin(psi);
  Eigen::Matrix2d rot_minus;  // Rz(−ψ)
  rot_minus << c, s, -s, c;
  const auto S = [](const Eigen::Vector2d& v) { return Eigen::Vector2d(-v.y(), v.x()); };
  const Eigen::Vector2d w = rot_minus * u;
  const Eigen::Vector2d w_dot = rot_minus * (u_dot - psi_dot * S(u));
  const Eigen::Vector2d w_ddot = rot_minus * (u_ddot - psi_ddot * S(u) - 2.0 * psi_dot * S(u_dot) - psi_dot * psi_dot * u);
  // ‖w‖ = ‖u‖ ≤ sin(max_tilt) < 1: both asin arguments are inside (−1, 1) up to rounding, and cφ, cθ > 0.
  const double phi = std::asin(std::clamp(-w.y(), -1.0, 1.0));
  const double cf = std::cos(phi), sf = std::sin(phi);
  const double theta = std::asin(std::clamp(w.x() / cf, -1.0, 1.0));
  const double ct = std::cos(theta), st = std::sin(theta);
  const double phi_dot = -w_dot.y() / cf;
  const double phi_ddot = (-w_ddot.y() + phi_dot * phi_dot * sf) / cf;
  const double theta_dot = (w_dot.x() + sf * st * phi_dot) / (cf * ct);
  const double theta_ddot =
      (w_ddot.x() + cf * st * (phi_dot * phi_dot + theta_dot * theta_dot) + 2.0 * sf * ct * phi_dot * theta_dot +
       sf * st * phi_ddot) /
      (cf * ct);
  out.angle << phi, theta;
  out.rate << phi_dot, theta_dot;
  out.acceleration << phi_ddot, theta_ddot;
  return out;
}

}  // namespace quadtrack
