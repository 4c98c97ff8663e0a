// The flight stacks' hooks (firmware/hooks/): their conversions against independent ones, their rate
// gating, and each convention they convert shown to matter. A hook flies a rigid body here (the paper's
// model, integrated at the stabilizer's 1 kHz) as the stack would present it: with every convention
// right the hover is recovered; with one convention flipped on the stack's side (what a user who copied a
// field without its conversion would feed), the same flight fails.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstring>
#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include "control/core_params.hpp"
#include "crazyflie/qt_crazyflie.h"
#include "experiments/controllers.hpp"
#include "experiments/design.hpp"
#include "io/scenario_loader.hpp"
#include "math/rotations.hpp"
#include "px4/qt_px4.h"

namespace quadtrack {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;

/// A preset's hover scenario with the weights `design` finds for it (the paper's weights do not fly the
/// Crazyflie: test_design.cpp), and its blob.
struct Vehicle {
  Scenario s;
  std::vector<std::uint8_t> blob;
};

Vehicle vehicle(const std::string& preset, const std::string& extra = "") {
  const std::string text = "name: hook\nduration_s: 8\nvehicle: {preset: " + preset +
                           "}\ninitial_state: {position_m: [0, 0, 1]}\nreference: {type: hover, position_m: [0, 0, 1]}\n" + extra;
  Vehicle v;
  v.s = design_weights_report(load_scenario_text(text, "hook.yaml"), {}).designed;
  // The firmware core flies the paper's outer loop only (design --write recommends others for a preset).
  v.s.outer.attitude_update = AttitudeUpdate::mpc;
  v.s.outer.reference_thrust = ReferenceThrust::hover;
  v.s.outer.drag_feedforward = false;
  v.blob = core_blob(firmware_core_params(v.s));
  return v;
}

const Vehicle& crazyflie() {
  static const Vehicle v = vehicle("crazyflie2");
  return v;
}
const Vehicle& quad450() {
  static const Vehicle v = vehicle("quad450");
  return v;
}

/// The paper's rigid body (eqs. 1–7 in body rates): z up, FLU body, R_IB = Rz(ψ)Ry(θ)Rx(φ).
struct Body {
  Eigen::Vector3d p{0, 0, 1}, v = Eigen::Vector3d::Zero(), eta = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R() const { return rotation_body_to_inertial(eta); }
  /// One step of dt under collective thrust U1 [N] and body torque τ_B [N m] (semi-implicit Euler: 1 ms is
  /// far inside the attitude loop's time constants).
  void step(const Vehicle& veh, double u1, const Eigen::Vector3d& tau, double dt) {
    const double m = veh.s.vehicle.mass_kg, g = veh.s.vehicle.gravity_mps2;
    const Eigen::Vector3d J = veh.s.vehicle.inertia_kgm2;
    v += dt * (R().col(2) * u1 / m - Eigen::Vector3d(0, 0, g));
    p += dt * v;
    const Eigen::Vector3d jw = J.cwiseProduct(w);
    w += dt * (tau - w.cross(jw)).cwiseQuotient(J);
    eta += dt * euler_rates_from_body(eta, w);
  }
  static Eigen::Vector3d euler_rates_from_body(const Eigen::Vector3d& e, const Eigen::Vector3d& w) {
    return euler_rate_to_body_rate(e).inverse() * w;
  }
  bool finite() const { return p.allFinite() && v.allFinite() && eta.allFinite() && w.allFinite(); }
};

/// Recovered: within 5 cm of the hover point and 0.05 rad of level and of the commanded yaw after the
/// flight (the designed loops settle a 10 cm, 0.1 rad offset in about 3 s; a flipped convention either
/// diverges or leaves the error uncorrected, far outside these).
bool recovered(const Body& b, double yaw_ref) {
  if (!b.finite()) return false;
  const double yaw_error = std::remainder(b.eta.z() - yaw_ref, 2 * kPi);
  return (b.p - Eigen::Vector3d(0, 0, 1)).norm() < 0.05 && std::abs(b.eta.x()) < 0.05 && std::abs(b.eta.y()) < 0.05 &&
         std::abs(yaw_error) < 0.05;
}

Body perturbed() {
  Body b;
  b.p += Eigen::Vector3d(0.1, -0.1, 0.1);
  b.eta = Eigen::Vector3d(0.1, -0.1, 0.3);
  return b;
}

// ---------------------------------------------------------------------------------------------------------
// Crazyflie

/// What the stack side may get wrong, one at a time.
enum class CfFlip { none, pitch_not_negated, radians, legacy_yaw, motor_order };

/// The firmware's motors M1..M4 (front-right, back-right, back-left, front-left: its documented layout) and
/// their spins (+1: drag torque along +z_B), for the Force mode's plant side.
const double kMotorXY[4][2] = {{1, -1}, {-1, -1}, {-1, 1}, {1, 1}};
const int kMotorSpin[4] = {-1, 1, -1, 1};

bool fly_crazyflie(int output, CfFlip flip, double seconds = 6.0) {
  const Vehicle& veh = crazyflie();
  static qt_cf_hook_t hook;  // 6 KB: in .bss as on the firmware
  EXPECT_EQ(qt_cf_init(&hook, veh.blob.data(), veh.blob.size(), output), QT_CORE_OK);
  Body b = perturbed();
  const double f_max = veh.s.plant.actuator.rotor_thrust_max_n;
  const double arm = veh.s.vehicle.arm_length_m / std::sqrt(2.0);
  const double c = veh.s.plant.actuator.drag_to_thrust_m;
  qt_cf_setpoint_t sp{};
  sp.mode_x = sp.mode_y = sp.mode_z = sp.mode_yaw = QT_CF_MODE_ABS;
  sp.position_m[2] = 1.0f;
  qt_cf_control_t control{};
  const uint32_t ticks = static_cast<uint32_t>(seconds * 1000);
  for (uint32_t tick = 1; tick <= ticks && b.finite(); ++tick) {
    const double a = flip == CfFlip::radians ? 1.0 : kDeg;
    qt_cf_state_t st{};
    st.roll_deg = float(a * b.eta.x());
    st.pitch_deg = float((flip == CfFlip::pitch_not_negated ? 1 : -1) * a * b.eta.y());
    st.yaw_deg = float(a * b.eta.z());
    for (int i = 0; i < 3; ++i) st.position_m[i] = float(b.p[i]), st.velocity_mps[i] = float(b.v[i]);
    qt_cf_sensors_t sensors{};
    for (int i = 0; i < 3; ++i) sensors.gyro_dps[i] = float(a * b.w[i]);
    const int result = qt_cf_update(&hook, &control, &sp, &sensors, &st, tick);
    EXPECT_GE(result, 0) << "tick " << tick;  // a failed flight is the plant's, never the hook refusing
    if (result < 0) return false;
    double u1 = 0;
    Eigen::Vector3d tau = Eigen::Vector3d::Zero();
    if (control.mode == QT_CF_FORCE_TORQUE) {
      u1 = control.thrust_n;
      tau = Eigen::Vector3d(control.torque_nm[0], control.torque_nm[1], control.torque_nm[2]);
      if (flip == CfFlip::legacy_yaw) tau.z() = -tau.z();
    } else {
      float m[4];
      std::memcpy(m, control.normalized_force, sizeof m);
      if (flip == CfFlip::motor_order) {  // the stack's M1..M4 given the core's rotors 1..4 unreordered
        const int rotor_of_motor[4] = {1, 2, 3, 0};
        float rotor[4];
        for (int i = 0; i < 4; ++i) rotor[rotor_of_motor[i]] = control.normalized_force[i];
        std::memcpy(m, rotor, sizeof m);
      }
      for (int i = 0; i < 4; ++i) {
        const double f = m[i] * f_max;
        u1 += f;
        tau += Eigen::Vector3d(arm * kMotorXY[i][1] * f, -arm * kMotorXY[i][0] * f, kMotorSpin[i] * c * f);
      }
    }
    b.step(veh, u1, tau, 1e-3);
  }
  return recovered(b, 0.0);
}

TEST(FlightHooks, CrazyflieRecoversAHoverInBothOutputModes) {
  EXPECT_TRUE(fly_crazyflie(QT_CF_FORCE_TORQUE, CfFlip::none));
  EXPECT_TRUE(fly_crazyflie(QT_CF_FORCE, CfFlip::none));
}

TEST(FlightHooks, CrazyflieFailsWithThePitchNotNegated) {
  // The legacy CF2 frame's pitch fed as if it were the core's θ: positive feedback in pitch.
  EXPECT_FALSE(fly_crazyflie(QT_CF_FORCE_TORQUE, CfFlip::pitch_not_negated));
}

TEST(FlightHooks, CrazyflieFailsWithRadiansWhereDegreesAreExpected) {
  EXPECT_FALSE(fly_crazyflie(QT_CF_FORCE_TORQUE, CfFlip::radians));
}

TEST(FlightHooks, CrazyflieFailsWithTheLegacyModesNegatedYaw) {
  EXPECT_FALSE(fly_crazyflie(QT_CF_FORCE_TORQUE, CfFlip::legacy_yaw));
}

TEST(FlightHooks, CrazyflieFailsWithTheRotorTablesOrderForTheMotors) {
  EXPECT_FALSE(fly_crazyflie(QT_CF_FORCE, CfFlip::motor_order));
}

TEST(FlightHooks, CrazyflieForceTorqueGivesWhatItsRotorsCanAndFeedsBackWhatItGaveUp) {
  // GIVEN controlModeForceTorque from 0.2 m below and 0.7 m aside the setpoint, 0.4 rad of roll and pitch
  // and 0.5 rad of yaw off it and tumbling at 4 rad/s: the first commands are beyond the rotors (18 ticks;
  // a deeper start or a faster tumble leaves the thrust-first mixer no torque and the body is lost).
  // The firmware's power distribution clips each motor at 0 and shifts all four down at the cap, and reports
  // nothing back: the hook must give it a wrench the rotors can give and feed the core what its own mixer
  // gave up, or the integrators wind up while the power distribution clips (docs/EMBEDDED.md).
  const Vehicle& veh = crazyflie();
  static qt_cf_hook_t hook;
  ASSERT_EQ(qt_cf_init(&hook, veh.blob.data(), veh.blob.size(), QT_CF_FORCE_TORQUE), QT_CORE_OK);
  const double f_max = veh.s.plant.actuator.rotor_thrust_max_n;
  const double arm = veh.s.vehicle.arm_length_m / std::sqrt(2.0);
  const double c = veh.s.plant.actuator.drag_to_thrust_m;
  Eigen::Matrix4d a;  // [U1; τ_B] = A f in the firmware's motor layout M1..M4
  for (int i = 0; i < 4; ++i) a.col(i) << 1.0, arm * kMotorXY[i][1], -arm * kMotorXY[i][0], kMotorSpin[i] * c;
  const Eigen::Matrix4d a_inv = a.inverse();
  auto forces = [&](float u1, const float tau[3]) {
    return Eigen::Vector4d(a_inv * Eigen::Vector4d(u1, tau[0], tau[1], tau[2]));
  };
  Body b;
  b.p = Eigen::Vector3d(0.7, 0, 0.8);
  b.eta = Eigen::Vector3d(0.4, -0.4, 0.5);
  b.w = Eigen::Vector3d(4, -4, 0);
  qt_cf_setpoint_t sp{};
  sp.mode_x = sp.mode_y = sp.mode_z = sp.mode_yaw = QT_CF_MODE_ABS;
  sp.position_m[2] = 1.0f;
  qt_cf_control_t control{};
  int infeasible = 0, fed_back = 0;
  for (uint32_t tick = 1; tick <= 6000 && b.finite(); ++tick) {
    qt_cf_state_t st{};
    st.roll_deg = float(kDeg * b.eta.x()), st.pitch_deg = float(-kDeg * b.eta.y()), st.yaw_deg = float(kDeg * b.eta.z());
    for (int i = 0; i < 3; ++i) st.position_m[i] = float(b.p[i]), st.velocity_mps[i] = float(b.v[i]);
    qt_cf_sensors_t sensors{};
    for (int i = 0; i < 3; ++i) sensors.gyro_dps[i] = float(kDeg * b.w[i]);
    ASSERT_EQ(qt_cf_update(&hook, &control, &sp, &sensors, &st, tick), QT_CF_UPDATED);
    // THEN every output is inside the rotors' range (float32 rounding of the core's mixer: 1e-4 of f_max) ...
    const Eigen::Vector4d f = forces(control.thrust_n, control.torque_nm);
    EXPECT_GE(f.minCoeff(), -1e-4 * f_max) << "tick " << tick;
    EXPECT_LE(f.maxCoeff(), f_max * (1 + 1e-4)) << "tick " << tick;
    // ... and each core command the rotors could not give (beyond their range by 1e-3 of f_max, well above
    // that rounding) is reported to the core before its next update.
    const Eigen::Vector4d raw = forces(hook.command.thrust_n, hook.command.torque_body_nm);
    if (raw.minCoeff() < -1e-3 * f_max || raw.maxCoeff() > f_max * (1 + 1e-3)) {
      ++infeasible;
      if (hook.allocation != 0) ++fed_back;
      EXPECT_NE(hook.allocation, 0u) << "tick " << tick << ": the core's command was beyond the rotors and nothing was fed back";
    }
    Eigen::Vector4d w = a * f.cwiseMax(0.0).cwiseMin(f_max);  // the firmware's rotors as the stack drives them
    b.step(veh, w[0], w.tail<3>(), 1e-3);
  }
  EXPECT_GT(infeasible, 10) << "the flight never saturated the rotors: the test cannot see the feedback";
  EXPECT_EQ(fed_back, infeasible);
  EXPECT_TRUE(recovered(b, 0.0));
}

TEST(FlightHooks, CrazyflieMotorOrderPutsARollTorqueOnTheLeftMotors) {
  // A positive roll torque raises the left (+y) side: M3 (back-left) and M4 (front-left) above M1, M2.
  const float rotor[4] = {0.12f, 0.10f, 0.10f, 0.12f};  // the table's rotors 1 (front-left) and 4 (back-left) up
  const float max[4] = {0.2f, 0.2f, 0.2f, 0.2f};
  float m[4];
  qt_cf_motor_forces(rotor, max, m);
  EXPECT_FLOAT_EQ(m[0], 0.5f);  // M1 = rotor 2, front-right
  EXPECT_FLOAT_EQ(m[1], 0.5f);  // M2 = rotor 3, back-right
  EXPECT_FLOAT_EQ(m[2], 0.6f);  // M3 = rotor 4, back-left
  EXPECT_FLOAT_EQ(m[3], 0.6f);  // M4 = rotor 1, front-left
  // Beyond the range: clamped to [0, 1].
  const float over[4] = {0.3f, -0.1f, 0.0f, 0.2f};
  qt_cf_motor_forces(over, max, m);
  EXPECT_FLOAT_EQ(m[0], 0.0f);
  EXPECT_FLOAT_EQ(m[3], 1.0f);
}

TEST(FlightHooks, CrazyflieEstimateConvertsDegreesPitchAndGyro) {
  qt_cf_state_t st{};
  st.roll_deg = 10, st.pitch_deg = 20, st.yaw_deg = -30;
  qt_cf_sensors_t g{};
  g.gyro_dps[0] = 5, g.gyro_dps[1] = -7, g.gyro_dps[2] = 11;
  qt_estimate e{};
  qt_cf_estimate_of(&st, &g, &e);
  const Eigen::Vector3d eta(10 / kDeg, -20 / kDeg, -30 / kDeg);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.euler_rad[i], eta[i], 1e-6);  // float32 rounding of ~0.5 rad
  // W(η)·η̇ gives back the gyro's body rates (the host's W, double).
  const Eigen::Vector3d rate(e.euler_rate_radps[0], e.euler_rate_radps[1], e.euler_rate_radps[2]);
  const Eigen::Vector3d w = euler_rate_to_body_rate(eta) * rate;
  EXPECT_NEAR(w.x(), 5 / kDeg, 1e-6);
  EXPECT_NEAR(w.y(), -7 / kDeg, 1e-6);
  EXPECT_NEAR(w.z(), 11 / kDeg, 1e-6);
}

