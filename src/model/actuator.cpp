#include "model/actuator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "math/number_text.hpp"
#include "math/rotations.hpp"
#include "qt_core/mixer.hpp"

namespace quadtrack {

namespace {
/// [U1; τ_B] = A f for a rotor table: column i is [1; (r_i × e3)_x; (r_i × e3)_y; direction_i c_i].
Eigen::Matrix4d allocation_of(const RotorTable& t) {
  Eigen::Matrix4d a;
  for (int i = 0; i < 4; ++i) {
    const Vector3d m = t[i].position_m.cross(Vector3d::UnitZ());  // per unit thrust along body z
    a.col(i) << 1.0, m.x(), m.y(), t[i].direction * t[i].drag_to_thrust_m;
  }
  return a;
}

[[noreturn]] void bad(const char* key, double v, const char* expected) {
  std::ostringstream os;
  os << "plant.actuator." << key << " = " << exact_number(v) << ": expected " << expected;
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
    if (layout == RotorLayout::table) validate_table();
  }
}

void ActuatorParams::validate_table() const {
  auto bad_row = [](int i, const char* key, const std::string& value, const char* expected) {
    std::ostringstream os;
    os << "plant.actuator.rotors[" << i << "]." << key << " = " << value << ": expected " << expected;
    throw std::invalid_argument(os.str());
  };
  for (int i = 0; i < 4; ++i) {
    const RotorSpec& r = rotors[i];
    if (!r.position_m.allFinite()) bad_row(i, "position_m", "(not finite)", "finite coordinates [m]");
    if (r.direction != 1 && r.direction != -1)
      bad_row(i, "direction", std::to_string(r.direction), "+1 (drag torque along +z_B: spins clockwise seen from above) or -1");
    for (const auto& [key, v] : {std::pair{"thrust_coefficient_n_s2", r.thrust_coefficient},
                                 std::pair{"moment_coefficient_nm_s2", r.moment_coefficient}}) {
      const std::string value = exact_number(v);
      if (!std::isfinite(v) || v < 0) bad_row(i, key, value, "a finite number > 0");
      if (v > 0 && thrust_coefficient <= 0)
        bad_row(i, key, value, "no value without plant.actuator.thrust_coefficient_n_s2 (the speed model's k_F)");
    }
  }
  // Thrust, roll, pitch and yaw must be independent, or the mixer has no inverse to work with.
  const Eigen::Matrix4d a = allocation_of(rotor_table(1.0));
  const Vector4d sv = Eigen::JacobiSVD<Eigen::Matrix4d>(a).singularValues();
  if (!(sv[3] > 1e-9 * sv[0])) {
    std::ostringstream os;
    os << "plant.actuator.rotors: the four rotors cannot give thrust, roll, pitch and yaw torque independently "
          "(the allocation matrix's singular values "
       << sv[0] << " .. " << sv[3] << "): expected rotors around the centre of mass, two of each spin direction "
          "on each diagonal";
    throw std::invalid_argument(os.str());
  }
  // Hover with no torque needs every rotor to push: the centre of mass inside the rotors' polygon.
  const Vector4d share = a.inverse().col(0);
  for (int i = 0; i < 4; ++i)
    if (!(share[i] > 1e-9)) {
      std::ostringstream os;
      os << "plant.actuator.rotors[" << i << "].position_m: at zero torque this rotor's share of the thrust is "
         << share[i] << ": expected > 0 for every rotor (the centre of mass inside the rotors' polygon)";
      throw std::invalid_argument(os.str());
    }
}

std::pair<double, double> ActuatorParams::collective_thrust_range(double l) const {
  const RotorTable t = rotor_table(l);
  const Vector4d share = allocation_of(t).inverse().col(0);
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i)
    if (share[i] > 0) {
      lo = std::max(lo, t[i].thrust_min_n / share[i]);
      hi = std::min(hi, t[i].thrust_max_n / share[i]);
    }
  return {lo, hi};
}

std::array<RotorSpec, 4> ActuatorParams::rotor_specs(double l) const {
  if (layout == RotorLayout::table) return rotors;
  std::array<RotorSpec, 4> out;
  const double base = layout == RotorLayout::plus ? 0.0 : std::numbers::pi / 4.0;
  const std::array<int, 4> spin{-1, 1, -1, 1};
  for (int i = 0; i < 4; ++i) {
    const double a = base + i * std::numbers::pi / 2.0;
    out[i].position_m = Vector3d(l * std::cos(a), l * std::sin(a), 0.0);
    out[i].direction = spin[i];
  }
  return out;
}

