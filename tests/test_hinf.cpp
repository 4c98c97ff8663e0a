// The underactuated nonlinear H∞ inner loop: gains, eq. 25, and the law's behaviour.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "control/controller.hpp"
#include "control/underactuated_hinf.hpp"
#include "model/lagrangian.hpp"
#include "model/plant.hpp"
#include "sim/simulator.hpp"
#include "test_support.hpp"

namespace quadtrack {
namespace {

PartitionedModel hover_model(const VehicleParams& p) { return partitioned_model(VehicleState{}, p); }

// Roots of s³ + a s² + b s + c, sorted by real part.
std::vector<double> cubic_roots_real(double a, double b, double c) {
  Eigen::Matrix3d comp;
  comp << -a, -b, -c, 1, 0, 0, 0, 1, 0;
  const Eigen::Vector3cd ev = comp.eigenvalues();
  std::vector<double> re;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(ev[i].imag()), 1e-9);  // all three poles are real for the paper's weights
    re.push_back(ev[i].real());
  }
  std::sort(re.begin(), re.end());
  return re;
}

TEST(HinfGains, HoverGainsMatchTheTableOfImplementationNotes3) {
  const VehicleParams p;
  const PartitionedModel pm = hover_model(p);
  const HinfGains g = hinf_gains(analytic_hinf_design(HinfWeights{}), pm.I_aa, pm.C_aa);
  // The table is printed to 4 significant figures: compare at that precision.
  EXPECT_NEAR(g.K_D(1, 1), 144.0, 0.05);
  EXPECT_NEAR(g.K_P(1, 1), 3741.5, 0.05);
  EXPECT_NEAR(g.K_I(1, 1), 10000, 0.5);
  EXPECT_NEAR(g.K_D(2, 2), 144.0, 0.05);
  EXPECT_NEAR(g.K_D(3, 3), 85.8, 0.05);
  EXPECT_NEAR(g.K_P(3, 3), 1828.8, 0.05);
  EXPECT_NEAR(g.K_I(3, 3), 4761.9, 0.05);
  EXPECT_NEAR(g.K_D(0, 0), 33.46, 0.005);
  EXPECT_NEAR(g.K_P(0, 0), 109.7, 0.05);
  EXPECT_NEAR(g.K_I(0, 0), 54.1, 0.05);
  // Hover: C_aa = 0 and I_aa diagonal, so the gains are diagonal.
  for (const Matrix4d* k : {&g.K_D, &g.K_P, &g.K_I}) EXPECT_LT((*k - Matrix4d(k->diagonal().asDiagonal())).norm(), 1e-12);

  const std::vector<double> roll = cubic_roots_real(g.K_D(1, 1), g.K_P(1, 1), g.K_I(1, 1));
  EXPECT_NEAR(roll[0], -111.1, 0.05);
  EXPECT_NEAR(roll[1], -29.85, 0.005);
  EXPECT_NEAR(roll[2], -3.02, 0.005);
  const std::vector<double> yaw = cubic_roots_real(g.K_D(3, 3), g.K_P(3, 3), g.K_I(3, 3));
  EXPECT_NEAR(yaw[0], -52.9, 0.05);
  const std::vector<double> z = cubic_roots_real(g.K_D(0, 0), g.K_P(0, 0), g.K_I(0, 0));
  EXPECT_NEAR(z[0], -29.85, 0.005);
  EXPECT_NEAR(z[1], -3.02, 0.005);
  EXPECT_NEAR(z[2], -0.60, 0.005);
}

TEST(HinfGains, GeneralEq27FormulasEqualTheEq28ClosedFormsAtRandomStatesAndWeights) {
  for (int i = 0; i < 300; ++i) {
    HinfWeights w;
    w.omega1 = test::uniform(0.05, 1.0);
    w.omega2 = test::uniform(0.5, 5.0);
    w.omega3 = test::uniform(0.0, 10.0);
    w.omega_u = test::uniform(0.5, 3.0);
    w.gamma = w.omega_u * test::uniform(1.05, 10.0);
    VehicleParams p;
    p.inertia_kgm2 = Vector3d(test::uniform(0.002, 0.01), test::uniform(0.002, 0.01), test::uniform(0.004, 0.02));
    const PartitionedModel pm = partitioned_model(test::random_state(), p);
    const HinfGains a = hinf_gains(analytic_hinf_design(w), pm.I_aa, pm.C_aa);
    const HinfGains b = analytic_eq28_gains(w, pm.I_aa, pm.C_aa);
    // Gains reach ~1e5 (I_aa⁻¹/ωu² with small inertias): compare relative to their size.
    const double scale = 1.0 + b.K_I.norm() + b.K_P.norm();
    EXPECT_LT((a.K_D - b.K_D).norm(), 1e-12 * scale);
    EXPECT_LT((a.K_P - b.K_P).norm(), 1e-12 * scale);
    EXPECT_LT((a.K_I - b.K_I).norm(), 1e-12 * scale);
  }
}