TEST(FlightHooks, CrazyflieGatesTheInnerLoopByTheTickAndTheMpcByItsPeriod) {
  // A 500 Hz inner loop: every other tick; the 100 ms MPC at the first inner tick of each period.
  const Vehicle v = vehicle("crazyflie2", "controller: {inner: {rate_hz: 500}}\n");
  static qt_cf_hook_t hook;
  ASSERT_EQ(qt_cf_init(&hook, v.blob.data(), v.blob.size(), QT_CF_FORCE_TORQUE), QT_CORE_OK);
  qt_cf_setpoint_t sp{};
  sp.mode_x = sp.mode_y = sp.mode_z = sp.mode_yaw = QT_CF_MODE_ABS;
  sp.position_m[2] = 1.0f;
  qt_cf_state_t st{};
  st.position_m[2] = 1.0f;
  qt_cf_sensors_t g{};
  std::vector<uint32_t> mpc_ticks;
  for (uint32_t tick = 1; tick <= 1000; ++tick) {
    qt_cf_control_t control;
    std::memset(&control, 0x5A, sizeof control);  // a skipped tick must leave this untouched
    const qt_cf_control_t before = control;
    const int r = qt_cf_update(&hook, &control, &sp, &g, &st, tick);
    if (tick % 2 != 0) {
      EXPECT_EQ(r, QT_CF_SKIPPED) << tick;
      EXPECT_EQ(std::memcmp(&control, &before, sizeof control), 0) << tick;
    } else {
      EXPECT_EQ(r, QT_CF_UPDATED) << tick;
      if (hook.command.flags & QT_CMD_OUTER_UPDATED) mpc_ticks.push_back(tick);
    }
  }
  const std::vector<uint32_t> expected = {2, 100, 200, 300, 400, 500, 600, 700, 800, 900, 1000};
  EXPECT_EQ(mpc_ticks, expected);
}

