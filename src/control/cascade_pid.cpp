#include "control/cascade_pid.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "control/cascade.hpp"
#include "control/thrust_attitude.hpp"
#include "math/rotations.hpp"

namespace quadtrack {

void CascadePidParams::validate() const {
  std::ostringstream os;
  if (!std::isfinite(bandwidth_radps) || bandwidth_radps <= 0) os << "bandwidth_radps = " << bandwidth_radps << ": expected > 0";
  else if (!(max_tilt_rad > 0 && max_tilt_rad < 1.5707963267948966)) os << "max_tilt_rad = " << max_tilt_rad << ": expected in (0, pi/2)";
  else if (!std::isfinite(actuator_lag_s) || actuator_lag_s < 0) os << "actuator_lag_s = " << actuator_lag_s << ": expected >= 0";
  else if (!std::isfinite(derivative_filter_ratio) || derivative_filter_ratio <= 0)
    os << "derivative_filter_ratio = " << derivative_filter_ratio << ": expected > 0";
  else return;
  throw std::invalid_argument(os.str());
}

PidGains triple_pole_pid(double w, double lag, double n) {
  PidGains g;
  if (3.0 * lag * w >= 1.0) {
    g.kd = 3.0 * lag * w - 1.0;
    g.kp = 3.0 * lag * w * w;
    g.ki = lag * w * w * w;
    g.filter_s = g.kd > 0 ? 1.0 / (n * w) : 0.0;
  } else {
    g.kp = w;
    g.ki = w * w / 3.0;
  }
  return g;
}

std::vector<std::complex<double>> pid_loop_poles(const PidGains& g, double lag) {
  std::vector<double> c{g.filter_s * lag, g.filter_s + lag, 1 + g.kd + g.kp * g.filter_s, g.kp + g.ki * g.filter_s, g.ki};
  while (c.size() > 1 && c.front() == 0.0) c.erase(c.begin());
  const int n = static_cast<int>(c.size()) - 1;
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) companion(0, i) = -c[i + 1] / c[0];
  for (int i = 1; i < n; ++i) companion(i, i - 1) = 1.0;
  const Eigen::EigenSolver<Eigen::MatrixXd> roots(companion, false);
  std::vector<std::complex<double>> p(roots.eigenvalues().data(), roots.eigenvalues().data() + n);
  std::sort(p.begin(), p.end(), [](auto a, auto b) { return a.real() < b.real(); });
  return p;
}

CascadePidGains cascade_pid_gains(const CascadePidParams& p) {
  CascadePidGains g;
  const double w = p.bandwidth_radps;
  g.rate_bandwidth_radps = std::min(w, kCascadeRateFraction * p.rate_hz);
  if (p.actuator_lag_s > 0) g.rate_bandwidth_radps = std::min(g.rate_bandwidth_radps, kCascadeLagFraction / p.actuator_lag_s);
  const double wr = g.rate_bandwidth_radps;
  g.attitude = std::min({w / 4.0, wr / 4.0, kCascadeRateFraction * p.attitude_rate_hz});
  // The velocity PID is designed against the attitude loop's lag 1/K_att, so it may sit at K_att when the
  // rule caps the inner loops; uncapped it keeps the request's ω_r/8.
  g.velocity_bandwidth_radps = std::min({w / 8.0, g.attitude, kCascadeRateFraction * p.position_rate_hz});
  const double wv = g.velocity_bandwidth_radps;
  g.position = wv / 4.0;
  g.rate_lag_s = p.actuator_lag_s + 0.5 / p.rate_hz;
  g.velocity_xy_lag_s = 1.0 / g.attitude + 0.5 / p.position_rate_hz;
  g.velocity_z_lag_s = 0.5 / p.position_rate_hz;
  const double n = p.derivative_filter_ratio;
  g.rate = triple_pole_pid(wr, g.rate_lag_s, n);
  g.velocity_xy = triple_pole_pid(wv, g.velocity_xy_lag_s, n);
  g.velocity_z = triple_pole_pid(wv, g.velocity_z_lag_s, n);
  return g;
}

namespace {
// Per-sample coefficient of the exact discretisation of a first-order low-pass (1 when there is none).
double lowpass_alpha(double tau_s, double h_s) { return tau_s > 0 ? -std::expm1(-h_s / tau_s) : 1.0; }
}  // namespace

