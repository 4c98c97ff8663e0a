#include "model/actuator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "math/rotations.hpp"

namespace quadtrack {

namespace {
[[noreturn]] void bad(const char* key, double v, const char* expected) {
  std::ostringstream os;
  os << "plant.actuator." << key << " = " << v << ": expected " << expected;
  throw std::invalid_argument(os.str());
}
}  // namespace

void ActuatorParams::validate() const {
  if (mode == ActuatorMode::wrench) {
    if (!std::isfinite(thrust_min_n) || thrust_min_n < 0) bad("thrust_min_n", thrust_min_n, "a finite number >= 0");
    if (!std::isfinite(thrust_max_n) || thrust_max_n <= thrust_min_n)
      bad("thrust_max_n", thrust_max_n, "a finite number > thrust_min_n");
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(torque_max_nm[i]) || torque_max_nm[i] <= 0)
        bad("torque_max_nm", torque_max_nm[i], "finite numbers > 0");
  } else {
    if (!std::isfinite(rotor_thrust_min_n) || rotor_thrust_min_n < 0)
      bad("rotor_thrust_min_n", rotor_thrust_min_n, "a finite number >= 0");
    if (!std::isfinite(rotor_thrust_max_n) || rotor_thrust_max_n <= rotor_thrust_min_n)
      bad("rotor_thrust_max_n", rotor_thrust_max_n, "a finite number > rotor_thrust_min_n");
    if (!std::isfinite(motor_time_constant_s) || motor_time_constant_s < 0)
      bad("motor_time_constant_s", motor_time_constant_s, "a finite number >= 0");
    if (!std::isfinite(drag_to_thrust_m) || drag_to_thrust_m <= 0)
      bad("drag_to_thrust_m", drag_to_thrust_m, "a finite number > 0");
    if (!std::isfinite(thrust_coefficient) || thrust_coefficient < 0)
      bad("thrust_coefficient_n_s2", thrust_coefficient, "a finite number >= 0 (0: no speed model)");
    if (thrust_coefficient > 0) {
      if (!std::isfinite(moment_coefficient) || moment_coefficient <= 0)
        bad("moment_coefficient_nm_s2", moment_coefficient, "a finite number > 0");
      if (!std::isfinite(rotor_speed_min_radps) || rotor_speed_min_radps < 0)
        bad("rotor_speed_min_radps", rotor_speed_min_radps, "a finite speed >= 0");
      if (!std::isfinite(rotor_speed_max_radps) || rotor_speed_max_radps <= rotor_speed_min_radps)
        bad("rotor_speed_max_radps", rotor_speed_max_radps, "a finite speed > rotor_speed_min_radps");
    }
  }
}

void ActuatorParams::derive_from_speed_model() {
  rotor_thrust_min_n = thrust_coefficient * rotor_speed_min_radps * rotor_speed_min_radps;
  rotor_thrust_max_n = thrust_coefficient * rotor_speed_max_radps * rotor_speed_max_radps;
  drag_to_thrust_m = moment_coefficient / thrust_coefficient;
}

double RotorAuthority::yaw_torque_max_nm(double thrust_n) const {
  const double u = std::clamp(thrust_n, thrust_min_n(), thrust_max_n());
  return drag_to_thrust_m * std::max(0.0, std::min(u - thrust_min_n(), thrust_max_n() - u));
}

std::optional<RotorAuthority> rotor_authority(const ActuatorParams& p) {
  if (p.mode != ActuatorMode::rotors) return std::nullopt;
  return RotorAuthority{p.rotor_thrust_min_n, p.rotor_thrust_max_n, p.drag_to_thrust_m};
}

Actuator::Actuator(const ActuatorParams& params, double arm_length_m) : params_(params) {
  const double l = arm_length_m, c = params.drag_to_thrust_m;
  const double base = params.layout == RotorLayout::plus ? 0.0 : std::numbers::pi / 4.0;
  const std::array<double, 4> spin{-1.0, 1.0, -1.0, 1.0};
  for (int i = 0; i < 4; ++i) {
    const double a = base + i * std::numbers::pi / 2.0;
    const Vector3d r(l * std::cos(a), l * std::sin(a), 0.0);
    const Vector3d moment = r.cross(Vector3d::UnitZ());  // per unit thrust along body z
    allocation_(0, i) = 1.0;
    allocation_(1, i) = moment.x();
    allocation_(2, i) = moment.y();
    allocation_(3, i) = spin[i] * c;
  }
  allocation_inverse_ = allocation_.inverse();
}