TEST(FlightHooks, CrazyflieRefusesWhatItCannotFlyAndIdlesWithoutASetpoint) {
  const Vehicle& veh = crazyflie();
  static qt_cf_hook_t hook;
  EXPECT_EQ(qt_cf_init(&hook, veh.blob.data(), veh.blob.size(), 7), QT_CORE_BAD_VALUE);
  EXPECT_EQ(qt_cf_test(&hook), 0);
  qt_cf_control_t control;
  std::memset(&control, 0x5A, sizeof control);
  qt_cf_setpoint_t sp{};
  qt_cf_state_t st{};
  qt_cf_sensors_t g{};
  EXPECT_EQ(qt_cf_update(&hook, &control, &sp, &g, &st, 1), -QT_CORE_NOT_INITIALISED);
  EXPECT_EQ(control.thrust_n, 0.0f);  // motors off
  // The wrench-mode paper vehicle has no rotor table: no Force mode.
  const std::vector<std::uint8_t> wrench =
      core_blob(firmware_core_params(load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/paper_helix.yaml")));
  EXPECT_EQ(qt_cf_init(&hook, wrench.data(), wrench.size(), QT_CF_FORCE), QT_CORE_NO_MIXER);
  ASSERT_EQ(qt_cf_init(&hook, veh.blob.data(), veh.blob.size(), QT_CF_FORCE_TORQUE), QT_CORE_OK);
  EXPECT_EQ(qt_cf_test(&hook), 1);
  sp.mode_x = sp.mode_y = QT_CF_MODE_ABS;  // z disabled: idle
  EXPECT_EQ(qt_cf_update(&hook, &control, &sp, &g, &st, 1), QT_CF_IDLE);
  EXPECT_EQ(control.thrust_n, 0.0f);
  // A non-finite estimate: the core holds its last command (hover thrust after a reset), never NaN out.
  sp.mode_z = QT_CF_MODE_ABS;
  st.roll_deg = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(qt_cf_update(&hook, &control, &sp, &g, &st, 2), QT_CF_UPDATED);
  EXPECT_TRUE(hook.command.flags & QT_CMD_INPUT_REJECTED);
  EXPECT_NEAR(control.thrust_n, veh.s.vehicle.mass_kg * veh.s.vehicle.gravity_mps2, 1e-6);
}

TEST(FlightHooks, CrazyflieVelocityModeFliesFromWhereTheVehicleIs) {
  qt_hook_axis a{};
  // Entering velocity mode anchors at the vehicle's position, then integrates.
  EXPECT_FLOAT_EQ(qt_hook_axis_step(&a, QT_HOOK_AXIS_VELOCITY, 9.0f, 0.5f, 2.0f, 0.01f), 2.005f);
  EXPECT_FLOAT_EQ(qt_hook_axis_step(&a, QT_HOOK_AXIS_VELOCITY, 9.0f, 0.5f, 7.0f, 0.01f), 2.01f);
  EXPECT_FLOAT_EQ(qt_hook_axis_step(&a, QT_HOOK_AXIS_POSITION, 9.0f, 0.5f, 7.0f, 0.01f), 9.0f);
}

// ---------------------------------------------------------------------------------------------------------
// PX4

enum class Px4Flip { none, z_up_given_as_ned, not_normalised };

/// The attitude quaternion (w, x, y, z) of R.
Eigen::Vector4f quaternion_of(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return Eigen::Vector4f(float(q.w()), float(q.x()), float(q.y()), float(q.z()));
}

bool fly_px4(Px4Flip flip, double seconds = 6.0, double gyro_period_s = 1e-3) {
  const Vehicle& veh = quad450();
  static qt_px4_hook_t hook;
  EXPECT_EQ(qt_px4_init(&hook, veh.blob.data(), veh.blob.size(), nullptr), QT_CORE_OK);
  const Eigen::Matrix3d D = Eigen::Vector3d(1, -1, -1).asDiagonal();
  Body b = perturbed();
  qt_px4_trajectory_setpoint sp{};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  sp.position[0] = 0, sp.position[1] = 0, sp.position[2] = -1;  // NED: 1 m up
  sp.velocity[0] = sp.velocity[1] = sp.velocity[2] = nan;       // not set: zero
  sp.acceleration[0] = sp.acceleration[1] = sp.acceleration[2] = nan;
  sp.yaw = 0, sp.yawspeed = nan;
  qt_px4_thrust_setpoint thrust{};
  qt_px4_torque_setpoint torque{};
  const int steps = int(seconds / gyro_period_s + 0.5);
  for (int k = 0; k < steps && b.finite(); ++k) {
    const bool z_up = flip == Px4Flip::z_up_given_as_ned;
    const Eigen::Vector3d p = z_up ? b.p : Eigen::Vector3d(D * b.p), v = z_up ? b.v : Eigen::Vector3d(D * b.v);
    const Eigen::Vector3d w = z_up ? b.w : Eigen::Vector3d(D * b.w);
    const qt_px4_local_position lpos{float(p.x()), float(p.y()), float(p.z()), float(v.x()), float(v.y()), float(v.z())};
    qt_px4_attitude att{};
    const Eigen::Vector4f q = quaternion_of(z_up ? b.R() : Eigen::Matrix3d(D * b.R() * D));
    for (int i = 0; i < 4; ++i) att.q[i] = q[i];
    qt_px4_angular_velocity rate{};
    rate.timestamp_sample_us = 5000000 + uint64_t(std::llround(k * gyro_period_s * 1e6));
    for (int i = 0; i < 3; ++i) rate.xyz[i] = float(w[i]);
    const int result = qt_px4_update(&hook, &lpos, &att, &rate, &sp, &thrust, &torque);
    EXPECT_GE(result, 0) << "sample " << k;
    if (result < 0) return false;
    // The allocator's side: a normalised setpoint times the vehicle's maxima (or, flipped, read as newtons).
    const bool scale = flip != Px4Flip::not_normalised;
    const double u1 = -thrust.xyz[2] * (scale ? hook.limits.thrust_max_n : 1.0);
    Eigen::Vector3d tau_frd;
    for (int i = 0; i < 3; ++i) tau_frd[i] = torque.xyz[i] * (scale ? hook.limits.torque_max_nm[i] : 1.0);
    b.step(veh, u1, D * tau_frd, gyro_period_s);
  }
  return recovered(b, 0.0);
}

TEST(FlightHooks, Px4RecoversAHoverFromNedMessagesAtTheGyroRate) {
  EXPECT_TRUE(fly_px4(Px4Flip::none));
  // A gyro at 1.25 kHz: the core still runs once per 1 ms period (the plant steps at the gyro's period).
  EXPECT_TRUE(fly_px4(Px4Flip::none, 6.0, 8e-4));
}

TEST(FlightHooks, Px4FailsWithZUpWhereNedIsExpected) { EXPECT_FALSE(fly_px4(Px4Flip::z_up_given_as_ned)); }

TEST(FlightHooks, Px4FailsWhenTheSetpointsAreReadUnnormalised) { EXPECT_FALSE(fly_px4(Px4Flip::not_normalised)); }

TEST(FlightHooks, Px4NormalisesByTheRotorTablesAuthority) {
  const Vehicle& veh = quad450();
  static qt_px4_hook_t hook;
  ASSERT_EQ(qt_px4_init(&hook, veh.blob.data(), veh.blob.size(), nullptr), QT_CORE_OK);
  // quad450: four 5 N rotors at (±0.17, ±0.17) m: 20 N in all, and 2 × 5 N × 0.17 m = 1.7 N m about x
  // and y (two rotors on the positive side at full thrust, two at zero). 1e-4 relative: float32 of A⁻¹'s inverse.
  EXPECT_NEAR(hook.limits.thrust_max_n, 20.0, 20.0 * 1e-4);
  EXPECT_NEAR(hook.limits.torque_max_nm[0], 1.7, 1.7 * 1e-4);
  EXPECT_NEAR(hook.limits.torque_max_nm[1], 1.7, 1.7 * 1e-4);
  // Hover: z = −m g / T_max, negative upwards; a positive (FLU) pitch torque is a negative FRD one.
  qt_px4_thrust_setpoint t{};
  qt_px4_torque_setpoint q{};
  const float tau[3] = {0.17f, 0.17f, 0.0f};
  qt_px4_normalise(&hook.limits, 9.81f, tau, &t, &q);
  EXPECT_NEAR(t.xyz[2], -9.81 / 20.0, 1e-4);
  EXPECT_NEAR(q.xyz[0], 0.1, 1e-4);
  EXPECT_NEAR(q.xyz[1], -0.1, 1e-4);
  // Beyond the maxima: clamped to the normalised range; a downward thrust is not asked of rotors.
  qt_px4_normalise(&hook.limits, -5.0f, tau, &t, &q);
  EXPECT_EQ(t.xyz[2], 0.0f);
  const float big[3] = {100.0f, -100.0f, 0.0f};
  qt_px4_normalise(&hook.limits, 100.0f, big, &t, &q);
  EXPECT_EQ(t.xyz[2], -1.0f);
  EXPECT_EQ(q.xyz[0], 1.0f);
  EXPECT_EQ(q.xyz[1], 1.0f);
  // Limits given by the caller must be positive and finite.
  qt_px4_limits bad{20.0f, {1.7f, 0.0f, 0.1f}};
  EXPECT_EQ(qt_px4_init(&hook, veh.blob.data(), veh.blob.size(), &bad), QT_CORE_BAD_VALUE);
}

TEST(FlightHooks, NedFrdFramesGiveTheCoresEulerAngles) {
  // For attitudes across the envelope: the NED quaternion of D·R·D read back by the hook is R's ZYX angles
  // (the host's rotation_matrix, double), and the FRD rates give the core's Euler rates.
  const Eigen::Matrix3d D = Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (const Eigen::Vector3d& eta : {Eigen::Vector3d(0.3, -0.2, 2.5), Eigen::Vector3d(-0.5, 0.4, -3.0), Eigen::Vector3d(0, 0, 0.1)}) {
    const Eigen::Vector4f q = quaternion_of(D * rotation_body_to_inertial(eta) * D);
    qt_px4_attitude att{};
    for (int i = 0; i < 4; ++i) att.q[i] = q[i];
    const qt_px4_local_position lpos{1, 2, -3, 0.1f, 0.2f, -0.3f};
    const Eigen::Vector3d w(0.2, -0.1, 0.3);
    qt_px4_angular_velocity rate{};
    for (int i = 0; i < 3; ++i) rate.xyz[i] = float((D * w)[i]);
    qt_estimate e{};
    qt_px4_estimate_of(&lpos, &att, &rate, &e);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.euler_rad[i], eta[i], 2e-6) << i;  // float32 quaternion, asin near 0.4
    EXPECT_FLOAT_EQ(e.position_m[1], -2.0f);
    EXPECT_FLOAT_EQ(e.position_m[2], 3.0f);
    EXPECT_FLOAT_EQ(e.velocity_mps[2], 0.3f);
    const Eigen::Vector3d rates = Body::euler_rates_from_body(eta, w);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.euler_rate_radps[i], rates[i], 1e-5) << i;
  }
}