CascadePid::CascadePid(const VehicleParams& nominal, const CascadePidParams& params)
    : nominal_(nominal), p_(params),
      pos_every_(whole_ratio(1.0 / params.position_rate_hz, 1.0 / params.rate_hz, "controller.cascade.position_rate_hz")),
      att_every_(whole_ratio(1.0 / params.attitude_rate_hz, 1.0 / params.rate_hz, "controller.cascade.attitude_rate_hz")),
      position_schedule_(1.0 / params.position_rate_hz), attitude_schedule_(1.0 / params.attitude_rate_hz) {
  params.validate();
  g_ = cascade_pid_gains(params);
  J_ = nominal.inertia_kgm2.asDiagonal();
  kp_vel_ << g_.velocity_xy.kp, g_.velocity_xy.kp, g_.velocity_z.kp;
  ki_vel_ << g_.velocity_xy.ki, g_.velocity_xy.ki, g_.velocity_z.ki;
  kd_vel_ << g_.velocity_xy.kd, g_.velocity_xy.kd, g_.velocity_z.kd;
  vel_integral_cap_ = params.velocity_integral_limit_mps2 * ki_vel_.cwiseInverse();
  rate_integral_cap_ = params.rate_integral_limit_radps2 / g_.rate.ki;
  // One filter for the acceleration estimate (the z axis has no D term, so its filter does not matter).
  vel_alpha_ = lowpass_alpha(g_.velocity_xy.filter_s, pos_every_ / params.rate_hz);
  rate_alpha_ = lowpass_alpha(g_.rate.filter_s, 1.0 / params.rate_hz);
}

void CascadePid::reset(const VehicleState& s, double) {
  const BodyFrame body(s);
  position_schedule_.reset();
  attitude_schedule_.reset();
  vel_integral_.setZero();
  rate_integral_.setZero();
  last_velocity_ = s.velocity_mps;
  accel_est_.setZero();
  last_omega_ = body.omega;
  omega_dot_est_.setZero();
  force_ = Vector3d(0, 0, nominal_.mass_kg * nominal_.gravity_mps2);
  R_d_ = body.R;
  rate_sp_.setZero();
  limited_ = false;
  hold_.reset(force_.z());
  last_allocation_ = AllocationFeedback{};
}

Matrix3d CascadePid::yaw_limited_target(const Matrix3d& R) const {
  const TiltYawSplit split = split_tilt_yaw(R, R_d_);
  const double alpha = yaw_braking_acceleration(*yaw_authority_, force_.dot(R.col(2)), J_(2, 2), yaw_braking_fraction_);
  const double r_max = yaw_braking_rate_limit(split.yaw_rad, alpha);
  // The law's yaw rate at a pure yaw error ψ is 2 K_att sin(|ψ|/2); beyond r_max the error is cut to where it is r_max.
  const double k2 = 2.0 * g_.attitude;
  if (k2 * std::sin(0.5 * std::abs(split.yaw_rad)) <= r_max) return R_d_;
  const double limited = 2.0 * std::asin(std::min(1.0, r_max / k2));
  return split.R_tilt * rotation_about_z(std::copysign(limited, split.yaw_rad));
}

