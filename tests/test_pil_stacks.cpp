// The stacks' side of a PIL flight through a hook (src/io/pil_stacks.hpp), and the core at each supported
// pair of horizons (src/control/core_horizons.hpp): each convention against an independent source (the
// host's own kinematics, the core's rotor authority, the hook's mixer), and the (15, 5) core flying as its
// double controller does.
#include <gtest/gtest.h>

#include <cmath>

#include <qt_core.h>

#include "control/core_horizons.hpp"
#include "control/core_params.hpp"
#include "crazyflie/qt_crazyflie.h"
#include "experiments/compare.hpp"
#include "experiments/controllers.hpp"
#include "experiments/runner.hpp"
#include "io/pil_stacks.hpp"
#include "io/scenario_loader.hpp"
#include "math/rotations.hpp"

namespace quadtrack {
namespace {

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";
constexpr double kDeg = 180.0 / 3.14159265358979323846;

TEST(PilStacks, BodyRatesAndRotationAgreeWithTheHostsKinematics) {
  // Two derivations of the same facts: the elementary rotations composed here, W(η) and R(η) of src/math.
  // 1e-12: both are a few double products of the same angles.
  for (const Vector3d& eta : {Vector3d(0.3, -0.2, 1.1), Vector3d(-0.6, 0.5, -2.9), Vector3d(0.01, 1.2, 0.0)}) {
    const Vector3d rates(0.7, -1.3, 2.1);
    EXPECT_TRUE(stacks::body_rates_of(eta, rates).isApprox(euler_rate_to_body_rate(eta) * rates, 1e-12)) << eta.transpose();
    EXPECT_TRUE(stacks::rotation_of_euler(eta).isApprox(rotation_body_to_inertial(eta), 1e-12)) << eta.transpose();
  }
}

TEST(PilStacks, CrazyflieStateIsInDegreesWithThePitchNegated) {
  VehicleState s;
  s.euler_rad = Vector3d(0.1, 0.2, 0.3);  // θ = +0.2: nose down about y-left; the legacy frame says −11.46°
  s.euler_rate_radps = Vector3d(0, 0.5, 0);
  const stacks::CrazyflieInputs in = stacks::crazyflie_inputs(s, Setpoint{});
  EXPECT_NEAR(in.state.roll_deg, 0.1 * kDeg, 1e-4);  // float32 of a few degrees: 1e-4 deg is 20 ulps
  EXPECT_NEAR(in.state.pitch_deg, -0.2 * kDeg, 1e-4);
  EXPECT_NEAR(in.state.yaw_deg, 0.3 * kDeg, 1e-4);
  // θ̇ alone at roll φ: the body sees it on y and z (cos φ, −sin φ), in deg/s, not flipped.
  EXPECT_NEAR(in.sensors.gyro_dps[1], 0.5 * std::cos(0.1) * kDeg, 1e-4);
  EXPECT_NEAR(in.sensors.gyro_dps[2], -0.5 * std::sin(0.1) * kDeg, 1e-4);
  EXPECT_EQ(in.setpoint.mode_x, QT_CF_MODE_ABS);
}

TEST(PilStacks, Px4MessagesAreNedAndFrd) {
  VehicleState s;
  s.position_m = Vector3d(1, 2, 3);
  s.euler_rad = Vector3d(0, 0, 0.5);  // yaw 0.5 rad towards west (left, counter-clockwise from above)
  s.euler_rate_radps = Vector3d(0, 0, 0.4);
  Setpoint r;
  r.yaw_rad = 0.5;
  const stacks::Px4Inputs in = stacks::px4_inputs(s, r, 123);
  EXPECT_FLOAT_EQ(in.position.x, 1);
  EXPECT_FLOAT_EQ(in.position.y, -2);  // west is −east
  EXPECT_FLOAT_EQ(in.position.z, -3);  // up is −down
  // A heading 0.5 rad west of north is −0.5 rad in NED (about down): q = (cos(−0.25), 0, 0, sin(−0.25)).
  EXPECT_NEAR(std::abs(in.attitude.q[0]), std::cos(0.25), 1e-6);
  EXPECT_NEAR(in.attitude.q[3] * (in.attitude.q[0] > 0 ? 1 : -1), -std::sin(0.25), 1e-6);
  EXPECT_FLOAT_EQ(in.rate.xyz[2], -0.4f);  // about down
  EXPECT_FLOAT_EQ(in.setpoint.yaw, -0.5f);
  EXPECT_EQ(in.rate.timestamp_sample_us, 123u);
}

/// The rotor table of a scenario's plant, as `quadtrack pil` takes it.
stacks::RotorTable table_of(const Scenario& s) {
  const PlantParams plant = s.plant_params();
  const Actuator a(plant.actuator, plant.arm_length_m);
  stacks::RotorTable t;
  t.allocation = a.allocation_inverse().inverse();
  t.rotor_min_n = a.rotor_thrust_min();
  t.rotor_max_n = a.rotor_thrust_max();
  return t;
}

TEST(PilStacks, RotorAuthorityIsTheCoresAndForceModeGivesBackTheCommand) {
  const Scenario s = load_scenario(kScenarios + "rotor_helix.yaml");
  const stacks::RotorTable table = table_of(s);
  const CoreExport e = firmware_core_export(s);
  qt_cf_hook_t hook;
  ASSERT_EQ(qt_cf_init(&hook, e.blob.data(), e.blob.size(), QT_CF_FORCE), QT_CORE_OK);
  // The authority PX4's normalisation divides by: computed here from the table, and by the core from its blob
  // (float32: 1e-5 relative).
  float thrust_max = 0, torque_max[3] = {};
  ASSERT_EQ(qt_core_rotor_authority(&hook.core, &thrust_max, torque_max), QT_CORE_OK);
  const Eigen::Vector4d a = stacks::rotor_authority(table);
  EXPECT_NEAR(a[0], thrust_max, 1e-5 * a[0]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i + 1], torque_max[i], 1e-5 * a[i + 1]);
  // Force mode: the core's mixer, normalised in the firmware's motor order by the hook, read back here in
  // the stack's order gives the command it mixed (inside the rotors' ranges: 1e-5 of the hover thrust).
  qt_command c{};
  c.thrust_n = static_cast<float>(0.5 * a[0]);
  c.torque_body_nm[0] = static_cast<float>(0.1 * a[1]), c.torque_body_nm[1] = static_cast<float>(-0.05 * a[2]);
  c.torque_body_nm[2] = static_cast<float>(0.02 * a[3]);
  float f[4], lo[4], hi[4];
  ASSERT_EQ(qt_core_mix(&hook.core, &c, f, nullptr), QT_CORE_OK);
  ASSERT_EQ(qt_core_rotor_limits(&hook.core, lo, hi), QT_CORE_OK);
  qt_cf_control_t control{};
  control.mode = QT_CF_FORCE;
  qt_cf_motor_forces(f, hi, control.normalized_force);
  const BodyCommand back = stacks::crazyflie_forces(control, table);
  EXPECT_NEAR(back.thrust_n, c.thrust_n, 1e-5 * a[0]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(back.torque_nm[i], c.torque_body_nm[i], 1e-5 * a[0]);
  // The motor order matters: M1..M4 read as rotors 1..4 gives another torque.
  stacks::RotorTable shifted = table;
  for (int j = 0; j < 4; ++j) shifted.allocation.col(j) = table.allocation.col((j + 1) % 4);
  EXPECT_GT((stacks::crazyflie_forces(control, shifted).torque_nm - back.torque_nm).norm(), 1e-3);
}

TEST(PilStacks, ForceTorquePowerDistributionShiftsAtTheCapAndClipsAtZero) {
  // The Crazyflie's controlModeForceTorque as the harness models it (docs/EMBEDDED.md): motor forces from
  // the wrench, all four shifted down by the largest excess over the cap, then each clipped at 0.
  const stacks::RotorTable table = table_of(load_scenario(kScenarios + "rotor_helix.yaml"));
  const double f_max = table.rotor_max_n.maxCoeff();
  auto through = [&](const Eigen::Vector4d& f) {
    const Eigen::Vector4d w = table.allocation * f;
    qt_cf_control_t c{};
    c.mode = QT_CF_FORCE_TORQUE;
    c.thrust_n = static_cast<float>(w[0]);
    for (int i = 0; i < 3; ++i) c.torque_nm[i] = static_cast<float>(w[i + 1]);
    const BodyCommand b = stacks::crazyflie_force_torque(c, table);
    return Eigen::Vector4d(table.allocation.inverse() * Eigen::Vector4d(b.thrust_n, b.torque_nm.x(), b.torque_nm.y(), b.torque_nm.z()));
  };
  const double tol = 1e-6 * f_max;  // the float32 thrustSi and torques
  // Inside the range: the motors get what was asked.
  const Eigen::Vector4d inside(0.3, 0.5, 0.6, 0.4);
  EXPECT_LT((through(inside * f_max) - inside * f_max).norm(), tol);
  // One motor 0.2 f_max over the cap: all four 0.2 f_max lower (the torques kept, the thrust lost).
  const Eigen::Vector4d over(1.2, 0.5, 0.6, 0.4);
  EXPECT_LT((through(over * f_max) - Eigen::Vector4d(1.0, 0.3, 0.4, 0.2) * f_max).norm(), tol);
  // Shifted below 0: that motor clipped at 0, the others kept.
  const Eigen::Vector4d both(1.3, 0.5, 0.2, 0.4);
  EXPECT_LT((through(both * f_max) - Eigen::Vector4d(1.0, 0.2, 0.0, 0.1) * f_max).norm(), tol);
}

TEST(PilStacks, TheCarriedSetpointHasNoJerkSnapOrYawAcceleration) {
  Setpoint r;
  r.position_m << 1, 2, 3;
  r.velocity_mps << 0.1, 0.2, 0.3;
  r.acceleration_mps2 << 1, -1, 0.5;
  r.jerk_mps3 << 3, 2, 1;
  r.snap_mps4 << -4, 5, 6;
  r.yaw_rad = 0.4, r.yaw_rate_radps = 0.2, r.yaw_acceleration_radps2 = 0.7;
  const Setpoint c = stacks::carried_setpoint(r);
  EXPECT_EQ(c.position_m, r.position_m);
  EXPECT_EQ(c.velocity_mps, r.velocity_mps);
  EXPECT_EQ(c.acceleration_mps2, r.acceleration_mps2);
  EXPECT_EQ(c.yaw_rad, r.yaw_rad);
  EXPECT_EQ(c.yaw_rate_radps, r.yaw_rate_radps);
  EXPECT_EQ(c.jerk_mps3, Eigen::Vector3d::Zero());
  EXPECT_EQ(c.snap_mps4, Eigen::Vector3d::Zero());
  EXPECT_EQ(c.yaw_acceleration_radps2, 0.0);
  // Extrapolated, as a controller without a preview does for its horizon and its lead: the acceleration held.
  EXPECT_EQ(c.extrapolated(0.6).acceleration_mps2, r.acceleration_mps2);
}

TEST(CoreHorizons, RefusesAnUnsupportedPairNamingTheKeysAndThePairs) {
  Scenario s = load_scenario(kScenarios + "paper_helix.yaml");
  s.outer.horizon_N2 = 10;
  try {
    firmware_core_export(s);
    FAIL() << "(10, 3) was exported";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("controller.outer.horizon_N2 = 10, control_horizon_Nu = 3"), std::string::npos) << m;
    EXPECT_NE(m.find("(6, 3), (15, 5)"), std::string::npos) << m;
  }
  s.outer.horizon_N2 = 15;  // (15, 3): N2 supported, not with this Nu
  EXPECT_THROW(firmware_core_export(s), std::invalid_argument);
}

TEST(CoreHorizons, EachPairsBlobLoadsIntoItsBuildOnly) {
  Scenario s = load_scenario(kScenarios + "paper_helix.yaml");
  const CoreExport paper = firmware_core_export(s);
  s.outer.horizon_N2 = 15, s.outer.control_horizon_Nu = 5;
  const CoreExport longer = firmware_core_export(s);
  EXPECT_EQ(paper.blob.size(), (qt_core::blob_bytes<6, 3>()));
  EXPECT_EQ(longer.blob.size(), (qt_core::blob_bytes<15, 5>()));
  EXPECT_EQ(longer.horizon_N2, 15);
  for (const CoreCInterface* api : {&core_c_interface(6, 3), &core_c_interface(15, 5)}) {
    std::vector<unsigned char> storage(api->instance_bytes + 32);
    void* c = storage.data() + (32 - reinterpret_cast<std::uintptr_t>(storage.data()) % 32) % 32;
    const std::vector<std::uint8_t>& mine = api->n2 == 15 ? longer.blob : paper.blob;
    const std::vector<std::uint8_t>& other = api->n2 == 15 ? paper.blob : longer.blob;
    EXPECT_EQ(api->blob_bytes(), mine.size());
    const int accepted = api->init(c, mine.data(), mine.size());
    EXPECT_EQ(accepted, QT_CORE_OK) << api->n2;
    // The other pair's blob: refused by its size (the header states it) before anything else is read.
    const int refused = api->init(c, other.data(), other.size());
    EXPECT_NE(refused, QT_CORE_OK) << api->n2;
  }
}

// docs/CONSTRAINED_MPC.md's recommended loop (the lead, N2 = 15, Nu = 5, the constrained QP) in float32
// through the (15, 5) build's C interface tracks as its double controller does: position ISE within 1e-4
// (the float core's budget: CoreF32.PositionIseWithinItsRoundingBudgetOfTheDoubleController), and not
// bit-identical (so the float core is what flew).
TEST(CoreHorizons, TheLongHorizonFloatCoreFliesAsTheDoubleController) {
  Scenario s = load_scenario(kScenarios + "aggressive_circle.yaml",
                             {"controller.outer.tilt_handling=constrained", "controller.outer.feedforward_lead_s=0.25",
                              "controller.outer.horizon_N2=15", "controller.outer.control_horizon_Nu=5", "duration_s=6"});
  const RunOutput d = run_scenario(with_controller(s, "underactuated_hinf"), Record::none);
  const RunOutput f = run_scenario(with_controller(s, "underactuated_hinf_f32"), Record::none);
  ASSERT_EQ(f.sim.status.code, ExitCode::ok);
  const double ise_d = d.metrics.ise[0] + d.metrics.ise[1] + d.metrics.ise[2];
  const double ise_f = f.metrics.ise[0] + f.metrics.ise[1] + f.metrics.ise[2];
  EXPECT_NEAR(ise_f, ise_d, 1e-4 * ise_d);
  EXPECT_NE(ise_f, ise_d);
}

}  // namespace
}  // namespace quadtrack