TEST(FlightHooks, Px4PublishesOncePerInnerPeriodWhateverTheGyrosJitter) {
  const Vehicle& veh = quad450();
  static qt_px4_hook_t hook;
  ASSERT_EQ(qt_px4_init(&hook, veh.blob.data(), veh.blob.size(), nullptr), QT_CORE_OK);
  qt_px4_local_position lpos{0, 0, -1, 0, 0, 0};
  qt_px4_attitude att{{1, 0, 0, 0}};
  qt_px4_trajectory_setpoint sp{{0, 0, -1}, {0, 0, 0}, {0, 0, 0}, 0, 0};
  qt_px4_thrust_setpoint t{};
  qt_px4_torque_setpoint q{};
  int published = 0;
  // Samples 700 ± 150 µs apart over 1 s: one publication per 1 ms period that holds a sample.
  uint64_t ts = 1000;
  std::vector<int64_t> periods;
  for (int k = 0; ts < 1000 + 1000000; ++k) {
    qt_px4_angular_velocity rate{ts, {0, 0, 0}};
    if (qt_px4_update(&hook, &lpos, &att, &rate, &sp, &t, &q) == QT_PX4_PUBLISHED) ++published;
    periods.push_back(int64_t(ts - 1000) / 1000);
    ts += 700 + (k % 3 - 1) * 150;
  }
  periods.erase(std::unique(periods.begin(), periods.end()), periods.end());
  EXPECT_EQ(published, int(periods.size()));
  EXPECT_EQ(published, 1000);
  // A setpoint with neither position nor velocity on an axis: idle, nothing published.
  sp.position[2] = sp.velocity[2] = std::numeric_limits<float>::quiet_NaN();
  qt_px4_angular_velocity rate{ts + 1000, {0, 0, 0}};
  EXPECT_EQ(qt_px4_update(&hook, &lpos, &att, &rate, &sp, &t, &q), QT_PX4_IDLE);
}

}  // namespace
}  // namespace quadtrack