ControlOutput CascadePid::update(const VehicleState& s, const Setpoint& r, const SetpointPreview*, double t) {
  if (!is_finite(s) || !is_finite(r) || !std::isfinite(t)) return hold_.rejected();
  const double dt = 1.0 / p_.rate_hz;
  const BodyFrame body(s);
  const Matrix3d& R = body.R;
  const Vector3d& omega = body.omega;
  ControlOutput out;
  // What an update changes, kept so that a rejected (non-finite) result leaves the controller as it was.
  const PeriodicSchedule position_before = position_schedule_, attitude_before = attitude_schedule_;
  const Vector3d vel_i = vel_integral_, rate_i = rate_integral_, last_v = last_velocity_, acc = accel_est_;
  const Vector3d last_w = last_omega_, w_dot = omega_dot_est_, force = force_, rate_sp = rate_sp_;
  const Matrix3d R_d = R_d_;
  const bool limited = limited_;

  if (position_schedule_.due(t)) {
    const TimedLoop timed(loop_timer_, 0);
    position_schedule_.served(t);
    out.outer_updated = true;
    const double h = dt * pos_every_;
    accel_est_ += vel_alpha_ * ((s.velocity_mps - last_velocity_) / h - accel_est_);
    last_velocity_ = s.velocity_mps;
    const Vector3d v_sp = r.velocity_mps + g_.position * (r.position_m - s.position_m);
    const Vector3d e_v = v_sp - s.velocity_mps;
    if (!limited_) {
      const bool xy_sat = last_allocation_.roll_pitch_limited, z_sat = last_allocation_.thrust_limited;
      for (int i = 0; i < 3; ++i)
        vel_integral_[i] = integrate_conditionally(vel_integral_[i], e_v[i], h, i < 2 ? xy_sat : z_sat);
      vel_integral_ = vel_integral_.cwiseMax(-vel_integral_cap_).cwiseMin(vel_integral_cap_);
    }
    const Vector3d a_sp = r.acceleration_mps2 + kp_vel_.cwiseProduct(e_v) + ki_vel_.cwiseProduct(vel_integral_) +
                          kd_vel_.cwiseProduct(r.acceleration_mps2 - accel_est_);
    force_ = nominal_.mass_kg * (a_sp + Vector3d(0, 0, nominal_.gravity_mps2));
    limited_ = limit_tilt(force_, p_.max_tilt_rad, 0.1 * nominal_.mass_kg * nominal_.gravity_mps2);
    R_d_ = attitude_from_thrust(force_, r.yaw_rad);
  }
  if (attitude_schedule_.due(t)) {
    const TimedLoop timed(loop_timer_, 1);
    attitude_schedule_.served(t);
    const Eigen::Quaterniond q(R), qd(yaw_authority_ ? yaw_limited_target(R) : R_d_);
    const Eigen::Quaterniond qe = q.conjugate() * qd;
    const double sgn = qe.w() >= 0 ? 1.0 : -1.0;
    rate_sp_ = 2.0 * g_.attitude * sgn * qe.vec() + R.transpose() * Vector3d(0, 0, r.yaw_rate_radps);
  }
  const TimedLoop timed(loop_timer_, 2);  // the rate loop: to the end of the update
  omega_dot_est_ += rate_alpha_ * ((omega - last_omega_) / dt - omega_dot_est_);
  last_omega_ = omega;
  const Vector3d e_w = rate_sp_ - omega;
  for (int i = 0; i < 3; ++i)
    rate_integral_[i] = integrate_conditionally(rate_integral_[i], e_w[i], dt,
                                                i < 2 ? last_allocation_.roll_pitch_limited : last_allocation_.yaw_limited);
  rate_integral_ = rate_integral_.cwiseMax(-rate_integral_cap_).cwiseMin(rate_integral_cap_);
  const Vector3d tau_b = J_ * (g_.rate.kp * e_w + g_.rate.ki * rate_integral_ - g_.rate.kd * omega_dot_est_) +
                         omega.cross(J_ * omega);

  out.command.thrust_n = std::max(0.0, force_.dot(R.col(2)));
  // Roll/pitch before thrust (the plant's mixer serves the collective first): U1 is cut to where τ_xy fits.
  if (yaw_authority_) out.command.thrust_n = std::min(out.command.thrust_n, yaw_authority_->collective_for_torque_n(tau_b.head<2>()));
  out.command.torque_nm = tau_b;
  out.generalized << out.command.thrust_n, body.W.transpose() * tau_b;  // τ_η = Wᵀ τ_B with the estimate's W
  out.position_ref = r.position_m;
  out.euler_ref << roll_pitch_of(R_d_), r.yaw_rad;  // the attitude setpoint as Euler angles, for logs and metrics
  out.tilt_clamped = limited_;
  if (!out.command.allFinite() || !out.generalized.allFinite()) {  // held and flagged, the state undone
    position_schedule_ = position_before, attitude_schedule_ = attitude_before;
    vel_integral_ = vel_i, rate_integral_ = rate_i, last_velocity_ = last_v, accel_est_ = acc;
    last_omega_ = last_w, omega_dot_est_ = w_dot, force_ = force, rate_sp_ = rate_sp, R_d_ = R_d, limited_ = limited;
    return hold_.rejected();
  }
  return hold_.pass(out);
}

}  // namespace quadtrack