ActuatorCommand Actuator::command(const BodyCommand& body_cmd, const Vector3d& euler) const {
  const EulerTrig trig(euler);
  return command_given_w(body_cmd, euler_rate_to_body_rate(trig), body_rate_to_euler_rate(trig));
}

ActuatorCommand Actuator::command_given_w(const BodyCommand& body_cmd, const Matrix3d& w, const Matrix3d& w_inverse) const {
  ActuatorCommand out;
  Vector4d body;
  body << body_cmd.thrust_n, body_cmd.torque_nm;
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(body[i])) {
      body[i] = (i == 0) ? params_.thrust_min_n : 0.0;
      out.saturated = true;
    }
  }
  if (params_.mode == ActuatorMode::wrench) {
    // The paper's limits are on τ_η = Wᵀ τ_B (IMPLEMENTATION_NOTES §1), at the plant's true attitude.
    const Vector3d requested = w.transpose() * body.tail<3>();
    out.thrust_n = std::clamp(body[0], params_.thrust_min_n, params_.thrust_max_n);
    out.thrust_limited = out.thrust_n != body[0];
    out.saturated |= out.thrust_limited;
    Vector3d tau_eta;
    for (int i = 0; i < 3; ++i) {
      tau_eta[i] = std::clamp(requested[i], -params_.torque_max_nm[i], params_.torque_max_nm[i]);
      const bool clamped = tau_eta[i] != requested[i];
      (i < 2 ? out.roll_pitch_limited : out.yaw_limited) |= clamped;
      out.saturated |= clamped;
    }
    out.torque_body_nm = w_inverse.transpose() * tau_eta;
    return out;
  }
  // Priority mixing (thrust > roll/pitch > yaw), as autopilot mixers do: each lower-priority part is
  // scaled by the largest factor in [0, 1] that keeps every rotor inside its limits.
  const double lo = params_.rotor_thrust_min_n, hi = params_.rotor_thrust_max_n;
  const double thrust = std::clamp(body[0], 4.0 * lo, 4.0 * hi);
  const Vector4d base = allocation_inverse_.col(0) * thrust;
  auto largest_scale = [&](const Vector4d& from, const Vector4d& dir) {
    double s = 1.0;
    for (int i = 0; i < 4; ++i) {
      if (dir[i] > 0 && from[i] + dir[i] > hi) s = std::min(s, std::max(0.0, (hi - from[i]) / dir[i]));
      if (dir[i] < 0 && from[i] + dir[i] < lo) s = std::min(s, std::max(0.0, (lo - from[i]) / dir[i]));
    }
    return s;
  };
  const Vector4d roll_pitch = allocation_inverse_.col(1) * body[1] + allocation_inverse_.col(2) * body[2];
  const double s_rp = largest_scale(base, roll_pitch);
  const Vector4d with_rp = base + s_rp * roll_pitch;
  const Vector4d yaw = allocation_inverse_.col(3) * body[3];
  const double s_y = largest_scale(with_rp, yaw);
  const Vector4d f = with_rp + s_y * yaw;
  out.thrust_limited = thrust != body[0];
  out.roll_pitch_limited = s_rp < 1.0;
  out.yaw_limited = s_y < 1.0;
  out.saturated |= out.thrust_limited || out.roll_pitch_limited || out.yaw_limited;
  for (int i = 0; i < 4; ++i) out.rotor_thrust_cmd_n[i] = std::clamp(f[i], lo, hi);  // rounding only
  const Vector4d applied = allocation_ * out.rotor_thrust_cmd_n;
  out.thrust_n = applied[0];
  out.torque_body_nm = applied.tail<3>();
  return out;
}

}  // namespace quadtrack
