#include "control/geometric_se3.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "control/thrust_attitude.hpp"
#include "math/rotations.hpp"

namespace quadtrack {

void GeometricSe3Params::validate() const {
  std::ostringstream os;
  if (!(attitude_bandwidth_radps > 0) || !std::isfinite(attitude_bandwidth_radps))
    os << "attitude_bandwidth_radps = " << attitude_bandwidth_radps << ": expected > 0";
  else if (!(position_bandwidth_radps > 0) || !std::isfinite(position_bandwidth_radps))
    os << "position_bandwidth_radps = " << position_bandwidth_radps << ": expected > 0";
  else if (!(integral_limit_n >= 0)) os << "integral_limit_n = " << integral_limit_n << ": expected >= 0";
  else if (!std::isfinite(actuator_lag_s) || actuator_lag_s < 0) os << "actuator_lag_s = " << actuator_lag_s << ": expected >= 0";
  else return;
  throw std::invalid_argument(os.str());
}

GeometricSe3Gains geometric_se3_gains(const VehicleParams& nominal, const GeometricSe3Params& p) {
  double wa = std::min(p.attitude_bandwidth_radps, kSe3RateFraction * p.rate_hz);
  if (p.actuator_lag_s > 0) wa = std::min(wa, kSe3LagFraction / p.actuator_lag_s);
  const double m = nominal.mass_kg, wp = std::min(p.position_bandwidth_radps, wa / kSe3PositionRatio);
  GeometricSe3Gains g{m * wp * wp, 2.0 * m * wp, p.integral ? m * wp * wp * wp / 4.0 : 0.0, wa * wa, 2.0 * wa};
  g.attitude_bandwidth_radps = wa;
  g.position_bandwidth_radps = wp;
  return g;
}

GeometricSe3::GeometricSe3(const VehicleParams& nominal, const GeometricSe3Params& params)
    : nominal_(nominal), p_(params), J_(nominal.inertia_kgm2.asDiagonal()) {
  params.validate();
  const GeometricSe3Gains g = geometric_se3_gains(nominal, params);
  kx_ = g.kx;
  kv_ = g.kv;
  ki_ = g.ki;
  kR_ = g.kR;
  kW_ = g.kW;
}

void GeometricSe3::reset(const VehicleState&, double) {
  integral_.setZero();
  hold_.reset(nominal_.mass_kg * nominal_.gravity_mps2);
  last_allocation_ = AllocationFeedback{};
}

ControlOutput GeometricSe3::update(const VehicleState& s, const Setpoint& given, const SetpointPreview*, double t) {
  if (!is_finite(s) || !is_finite(given) || !std::isfinite(t)) return hold_.rejected();
  const Setpoint r = drag_ ? drag_->compensated(given) : given;  // controller.geometric_se3.drag_feedforward
  const double dt = 1.0 / p_.rate_hz, m = nominal_.mass_kg;
  const Vector3d g_e3(0, 0, nominal_.gravity_mps2);
  const BodyFrame body(s);
  const Matrix3d& R = body.R;
  const Vector3d& omega = body.omega;

  const Vector3d integral_before = integral_;  // a rejected (non-finite) result leaves it as it was
  const Vector3d e_x = s.position_m - r.position_m, e_v = s.velocity_mps - r.velocity_mps;
  const Vector3d F = -kx_ * e_x - kv_ * e_v - ki_ * integral_ + m * (g_e3 + r.acceleration_mps2);
  if (ki_ > 0) {
    const bool sat = last_allocation_.thrust_limited || last_allocation_.roll_pitch_limited;
    for (int i = 0; i < 3; ++i) integral_[i] = integrate_conditionally(integral_[i], e_x[i], dt, sat);
    const double lim = p_.integral_limit_n / ki_;
    integral_ = integral_.cwiseMax(-lim).cwiseMin(lim);
  }
  const Matrix3d Rd = attitude_from_thrust(F, r.yaw_rad);

  // Feed-forward Ω_d, Ω̇_d: R_d along F(t ± ε) ≈ F ± ε Ḟ + ½ ε² F̈ with Ḟ = m ξ⃛_d, F̈ = m ξ⁗_d.
  const double eps = 1e-3;
  auto Rd_at = [&](double e) {
    const Vector3d Fe = F + e * m * r.jerk_mps3 + 0.5 * e * e * m * r.snap_mps4;
    return attitude_from_thrust(Fe, r.yaw_rad + e * r.yaw_rate_radps + 0.5 * e * e * r.yaw_acceleration_radps2);
  };
  const Matrix3d Rp = Rd_at(eps), Rm = Rd_at(-eps);
  const Vector3d Wd = vee(Rd.transpose() * (Rp - Rm) / (2 * eps));
  const Vector3d Wp = vee(Rp.transpose() * (Rd_at(2 * eps) - Rd) / (2 * eps));
  const Vector3d Wm = vee(Rm.transpose() * (Rd - Rd_at(-2 * eps)) / (2 * eps));
  const Vector3d Wd_dot = (Wp - Wm) / (2 * eps);

  const double thrust_n = std::max(0.0, F.dot(R.col(2)));
  Matrix3d Rd_law = Rd;  // R_d as the attitude law sees it
  if (yaw_authority_ && kR_ > 0) {  // its yaw within what the rotors can brake (control/yaw_braking.hpp)
    const TiltYawSplit split = split_tilt_yaw(R, Rd);
    const double alpha = yaw_braking_acceleration(*yaw_authority_, thrust_n, J_(2, 2), yaw_braking_fraction_);
    const double r_max = yaw_braking_rate_limit(split.yaw_rad, alpha);
    // The P part's yaw rate at a pure yaw error ψ is (k_R/k_Ω) sin|ψ|; beyond r_max the error is cut to where it is r_max.
    if ((kR_ / kW_) * std::sin(std::abs(split.yaw_rad)) > r_max)
      Rd_law = split.R_tilt * rotation_about_z(std::copysign(std::asin(std::min(1.0, (kW_ / kR_) * r_max)), split.yaw_rad));
  }
  const Vector3d e_R = so3_error(R, Rd_law);
  const Matrix3d RtRd = R.transpose() * Rd;  // the feed-forward Ω_d, Ω̇_d belong to R_d itself
  const Vector3d e_W = omega - RtRd * Wd;
  const Vector3d tau_b = J_ * (-kR_ * e_R - kW_ * e_W) + omega.cross(J_ * omega) -
                         J_ * (skew(omega) * RtRd * Wd - RtRd * Wd_dot);

  ControlOutput out;
  out.outer_updated = true;  // one loop: the position law runs at every update
  // Roll/pitch before thrust (the plant's mixer serves the collective first): U1 is cut to where τ_xy fits.
  out.command.thrust_n = yaw_authority_ ? std::min(thrust_n, yaw_authority_->collective_for_torque_n(tau_b.head<2>())) : thrust_n;
  out.command.torque_nm = tau_b;
  out.generalized << out.command.thrust_n, body.W.transpose() * tau_b;  // τ_η = Wᵀ τ_B with the estimate's W
  out.position_ref = r.position_m;
  out.euler_ref << roll_pitch_of(Rd), r.yaw_rad;
  if (!out.command.allFinite() || !out.generalized.allFinite()) {  // held and flagged, the integral undone
    integral_ = integral_before;
    return hold_.rejected();
  }
  return hold_.pass(out);
}

}  // namespace quadtrack
