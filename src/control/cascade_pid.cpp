#include "control/cascade_pid.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "control/cascade.hpp"
#include "control/thrust_attitude.hpp"
#include "math/rotations.hpp"

namespace quadtrack {

void CascadePidParams::validate() const {
  std::ostringstream os;
  if (!std::isfinite(bandwidth_radps) || bandwidth_radps <= 0) os << "bandwidth_radps = " << bandwidth_radps << ": expected > 0";
  else if (!(max_tilt_rad > 0 && max_tilt_rad < 1.5707963267948966)) os << "max_tilt_rad = " << max_tilt_rad << ": expected in (0, pi/2)";
  else return;
  throw std::invalid_argument(os.str());
}

CascadePid::CascadePid(const VehicleParams& nominal, const CascadePidParams& params, const Reference& reference)
    : nominal_(nominal), p_(params), reference_(reference),
      pos_every_(whole_ratio(1.0 / params.position_rate_hz, 1.0 / params.rate_hz, "controller.cascade.position_rate_hz")),
      att_every_(whole_ratio(1.0 / params.attitude_rate_hz, 1.0 / params.rate_hz, "controller.cascade.attitude_rate_hz")) {
  params.validate();
  const double wr = params.bandwidth_radps;
  kp_rate_ = wr;
  ki_rate_ = wr * wr / 8.0;
  kp_att_ = wr / 4.0;
  kp_vel_ = wr / 16.0;
  ki_vel_ = kp_vel_ * kp_vel_ / 4.0;
  kp_pos_ = wr / 64.0;
}

void CascadePid::reset(const VehicleState& s, double) {
  step_ = 0;
  vel_integral_.setZero();
  rate_integral_.setZero();
  force_ = Vector3d(0, 0, nominal_.mass_kg * nominal_.gravity_mps2);
  R_d_ = rotation_body_to_inertial(s.euler_rad);
  rate_sp_.setZero();
  limited_ = false;
  hold_.reset(force_.z());
}

ControlOutput CascadePid::update(const VehicleState& s, double t) {
  if (!is_finite(s) || !std::isfinite(t)) return hold_.rejected();
  const double dt = 1.0 / p_.rate_hz;
  const ReferenceSample r = reference_.sample(t);
  const EulerTrig trig(s.euler_rad);
  const Matrix3d R = rotation_body_to_inertial(trig);
  const Matrix3d W = euler_rate_to_body_rate(trig);
  const Vector3d omega = W * s.euler_rate_radps;
  const Matrix3d J = nominal_.inertia_kgm2.asDiagonal();

  if (step_ % pos_every_ == 0) {
    const double h = dt * pos_every_;
    const Vector3d v_sp = r.position[1] + kp_pos_ * (r.position[0] - s.position_m);
    const Vector3d e_v = v_sp - s.velocity_mps;
    if (!limited_) {
      vel_integral_ += h * e_v;
      vel_integral_ = vel_integral_.cwiseMax(-p_.velocity_integral_limit_mps2 / ki_vel_)
                          .cwiseMin(p_.velocity_integral_limit_mps2 / ki_vel_);
    }
    const Vector3d a_sp = r.position[2] + kp_vel_ * e_v + ki_vel_ * vel_integral_;
    force_ = nominal_.mass_kg * (a_sp + Vector3d(0, 0, nominal_.gravity_mps2));
    limited_ = limit_tilt(force_, p_.max_tilt_rad, 0.1 * nominal_.mass_kg * nominal_.gravity_mps2);
    R_d_ = attitude_from_thrust(force_, r.yaw[0]);
  }
  if (step_ % att_every_ == 0) {
    const Eigen::Quaterniond q(R), qd(R_d_);
    const Eigen::Quaterniond qe = q.conjugate() * qd;
    const double sgn = qe.w() >= 0 ? 1.0 : -1.0;
    rate_sp_ = 2.0 * kp_att_ * sgn * qe.vec() + R.transpose() * Vector3d(0, 0, r.yaw[1]);
  }
  ++step_;
  const Vector3d e_w = rate_sp_ - omega;
  rate_integral_ += dt * e_w;
  rate_integral_ = rate_integral_.cwiseMax(-p_.rate_integral_limit_radps2 / ki_rate_)
                       .cwiseMin(p_.rate_integral_limit_radps2 / ki_rate_);
  const Vector3d tau_b = J * (kp_rate_ * e_w + ki_rate_ * rate_integral_) + omega.cross(J * omega);

  ControlOutput out;
  out.command[0] = std::max(0.0, force_.dot(R.col(2)));
  out.command.tail<3>() = W.transpose() * tau_b;
  out.position_ref = r.position[0];
  // The attitude setpoint as Euler angles (ZYX) for logging and metrics.
  const Matrix3d& Rd = R_d_;
  out.euler_ref << std::atan2(Rd(2, 1), Rd(2, 2)), -std::asin(std::clamp(Rd(2, 0), -1.0, 1.0)), r.yaw[0];
  out.tilt_clamped = limited_;
  return hold_.pass(out);  // a non-finite result (e.g. overflow on absurd input) is held and flagged
}

}  // namespace quadtrack