TEST(HinfGains, AnalyticDesignSolvesEq25AndMeetsTheTheoremsConditions) {
  for (int i = 0; i < 100; ++i) {
    HinfWeights w;
    w.omega1 = test::uniform(0.05, 1.0);
    w.omega2 = test::uniform(0.5, 5.0);
    w.omega3 = test::uniform(0.1, 10.0);
    w.omega_u = test::uniform(0.5, 3.0);
    w.gamma = w.omega_u * test::uniform(1.05, 10.0);
    const HinfDesign d = analytic_hinf_design(w);
    // Eq. 25 in 12×12 block form with n_a = 4.
    using M12 = Eigen::Matrix<double, 12, 12>;
    M12 lhs = M12::Zero();
    lhs.block<4, 4>(0, 4) = d.Y;
    lhs.block<4, 4>(0, 8) = d.X;
    lhs.block<4, 4>(4, 0) = d.Y;
    lhs.block<4, 4>(4, 4) = 2 * d.X;
    lhs.block<4, 4>(4, 8) = d.Z + 2 * d.X;
    lhs.block<4, 4>(8, 0) = d.X;
    lhs.block<4, 4>(8, 4) = d.Z + 2 * d.X;
    M12 Q = M12::Zero();
    Q.block<4, 4>(0, 0) = w.omega1 * w.omega1 * Matrix4d::Identity();
    Q.block<4, 4>(4, 4) = w.omega2 * w.omega2 * Matrix4d::Identity();
    Q.block<4, 4>(8, 8) = w.omega3 * w.omega3 * Matrix4d::Identity();
    Eigen::Matrix<double, 4, 12> T;
    T << d.T1, d.T2, d.T3;
    const M12 residual = lhs + Q + T.transpose() * T / (w.gamma * w.gamma) - T.transpose() * d.R_inverse * T;
    EXPECT_LT(residual.norm(), 1e-9 * (1.0 + Q.norm()));
    // X, Y > 0 always; Z > 0 and Z − X Y⁻¹ X + 2X > 0 whenever s > 2 ω1.
    const double s = std::sqrt(w.omega2 * w.omega2 + 2 * w.omega1 * w.omega3);
    EXPECT_GT(d.X(0, 0), 0);
    EXPECT_GT(d.Y(0, 0), 0);
    if (s > 2 * w.omega1) {
      EXPECT_GT(d.Z(0, 0), 0);
      EXPECT_GT((d.Z - d.X * d.Y.inverse() * d.X + 2 * d.X)(0, 0), 0);
    }
  }
}

TEST(HinfGains, GammaCancelsFromTheGainsAndOmega3ZeroRemovesIntegralAction) {
  const PartitionedModel pm = partitioned_model(test::random_state(), VehicleParams{});
  HinfWeights w;
  w.gamma = 1.6;
  const HinfGains a = hinf_gains(analytic_hinf_design(w), pm.I_aa, pm.C_aa);
  w.gamma = 50.0;
  const HinfGains b = hinf_gains(analytic_hinf_design(w), pm.I_aa, pm.C_aa);
  EXPECT_LT((a.K_P - b.K_P).norm(), 1e-10 * a.K_P.norm());
  w.omega3 = 0.0;
  const HinfGains c = hinf_gains(analytic_hinf_design(w), pm.I_aa, pm.C_aa);
  EXPECT_EQ(c.K_I.norm(), 0.0);
  EXPECT_THROW(analytic_hinf_design(HinfWeights{0.1, 3, 9, 1.5, 1.5}), std::invalid_argument);  // γ ≤ ωu
}

TEST(InnerLoop, ZeroErrorAtHoverCommandsTheWeightAndNoTorque) {
  const VehicleParams p;
  UnderactuatedHinf inner(p, InnerParams{});
  VehicleState s;
  s.position_m = Vector3d(0, 0, 2);
  s.euler_rad = Vector3d(0, 0, 0.4);
  ActiveReference r;
  r.q << 2, 0, 0, 0.4;
  const InnerOutput out = inner.update(s, r, 1e-3);
  EXPECT_NEAR(out.gamma_a[0], p.mass_kg * p.gravity_mps2, 1e-12);
  EXPECT_LT(out.gamma_a.tail<3>().norm(), 1e-15);
}