RotorTable ActuatorParams::rotor_table(double l) const {
  const std::array<RotorSpec, 4> specs = rotor_specs(l);
  RotorTable out;
  for (int i = 0; i < 4; ++i) {
    Rotor& r = out[i];
    r.position_m = specs[i].position_m;
    r.direction = specs[i].direction;
    if (speed_model()) {
      r.thrust_coefficient = specs[i].thrust_coefficient > 0 ? specs[i].thrust_coefficient : thrust_coefficient;
      r.moment_coefficient = specs[i].moment_coefficient > 0 ? specs[i].moment_coefficient : moment_coefficient;
      r.drag_to_thrust_m = r.moment_coefficient / r.thrust_coefficient;
      r.thrust_min_n = r.thrust_coefficient * rotor_speed_min_radps * rotor_speed_min_radps;
      r.thrust_max_n = r.thrust_coefficient * rotor_speed_max_radps * rotor_speed_max_radps;
    } else {
      r.drag_to_thrust_m = drag_to_thrust_m;
      r.thrust_min_n = rotor_thrust_min_n;
      r.thrust_max_n = rotor_thrust_max_n;
    }
  }
  return out;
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
  // The collective range the mixer gives with zero torque, as four equal rotors would (for four equal
  // rotors around the centre of mass, their own limits), and the smallest yaw reaction per thrust. The
  // table's shares do not depend on its scale, so any arm length gives the same range for a shorthand.
  const auto [lo, hi] = p.collective_thrust_range(1.0);
  RotorAuthority a{lo / 4.0, hi / 4.0, std::numeric_limits<double>::infinity()};
  for (const Rotor& r : p.rotor_table(1.0)) a.drag_to_thrust_m = std::min(a.drag_to_thrust_m, r.drag_to_thrust_m);
  a.motor_time_constant_s = p.motor_time_constant_s;
  return a;
}

double RotorAuthority::collective_for_torque_n(const Eigen::Vector2d& torque_xy_nm) const {
  double u = thrust_max_n();
  if (allocation_inverse.isZero()) return u;
  for (int i = 0; i < 4; ++i) {
    const double share = allocation_inverse(i, 0);  // rotor i's thrust per newton of collective
    if (share > 0) u = std::min(u, (rotor_max_n[i] - allocation_inverse.block<1, 2>(i, 1).dot(torque_xy_nm)) / share);
  }
  return std::max(u, 0.5 * (thrust_min_n() + thrust_max_n()));
}

std::optional<RotorAuthority> rotor_authority(const ActuatorParams& p, double arm_length_m) {
  auto a = rotor_authority(p);
  if (!a) return a;
  const RotorTable t = p.rotor_table(arm_length_m);
  a->allocation_inverse = allocation_of(t).inverse();
  for (int i = 0; i < 4; ++i) a->rotor_max_n[i] = t[i].thrust_max_n;
  return a;
}

Actuator::Actuator(const ActuatorParams& params, double arm_length_m)
    : params_(params), rotors_(params.rotor_table(arm_length_m)), allocation_(allocation_of(rotors_)),
      allocation_inverse_(allocation_.inverse()) {
  for (int i = 0; i < 4; ++i) {
    thrust_min_n_[i] = rotors_[i].thrust_min_n;
    thrust_max_n_[i] = rotors_[i].thrust_max_n;
    const double slack = qt_core::mixer_slack(thrust_min_n_[i], thrust_max_n_[i]);
    rounding_min_n_[i] = thrust_min_n_[i] - slack;
    rounding_max_n_[i] = thrust_max_n_[i] + slack;
  }
  if (params.mode == ActuatorMode::rotors) collective_ = params.collective_thrust_range(arm_length_m);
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
  const Vector4d& lo = thrust_min_n_;
  const Vector4d& hi = thrust_max_n_;
  // The collective range where the zero-torque distribution keeps every rotor inside its limits.
  const auto [u_lo, u_hi] = collective_;
  const double thrust = std::clamp(body[0], u_lo, std::max(u_lo, u_hi));
  const Vector4d base = allocation_inverse_.col(0) * thrust;
  // A rotor past its limit by less than qt_core::mixer_slack (1e-6 of its range from 0; rounding_min/max_n_)
  // is rounding (the clamp below takes it), not saturation: at the collective's cap every rotor sits at its limit, and a torque of 1e-16 N·m
  // would otherwise scale to zero and raise roll_pitch_limited on the last bit of a sum.
  auto largest_scale = [&](const Vector4d& from, const Vector4d& dir) {
    double s = 1.0;
    for (int i = 0; i < 4; ++i) {
      if (dir[i] > 0 && from[i] + dir[i] > rounding_max_n_[i]) s = std::min(s, std::max(0.0, (hi[i] - from[i]) / dir[i]));
      if (dir[i] < 0 && from[i] + dir[i] < rounding_min_n_[i]) s = std::min(s, std::max(0.0, (lo[i] - from[i]) / dir[i]));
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
  for (int i = 0; i < 4; ++i) out.rotor_thrust_cmd_n[i] = std::clamp(f[i], lo[i], hi[i]);  // rounding only
  const Vector4d applied = allocation_ * out.rotor_thrust_cmd_n;
  out.thrust_n = applied[0];
  out.torque_body_nm = applied.tail<3>();
  return out;
}

}  // namespace quadtrack
