// The simulated plant, the actuator stage and the disturbances.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "math/rotations.hpp"
#include "model/plant.hpp"
#include "model/presets.hpp"
#include "sim/simulator.hpp"
#include "test_support.hpp"

namespace quadtrack {
namespace {

/// A body command [U1; τ_B].
BodyCommand body(double thrust_n, double tx, double ty, double tz) { return {thrust_n, Vector3d(tx, ty, tz)}; }

PlantParams paper_plant(ActuatorParams a = {}) {
  return PlantParams::from_nominal(VehicleParams{}, 1.4, 1.4, Vector3d(1e-4, 8e-5, 6e-5), a);
}

TEST(Plant, HoverThrustEqualsPlantWeightIsAnEquilibrium) {
  const QuadrotorPlant plant(paper_plant());
  VehicleState s;
  s.position_m = Vector3d(1, 2, 3);
  s.euler_rad = Vector3d(0, 0, 1.0);
  const PlantVector x = QuadrotorPlant::from_state(s, Vector4d::Zero());
  ActuatorCommand u;
  u.thrust_n = plant.params().mass_kg * plant.params().gravity_mps2;  // m_p g, not the nominal m g
  EXPECT_LT(plant.derivative(x, u, Vector6d::Zero()).norm(), 1e-14);
  u.thrust_n = VehicleParams{}.mass_kg * 9.81;  // the nominal weight is not enough for the heavier plant
  EXPECT_NEAR(plant.derivative(x, u, Vector6d::Zero())[5], 9.81 * (1.0 / 1.4 - 1.0), 1e-12);
}

TEST(Plant, CrossInertiaAndScalingBuildTheFullTensor) {
  const PlantParams p = paper_plant();
  EXPECT_DOUBLE_EQ(p.mass_kg, 1.4 * 0.74);
  EXPECT_DOUBLE_EQ(p.inertia_kgm2(0, 0), 1.4 * 0.004);
  EXPECT_DOUBLE_EQ(p.inertia_kgm2(2, 2), 1.4 * 0.0084);
  EXPECT_DOUBLE_EQ(p.inertia_kgm2(0, 1), 1e-4);
  EXPECT_DOUBLE_EQ(p.inertia_kgm2(1, 0), 1e-4);
  EXPECT_DOUBLE_EQ(p.inertia_kgm2(1, 2), 6e-5);
  EXPECT_NO_THROW(p.validate());
  // Products of inertia as large as the diagonal make J indefinite: rejected.
  const PlantParams bad = PlantParams::from_nominal(VehicleParams{}, 1, 1, Vector3d(0.005, 0, 0), {});
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Plant, GyroscopicTermConservesAngularMomentumInFreeRotation) {
  // No torque: the inertial angular momentum R J ω is constant; the kinetic energy too.
  ActuatorParams a;
  const QuadrotorPlant plant(paper_plant(a));
  VehicleState s;
  s.euler_rad = Vector3d(0.1, 0.2, 0.3);
  s.euler_rate_radps = Vector3d(1.0, -0.5, 2.0);
  PlantVector x = QuadrotorPlant::from_state(s, Vector4d::Zero());
  const Matrix3d& J = plant.params().inertia_kgm2;
  auto momentum = [&](const PlantVector& v) {
    return Vector3d(QuadrotorPlant::attitude(v).toRotationMatrix() * J * QuadrotorPlant::body_rate(v));
  };
  auto energy = [&](const PlantVector& v) {
    return 0.5 * QuadrotorPlant::body_rate(v).dot(J * QuadrotorPlant::body_rate(v));
  };
  const Vector3d h0 = momentum(x);
  const double e0 = energy(x);
  ActuatorCommand u;  // zero thrust, zero torque: free fall and free rotation
  auto f = [&](double, const PlantVector& v) { return plant.derivative(v, u, Vector6d::Zero()); };
  for (int k = 0; k < 500; ++k) x = rk4_step(f, k * 1e-3, x, 1e-3);
  // RK4 at 1 ms on rates of ~2 rad/s: relative drift ≪ 1e-9.
  EXPECT_LT((momentum(x) - h0).norm(), 1e-9 * h0.norm());
  EXPECT_NEAR(energy(x), e0, 1e-9 * e0);
}

TEST(Actuator, WrenchModeClampsToTheExactLimits) {
  ActuatorParams a;
  a.thrust_min_n = 1.0;
  a.thrust_max_n = 15.0;
  a.torque_max_nm = Vector3d(0.5, 0.6, 0.7);
  const Actuator act(a, 0.21);
  const ActuatorCommand big = act.command(body(40, 3, -3, 3), Vector3d::Zero());
  EXPECT_TRUE(big.saturated);
  EXPECT_DOUBLE_EQ(big.thrust_n, 15.0);
  // At η = 0, W = I so τ_η = τ_B: the clamped values pass through exactly.
  EXPECT_DOUBLE_EQ(big.torque_body_nm.x(), 0.5);
  EXPECT_DOUBLE_EQ(big.torque_body_nm.y(), -0.6);
  EXPECT_DOUBLE_EQ(big.torque_body_nm.z(), 0.7);
  const ActuatorCommand low = act.command(body(-2, 0, 0, 0), Vector3d::Zero());
  EXPECT_DOUBLE_EQ(low.thrust_n, 1.0);
  const ActuatorCommand ok = act.command(body(7, 0.1, 0.2, 0.3), Vector3d::Zero());
  EXPECT_FALSE(ok.saturated);
}

TEST(Actuator, WrenchLimitsApplyToTheGeneralisedTorquesAtThePlantsTrueAttitude) {
  ActuatorParams a;
  a.torque_max_nm = Vector3d(100, 100, 100);
  const Actuator wide(a, 0.21);
  a.torque_max_nm = Vector3d(0.3, 0.3, 0.3);
  const Actuator tight(a, 0.21);
  for (int i = 0; i < 50; ++i) {
    const Vector3d e = test::random_euler();
    const Matrix3d W = euler_rate_to_body_rate(e);
    const Vector3d tau_b = test::random_vector(-1, 1);
    // Inside the limits the body torque passes unchanged (a round trip through τ_η = Wᵀ τ_B; the
    // tolerance covers the LU solve at |φ|, |θ| < 1.2 rad, where W is well conditioned).
    const ActuatorCommand c = wide.command(body(5, tau_b.x(), tau_b.y(), tau_b.z()), e);
    EXPECT_FALSE(c.saturated);
    EXPECT_LT((c.torque_body_nm - tau_b).norm(), 1e-12);
    // Beyond them, the generalised torques τ_η = Wᵀ τ_B are what is clamped (the paper's limits).
    const ActuatorCommand t = tight.command(body(5, tau_b.x(), tau_b.y(), tau_b.z()), e);
    const Vector3d want = (W.transpose() * tau_b).cwiseMax(-0.3).cwiseMin(0.3);
    EXPECT_LT((W.transpose() * t.torque_body_nm - want).norm(), 1e-12);
  }
}

TEST(Actuator, NonFiniteCommandsAreReplacedAndFlagged) {
  const Actuator act(ActuatorParams{}, 0.21);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const ActuatorCommand c = act.command(body(nan, std::numeric_limits<double>::infinity(), 0, 0), Vector3d::Zero());
  EXPECT_TRUE(c.saturated);
  EXPECT_TRUE(std::isfinite(c.thrust_n));
  EXPECT_TRUE(c.torque_body_nm.allFinite());
}

TEST(Actuator, RotorAllocationRoundTripsAndHasTheRightSigns) {
  for (RotorLayout layout : {RotorLayout::plus, RotorLayout::x}) {
    ActuatorParams a;
    a.mode = ActuatorMode::rotors;
    a.layout = layout;
    a.rotor_thrust_max_n = 100;
    const Actuator act(a, 0.21);
    EXPECT_LT((act.allocation() * act.allocation().inverse() - Eigen::Matrix4d::Identity()).norm(), 1e-12);
    const Vector4d want(8.0, 0.05, -0.03, 0.02);
    const ActuatorCommand c = act.command(body(want[0], want[1], want[2], want[3]), Vector3d::Zero());
    EXPECT_FALSE(c.saturated);
    EXPECT_LT((act.wrench_from_rotors(c.rotor_thrust_cmd_n) - want).norm(), 1e-12);
    // Equal thrusts: pure thrust, no torque.
    EXPECT_LT(act.wrench_from_rotors(Vector4d::Constant(2.0)).tail<3>().norm(), 1e-15);
  }
  // Plus layout: rotor 2 sits on +y, so more thrust there rolls positive (right-hand rule about x);
  // rotor 1 sits on +x, so more thrust there pitches negative.
  ActuatorParams a;
  a.mode = ActuatorMode::rotors;
  const Actuator plus(a, 0.2);
  EXPECT_NEAR(plus.wrench_from_rotors(Vector4d(0, 1, 0, 0))[1], 0.2, 1e-15);
  EXPECT_NEAR(plus.wrench_from_rotors(Vector4d(1, 0, 0, 0))[2], -0.2, 1e-15);
}

TEST(Actuator, RotorLimitsClipEachRotorAndFlagSaturation) {
  ActuatorParams a;
  a.mode = ActuatorMode::rotors;
  a.rotor_thrust_max_n = 3.0;
  const Actuator act(a, 0.21);
  const ActuatorCommand c = act.command(body(20.0, 0, 0, 0), Vector3d::Zero());
  EXPECT_TRUE(c.saturated);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(c.rotor_thrust_cmd_n[i], 3.0);
  const ActuatorCommand neg = act.command(body(0.0, 0, 0, 0.5), Vector3d::Zero());
  EXPECT_TRUE(neg.saturated);
  EXPECT_GE(neg.rotor_thrust_cmd_n.minCoeff(), 0.0);
}

TEST(Actuator, MotorLagIsFirstOrderWithTheConfiguredTimeConstant) {
  ActuatorParams a;
  a.mode = ActuatorMode::rotors;
  a.motor_time_constant_s = 0.05;
  const QuadrotorPlant plant(PlantParams::from_nominal(VehicleParams{}, 1, 1, Vector3d::Zero(), a));
  PlantVector x = QuadrotorPlant::from_state(VehicleState{}, Vector4d::Constant(1.0));
  ActuatorCommand u;
  u.rotor_thrust_cmd_n = Vector4d::Constant(2.0);
  auto f = [&](double, const PlantVector& v) { return plant.derivative(v, u, Vector6d::Zero()); };
  for (int k = 0; k < 50; ++k) x = rk4_step(f, k * 1e-3, x, 1e-3);  // one time constant
  // f(T) = 2 − e⁻¹: RK4 at h = T/50 is accurate to ~1e-9.
  EXPECT_NEAR(plant.rotor_thrust(x)[0], 2.0 - std::exp(-1.0), 1e-8);
}

TEST(Disturbance, StepRampAndPulseProfiles) {
  std::vector<Disturbance> d(3);
  d[0] = {DisturbanceType::step, 1.0, 0.0, Vector3d(1, 0, 0), Vector3d::Zero()};
  d[1] = {DisturbanceType::ramp, 2.0, 2.0, Vector3d::Zero(), Vector3d(0, 0, 4)};
  d[2] = {DisturbanceType::pulse, 3.0, 0.5, Vector3d(0, 2, 0), Vector3d::Zero()};
  EXPECT_EQ(disturbance_at(d, 0.99).norm(), 0.0);
  EXPECT_EQ(disturbance_at(d, 1.0)[0], 1.0);
  EXPECT_DOUBLE_EQ(disturbance_at(d, 3.0)[5], 2.0);  // half-way up the ramp
  EXPECT_DOUBLE_EQ(disturbance_at(d, 5.0)[5], 4.0);  // ramp holds
  EXPECT_DOUBLE_EQ(disturbance_at(d, 3.2)[1], 2.0);  // inside the pulse
  EXPECT_DOUBLE_EQ(disturbance_at(d, 3.5)[1], 0.0);  // the pulse has ended
  EXPECT_DOUBLE_EQ(disturbance_at(d, 100.0)[0], 1.0);  // the step persists
}

TEST(Disturbance, BodyMomentActsAboutBodyAxes) {
  // A moment about body x at yaw 90° still accelerates the roll rate p, not an inertial axis.
  const QuadrotorPlant plant(PlantParams::from_nominal(VehicleParams{}, 1, 1, Vector3d::Zero(), {}));
  VehicleState s;
  s.euler_rad = Vector3d(0, 0, 1.5707963267948966);
  const PlantVector x = QuadrotorPlant::from_state(s, Vector4d::Zero());
  ActuatorCommand u;
  u.thrust_n = 0.74 * 9.81;
  Vector6d d = Vector6d::Zero();
  d[3] = 1.0;
  const PlantVector dx = plant.derivative(x, u, d);
  EXPECT_NEAR(dx[10], 1.0 / 0.004, 1e-9);  // ṗ (ω_B starts at index 10)
  EXPECT_NEAR(dx[11], 0.0, 1e-12);
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

TEST(Actuator, RotorMixingGivesUpYawBeforeRollAndPitch) {
  ActuatorParams a;
  a.mode = ActuatorMode::rotors;
  a.rotor_thrust_max_n = 5.0;
  const Actuator act(a, 0.21);
  // A yaw demand far beyond authority (c·ΣT ≈ 0.12 N·m) together with a feasible roll torque.
  const ActuatorCommand c = act.command(body(7.26, 0.1, 0.0, 4.0), Vector3d::Zero());
  EXPECT_TRUE(c.saturated);
  const Vector4d w = act.wrench_from_rotors(c.rotor_thrust_cmd_n);
  EXPECT_NEAR(w[0], 7.26, 1e-12);  // thrust kept
  EXPECT_NEAR(w[1], 0.1, 1e-12);   // roll kept
  EXPECT_NEAR(w[2], 0.0, 1e-12);
  EXPECT_GT(w[3], 0.0);            // as much yaw as fits, in the requested direction
  EXPECT_LT(w[3], 0.13);
  EXPECT_LE(c.rotor_thrust_cmd_n.maxCoeff(), 5.0);
  EXPECT_GE(c.rotor_thrust_cmd_n.minCoeff(), 0.0);
  // One rotor at its limit: the yaw scale is the largest that fits.
  EXPECT_NEAR(std::max(c.rotor_thrust_cmd_n.maxCoeff() - 5.0, -c.rotor_thrust_cmd_n.minCoeff()), 0.0, 1e-12);
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

TEST(Plant, TorqueFreePrecessionOfASymmetricTopMatchesTheClosedFormThroughThePitchSingularity) {
  // A body symmetric about its x axis (I1 = 0.0084, I⊥ = 0.004 kg·m²), spinning at 20 rad/s about x
  // with a small wobble, its x axis nearly vertical: θ stays within 0.05 rad of −π/2, where the Euler
  // kinematics η̇ = W⁻¹ω are singular. Torque free, the closed form (Euler's equations for a symmetric
  // top) is: ω1 constant; (ω2, ω3) rotate at λ = (I1 − I⊥)ω1/I⊥; the symmetry axis R·e1 precesses about
  // the constant angular momentum h at the rate |h|/I⊥.
  PlantParams p = PlantParams::from_nominal(VehicleParams{}, 1, 1, Vector3d::Zero(), {});
  const double I1 = 0.0084, It = 0.004;
  p.inertia_kgm2 = Vector3d(I1, It, It).asDiagonal();
  const QuadrotorPlant plant(p);
  const Vector3d w0(20.0, 1.0, 0.5);
  PlantVector x = QuadrotorPlant::from_state(VehicleState{}, Vector4d::Zero());
  const Eigen::Quaterniond q0 = quaternion_from_euler(Vector3d(0.0, -std::numbers::pi / 2 + 0.05, 0.0));
  x.segment<4>(6) << q0.w(), q0.x(), q0.y(), q0.z();
  x.segment<3>(10) = w0;
  const Matrix3d& J = p.inertia_kgm2;
  const Vector3d h = q0.toRotationMatrix() * J * w0;
  const double energy0 = 0.5 * w0.dot(J * w0);
  const Vector3d axis0 = q0.toRotationMatrix().col(0);
  ActuatorCommand u;  // no thrust, no torque (gravity moves the centre of mass only)
  auto f = [&](double, const PlantVector& v) { return plant.derivative(v, u, Vector6d::Zero()); };
  const double dt = 1e-3, lambda = (I1 - It) * w0.x() / It, precession = h.norm() / It;
  double closest_to_singularity = 1.0;
  for (int k = 1; k <= 3000; ++k) {
    x = rk4_step(f, (k - 1) * dt, x, dt);
    QuadrotorPlant::normalize(x);
    closest_to_singularity = std::min(closest_to_singularity, std::abs(QuadrotorPlant::observe(x).euler_rad.y() + std::numbers::pi / 2));
  }
  const double t = 3000 * dt;
  const Vector3d w = QuadrotorPlant::body_rate(x);
  const Matrix3d R = QuadrotorPlant::attitude(x).toRotationMatrix();
  // Tolerances: RK4 at λ·dt ≈ 0.022 has a local error ~(λ·dt)⁵/120 ≈ 4e-11 relative per step; over
  // 3000 steps the phase error stays below 1e-7, so 1e-6 leaves a tenfold margin.
  const Vector3d w_exact(w0.x(), w0.y() * std::cos(lambda * t) - w0.z() * std::sin(lambda * t),
                         w0.y() * std::sin(lambda * t) + w0.z() * std::cos(lambda * t));
  EXPECT_LT((w - w_exact).norm(), 1e-6 * w0.norm());
  const Vector3d axis_exact = Eigen::AngleAxisd(precession * t, h.normalized()) * axis0;
  EXPECT_LT((R.col(0) - axis_exact).norm(), 1e-6);
  EXPECT_NEAR((R * J * w - h).norm(), 0.0, 1e-9 * h.norm());   // angular momentum, inertial
  EXPECT_NEAR(0.5 * w.dot(J * w), energy0, 1e-9 * energy0);    // kinetic energy
  EXPECT_LT(closest_to_singularity, 0.06);  // the motion really stays at the Euler singularity
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

TEST(Plant, EveryPresetHoversAtTheSpeedItsThrustCoefficientGives) {
  // Hover thrust = m·g: each rotor at ω_h = sqrt(m g / (4 k_F)) (speed model) or at m g / 4 (thrust
  // model) gives exactly the weight and no torque, and the vehicle is at equilibrium. 1e-12 relative:
  // the square and square root round trip.
  for (const VehiclePreset& p : vehicle_presets()) {
    const PlantParams pp = PlantParams::from_nominal(p.vehicle, 1, 1, Vector3d::Zero(), p.actuator);
    ASSERT_NO_THROW(pp.validate()) << p.name;
    const QuadrotorPlant plant(pp);
    PlantVector x = QuadrotorPlant::from_state(VehicleState{}, Vector4d::Zero());
    const double weight = p.vehicle.mass_kg * p.vehicle.gravity_mps2;
    plant.set_rotor_thrust(x, Vector4d::Constant(weight / 4));
    if (p.actuator.speed_model()) {
      EXPECT_NEAR(x[13], std::sqrt(weight / (4 * p.actuator.thrust_coefficient)), 1e-9 * x[13]) << p.name;
    }
    const Vector4d wrench = plant.applied_body_wrench(x, ActuatorCommand{});
    EXPECT_NEAR(wrench[0], weight, 1e-12 * weight) << p.name;
    EXPECT_LT(wrench.tail<3>().norm(), 1e-12 * weight) << p.name;
    ActuatorCommand hold;
    hold.rotor_thrust_cmd_n = Vector4d::Constant(weight / 4);
    EXPECT_LT(plant.derivative(x, hold, Vector6d::Zero()).norm(), 1e-9) << p.name;
    // Thrust-to-weight above 1, so the vehicle can climb.
    EXPECT_GT(4 * p.actuator.rotor_thrust_max_n, weight) << p.name;
  }
}

TEST(Plant, SpeedModelMotorsLagInSpeedNotInThrust) {
  // ω' = (ω_cmd − ω)/T: after one time constant from rest ω = (1 − e⁻¹) ω_cmd, so the thrust is
  // k_F ω² = (1 − e⁻¹)² f_cmd — not (1 − e⁻¹) f_cmd as a thrust lag would give. RK4 at T/72: 1e-8.
  const VehiclePreset& cf = *find_vehicle_preset("crazyflie2");
  const QuadrotorPlant plant(PlantParams::from_nominal(cf.vehicle, 1, 1, Vector3d::Zero(), cf.actuator));
  PlantVector x = QuadrotorPlant::from_state(VehicleState{}, Vector4d::Zero());
  ActuatorCommand u;
  u.rotor_thrust_cmd_n = Vector4d::Constant(0.1);
  auto f = [&](double, const PlantVector& v) { return plant.derivative(v, u, Vector6d::Zero()); };
  const double T = cf.actuator.motor_time_constant_s;
  for (int k = 0; k < 72; ++k) x = rk4_step(f, k * T / 72, x, T / 72);
  const double s = 1.0 - std::exp(-1.0);
  EXPECT_NEAR(plant.rotor_thrust(x)[0], s * s * 0.1, 1e-8);
}

}  // namespace
}  // namespace quadtrack