TEST(InnerLoop, YawErrorIsWrappedSoTheShortWayRoundIsTaken) {
  UnderactuatedHinf inner(VehicleParams{}, InnerParams{});
  VehicleState s;
  s.euler_rad = Vector3d(0, 0, 3.1);
  ActiveReference r;
  r.q << 0, 0, 0, -3.1;  // 0.083 rad away across ±π, not 6.2 rad
  const InnerOutput out = inner.update(s, r, 1e-3);
  EXPECT_NEAR(out.error[3], 6.2 - 2 * 3.141592653589793, 1e-12);
  EXPECT_GT(out.gamma_a[3], -1.0);  // a small torque, not a full turn's worth
}

// Inner loop alone on the nominal rigid body with a sustained moment and force on the active DOF.
Vector4d settled_error(double omega3) {
  const VehicleParams p;
  InnerParams ip;
  ip.weights.omega3 = omega3;
  UnderactuatedHinf inner(p, ip);
  ActuatorParams a;
  a.thrust_max_n = 50;
  a.torque_max_nm = Vector3d(5, 5, 5);
  const QuadrotorPlant plant(PlantParams::from_nominal(p, 1.0, 1.0, Vector3d::Zero(), a));
  VehicleState s0;
  s0.position_m = Vector3d(0, 0, 1);
  PlantVector x = QuadrotorPlant::from_state(s0, Vector4d::Zero());
  ActiveReference r;
  r.q << 1, 0, 0, 0;
  Vector6d d;
  d << 0, 0, -1.0, 0.2, -0.2, 0.2;  // A_z = −1 N and 0.2 N·m about each body axis
  Vector4d err = Vector4d::Zero();
  for (int k = 0; k < 10000; ++k) {  // 10 s at 1 kHz
    const VehicleState s = QuadrotorPlant::observe(x);
    const InnerOutput o = inner.update(s, r, 1e-3);
    err = o.error;
    const ActuatorCommand u = plant.actuator().command(body_command_from_generalized(o.gamma_a, s.euler_rad), s.euler_rad);
    auto f = [&](double, const PlantVector& v) { return plant.derivative(v, u, d); };
    x = rk4_step(f, k * 1e-3, x, 1e-3);
  }
  return err;
}

TEST(InnerLoop, IntegralActionRemovesAStepDisturbanceAndOmega3ZeroDoesNot) {
  const Vector4d with = settled_error(9.0);
  // Slowest pole −0.60 rad/s (z): after 10 s the residual is e^{−6} of an initial offset of ~0.05 m.
  EXPECT_LT(std::abs(with[0]), 5e-4);
  EXPECT_LT(with.tail<3>().cwiseAbs().maxCoeff(), 1e-5);
  const Vector4d without = settled_error(0.0);
  // Without integral action the offsets are e = d/(I K_P): z: −1/(m·18.0) = −0.075 m;
  // angles: 0.2·ωu²·ω1/ω2 = 0.015 rad (the coupling through W moves them by a few percent).
  EXPECT_NEAR(without[0], -1.0 / (0.74 * 30.0 / (0.74 * 2.25)), 2e-3);
  EXPECT_NEAR(without[1], 0.015, 1e-3);
  EXPECT_NEAR(without[2], -0.015, 1e-3);
  EXPECT_NEAR(without[3], 0.015, 1e-3);
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

TEST(InnerLoop, ControlAccelerationEqualsTheEq27GainFormula) {
  // The update regroups eq. 27 to avoid forming K_D, K_P, K_I; both must give the same q̈_c.
  const VehicleParams p;
  for (int i = 0; i < 100; ++i) {
    InnerParams ip;
    ip.weights.omega3 = test::uniform(0, 10);
    UnderactuatedHinf inner(p, ip);
    const VehicleState s = test::random_state();
    ActiveReference r;
    r.q = Vector4d::Random();
    r.q_dot = Vector4d::Random();
    r.q_ddot = Vector4d::Random();
    inner.update(s, r, 0.01);  // builds up an integral
    const Vector4d integral = inner.error_integral();
    const InnerOutput out = inner.update(s, r, 0.01);
    const PartitionedModel pm = partitioned_model(s, p);
    const HinfGains k = hinf_gains(inner.design(), pm.I_aa, pm.C_aa);
    Vector4d q, qd;
    q << s.position_m.z(), s.euler_rad;
    qd << s.velocity_mps.z(), s.euler_rate_radps;
    const Vector4d expected = r.q_ddot - k.K_D * (qd - r.q_dot) - k.K_P * out.error - k.K_I * integral;
    EXPECT_LT((out.q_ddot_c - expected).norm(), 1e-10 * (1 + expected.norm()));
  }
}

}  // namespace
}  // namespace quadtrack
