#include "io/pil_stacks.hpp"

#include <numbers>

namespace quadtrack::stacks {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
/// NED from north-west-up, and FRD from FLU: the y and z axes reversed.
const Eigen::Matrix3d kFlip = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();

}  // namespace

Setpoint carried_setpoint(const Setpoint& r) {
  Setpoint c;
  c.position_m = r.position_m;
  c.velocity_mps = r.velocity_mps;
  c.acceleration_mps2 = r.acceleration_mps2;
  c.yaw_rad = r.yaw_rad;
  c.yaw_rate_radps = r.yaw_rate_radps;
  return c;
}

Eigen::Matrix3d rotation_of_euler(const Eigen::Vector3d& e) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  return (AngleAxisd(e.z(), Vector3d::UnitZ()) * AngleAxisd(e.y(), Vector3d::UnitY()) * AngleAxisd(e.x(), Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d body_rates_of(const Eigen::Vector3d& e, const Eigen::Vector3d& r) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  // R = Rz(ψ) Ry(θ) Rx(φ): ψ̇ turns about the inertial z, seen in the body through Ry·Rx; θ̇ about the
  // intermediate y, seen through Rx; φ̇ about body x.
  const Eigen::Matrix3d rx = AngleAxisd(e.x(), Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d ry = AngleAxisd(e.y(), Vector3d::UnitY()).toRotationMatrix();
  return Vector3d(r.x(), 0, 0) + rx.transpose() * Vector3d(0, r.y(), 0) + (ry * rx).transpose() * Vector3d(0, 0, r.z());
}

CrazyflieInputs crazyflie_inputs(const VehicleState& s, const Setpoint& r) {
  CrazyflieInputs in;
  in.state.roll_deg = static_cast<float>(s.euler_rad.x() * kDegPerRad);
  in.state.pitch_deg = static_cast<float>(-s.euler_rad.y() * kDegPerRad);  // legacy CF2 frame: pitch negated
  in.state.yaw_deg = static_cast<float>(s.euler_rad.z() * kDegPerRad);
  const Eigen::Vector3d w = body_rates_of(s.euler_rad, s.euler_rate_radps);
  for (int i = 0; i < 3; ++i) {
    in.state.position_m[i] = static_cast<float>(s.position_m[i]);
    in.state.velocity_mps[i] = static_cast<float>(s.velocity_mps[i]);
    in.sensors.gyro_dps[i] = static_cast<float>(w[i] * kDegPerRad);
    in.setpoint.position_m[i] = static_cast<float>(r.position_m[i]);
    in.setpoint.velocity_mps[i] = static_cast<float>(r.velocity_mps[i]);
    in.setpoint.acceleration_mps2[i] = static_cast<float>(r.acceleration_mps2[i]);
  }
  in.setpoint.mode_x = in.setpoint.mode_y = in.setpoint.mode_z = in.setpoint.mode_yaw = QT_CF_MODE_ABS;
  in.setpoint.yaw_deg = static_cast<float>(r.yaw_rad * kDegPerRad);
  in.setpoint.yaw_rate_dps = static_cast<float>(r.yaw_rate_radps * kDegPerRad);
  return in;
}

Px4Inputs px4_inputs(const VehicleState& s, const Setpoint& r, std::uint64_t timestamp_sample_us) {
  Px4Inputs in;
  const Eigen::Vector3d p = kFlip * s.position_m, v = kFlip * s.velocity_mps;
  in.position = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()),
                 static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
  // R_NED,FRD = D R_NWU,FLU D.
  const Eigen::Quaterniond q(Eigen::Matrix3d(kFlip * rotation_of_euler(s.euler_rad) * kFlip));
  const Eigen::Quaterniond qn = q.normalized();
  in.attitude.q[0] = static_cast<float>(qn.w()), in.attitude.q[1] = static_cast<float>(qn.x());
  in.attitude.q[2] = static_cast<float>(qn.y()), in.attitude.q[3] = static_cast<float>(qn.z());
  const Eigen::Vector3d w = kFlip * body_rates_of(s.euler_rad, s.euler_rate_radps);
  in.rate.timestamp_sample_us = timestamp_sample_us;
  for (int i = 0; i < 3; ++i) in.rate.xyz[i] = static_cast<float>(w[i]);
  const Eigen::Vector3d rp = kFlip * r.position_m, rv = kFlip * r.velocity_mps, ra = kFlip * r.acceleration_mps2;
  for (int i = 0; i < 3; ++i) {
    in.setpoint.position[i] = static_cast<float>(rp[i]);
    in.setpoint.velocity[i] = static_cast<float>(rv[i]);
    in.setpoint.acceleration[i] = static_cast<float>(ra[i]);
  }
  in.setpoint.yaw = static_cast<float>(-r.yaw_rad);  // about down
  in.setpoint.yawspeed = static_cast<float>(-r.yaw_rate_radps);
  return in;
}

Eigen::Vector4d rotor_authority(const RotorTable& t) {
  Eigen::Vector4d most = Eigen::Vector4d::Zero();
  for (int r = 0; r < 4; ++r)
    for (int j = 0; j < 4; ++j) most[r] += std::max(t.allocation(r, j) * t.rotor_min_n[j], t.allocation(r, j) * t.rotor_max_n[j]);
  return most;
}

BodyCommand crazyflie_force_torque(const qt_cf_control_t& c, const RotorTable& t) {
  BodyCommand b;
  b.thrust_n = c.thrust_n;
  b.torque_nm = Eigen::Vector3d(c.torque_nm[0], c.torque_nm[1], c.torque_nm[2]);
  if (!(t.rotor_max_n.maxCoeff() > 0)) return b;  // no rotor table: the paper's wrench mode, as it is
  // The power distribution: each motor's force from the thrust and torques, all four shifted down by the
  // largest excess over the cap, then each clipped at 0 (not a priority mixer: roll, pitch and yaw are
  // lost with the thrust).
  Eigen::Vector4d wrench;
  wrench << b.thrust_n, b.torque_nm;
  Eigen::Vector4d f = t.allocation.inverse() * wrench;
  const double excess = (f - t.rotor_max_n).maxCoeff();
  if (excess > 0) f.array() -= excess;
  f = f.cwiseMax(0.0);
  const Eigen::Vector4d w = t.allocation * f;
  b.thrust_n = w[0];
  b.torque_nm = w.tail<3>();
  return b;
}

BodyCommand crazyflie_forces(const qt_cf_control_t& c, const RotorTable& t) {
  // The rotor (table order, 0-based) each motor M1..M4 drives: rotors 2, 3, 4, 1.
  constexpr int kRotorOfMotor[4] = {1, 2, 3, 0};
  Eigen::Vector4d f;
  for (int m = 0; m < 4; ++m) f[kRotorOfMotor[m]] = static_cast<double>(c.normalized_force[m]) * t.rotor_max_n[kRotorOfMotor[m]];
  const Eigen::Vector4d w = t.allocation * f;
  BodyCommand b;
  b.thrust_n = w[0];
  b.torque_nm = w.tail<3>();
  return b;
}

BodyCommand px4_wrench(const qt_px4_thrust_setpoint& thrust, const qt_px4_torque_setpoint& torque, const Eigen::Vector4d& authority) {
  BodyCommand b;
  b.thrust_n = -static_cast<double>(thrust.xyz[2]) * authority[0];
  const Eigen::Vector3d frd(torque.xyz[0] * authority[1], torque.xyz[1] * authority[2], torque.xyz[2] * authority[3]);
  b.torque_nm = kFlip * frd;
  return b;
}

}  // namespace quadtrack::stacks
