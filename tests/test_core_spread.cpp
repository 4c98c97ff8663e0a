// controller.outer.schedule: spread. The double controller solves the step for instant k + 1 at k from the
// error it predicts for k + 1 and applies it at k + 1 (checked against that computation written out
// densely); the firmware core spreads the same step over the inner updates between, at most one unit of
// work per update, never late when every update is called, and flies a defined fallback when one is not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <qt_core/blob.hpp>

#include "control/cascade.hpp"
#include "control/core_params.hpp"
#include "control/virtual_vehicle.hpp"
#include "control/xy_mpc.hpp"
#include "experiments/compare.hpp"
#include "experiments/controllers.hpp"
#include "experiments/runner.hpp"
#include "io/scenario_loader.hpp"

namespace quadtrack {
namespace {

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

Scenario spread_scenario(const std::string& name) {
  Scenario s = load_scenario(kScenarios + name + ".yaml");
  s.outer.schedule = OuterSchedule::spread;
  return s;
}

struct Draw {
  VehicleState s;
  Setpoint r;
  SetpointPreview preview;
};

Draw draw(std::mt19937_64& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Draw d;
  d.s.position_m = Vector3d(u(gen), u(gen), 1 + u(gen));
  d.s.velocity_mps = Vector3d(u(gen), u(gen), u(gen));
  d.s.euler_rad = Vector3d(0.5 * u(gen), 0.5 * u(gen), 3.0 * u(gen));
  d.s.euler_rate_radps = Vector3d(u(gen), u(gen), u(gen));
  d.r.position_m = Vector3d(u(gen), u(gen), 1 + u(gen));
  d.r.velocity_mps = Vector3d(u(gen), u(gen), u(gen));
  d.r.acceleration_mps2 = 3.0 * Vector3d(u(gen), u(gen), u(gen));
  d.preview.count = QT_CORE_N2;
  d.preview.dt_s = 0.1;
  for (int j = 0; j < QT_CORE_N2; ++j) {
    d.preview.at[static_cast<std::size_t>(j)] = d.r;
    if (j > 0) d.preview.at[static_cast<std::size_t>(j)].acceleration_mps2 = 3.0 * Vector3d(u(gen), u(gen), u(gen));
  }
  return d;
}

/// The unconstrained MPC of eqs. 36–45 written out densely (not the controller's code): H from Ā and
/// B̄(U1d(l)), Q̄ = diag(Q, …, Q, Q + P), u* = −(Hᵀ Q̄ H + R̄)⁻¹ Hᵀ Q̄ Φ x.
Eigen::VectorXd dense_moves(const VehicleParams& v, const OuterParams& p, const Eigen::VectorXd& x,
                            const std::vector<double>& thrust) {
  const int n2 = p.horizon_N2, nu = p.control_horizon_Nu;
  const Eigen::MatrixXd A = xy_error_model_A(p.dt_s);
  const Eigen::MatrixXd P = terminal_weight(p.terminal, A, xy_error_model_B(p.dt_s, v.mass_kg * v.gravity_mps2, v.mass_kg),
                                            p.Q_diag, p.R_diag);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(6 * n2, 2 * nu), Phi(6 * n2, 6), Q = Eigen::MatrixXd::Zero(6 * n2, 6 * n2);
  Eigen::MatrixXd power = Eigen::MatrixXd::Identity(6, 6);
  for (int i = 0; i < n2; ++i) {
    power = A * power;
    Phi.middleRows(6 * i, 6) = power;
    Q.block(6 * i, 6 * i, 6, 6) = p.Q_diag.asDiagonal();
    for (int l = 0; l <= i; ++l) {
      Eigen::MatrixXd a = Eigen::MatrixXd::Identity(6, 6);
      for (int k = 0; k < i - l; ++k) a = A * a;
      H.block(6 * i, 2 * std::min(l, nu - 1), 6, 2) += a * xy_error_model_B(p.dt_s, thrust[static_cast<std::size_t>(l)], v.mass_kg);
    }
  }
  Q.bottomRightCorner(6, 6) += P;
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(2 * nu, 2 * nu);
  for (int j = 0; j < nu; ++j) R.block(2 * j, 2 * j, 2, 2) = p.R_diag.asDiagonal();
  return -(H.transpose() * Q * H + R).ldlt().solve(H.transpose() * Q * Phi * x);
}

// GIVEN the double xy MPC with schedule: spread and random states, setpoints and previews at ten instants
// WHEN it steps
// THEN at the first instant it holds the vehicle's present thrust direction, and at each later one it applies
// what the dense MPC gives for the error predicted one instant earlier: Ā x̃(k) + B̄(U1d(k))(u^c(k) in the
// tilt disk − u_d(k)), with the integrals of that instant's conditional integration, solved with U1d and
// u_d of k + 1 + j from the preview's entry j + 1 (the last entry held beyond it). Tolerance 1e-9: two
// factorisations (LDLT of the controller, LDLT of the dense product here) of a Hessian of condition about
// 1e4 on numbers of order 1, 1e-16 each.
TEST(SpreadSchedule, TheDoubleControllerAppliesAtKPlusOneTheStepSolvedForItsPredictedState) {
  Scenario sc = spread_scenario("paper_helix");
  sc.outer.max_tilt_rad = 0.3;  // some applied moves are clamped, so the prediction's scaling is checked too
  XyMpc outer(sc.vehicle, sc.outer);
  outer.set_spread_ticks(100);
  const OuterParams& p = sc.outer;
  const VehicleParams& v = sc.vehicle;
  std::mt19937_64 gen(5);
  Eigen::Vector2d expected = Eigen::Vector2d::Zero();
  Eigen::Vector2d integral = Eigen::Vector2d::Zero();
  int clamped = 0;
  for (int k = 0; k < 10; ++k) {
    const Draw d = draw(gen);
    const OuterOutput o = outer.update(d.s, d.r, &d.preview);
    ASSERT_TRUE(o.valid) << k;
    if (k == 0) expected = thrust_direction_xy(d.s.euler_rad);
    EXPECT_NEAR(o.u_c.x(), expected.x(), 1e-9) << k;
    EXPECT_NEAR(o.u_c.y(), expected.y(), 1e-9) << k;
    EXPECT_FALSE(o.late) << k;
    // The reference's own bookkeeping: the error at k, the integrals integrated conditionally on the clamp.
    const Eigen::Vector3d e = d.s.position_m - d.r.position_m, ev = d.s.velocity_mps - d.r.velocity_mps;
    Eigen::VectorXd x(6);
    x << e.x(), ev.x(), integral.x(), e.y(), ev.y(), integral.y();
    const bool hold = p.anti_windup_on_limits && o.attitude.clamped;
    clamped += o.attitude.clamped;
    integral.x() = integrate_conditionally(integral.x(), e.x(), p.dt_s, hold);
    integral.y() = integrate_conditionally(integral.y(), e.y(), p.dt_s, hold);
    EXPECT_NEAR(outer.integral().x(), integral.x(), 1e-12) << k;
    const VirtualReference vr = virtual_reference(d.r, v);
    Eigen::Vector2d applied = o.u_c;
    if (applied.norm() > std::sin(p.max_tilt_rad)) applied *= std::sin(p.max_tilt_rad) / applied.norm();
    Eigen::VectorXd predicted =
        xy_error_model_A(p.dt_s) * x + xy_error_model_B(p.dt_s, vr.thrust_n, v.mass_kg) * (applied - Eigen::Vector2d(vr.u_x, vr.u_y));
    predicted[2] = integral.x(), predicted[5] = integral.y();
    std::vector<double> thrust;
    for (int j = 0; j < p.horizon_N2; ++j)
      thrust.push_back(virtual_reference(d.preview.at[static_cast<std::size_t>(std::min(j + 1, p.horizon_N2 - 1))], v).thrust_n);
    const VirtualReference next = virtual_reference(d.preview.at[1], v);
    expected = dense_moves(v, p, predicted, thrust).head<2>() + Eigen::Vector2d(next.u_x, next.u_y);
  }
  EXPECT_GT(clamped, 0) << "the draws should reach the tilt clamp, so that the prediction's scaling is checked";
}

using CoreF = qt_core::Cascade<float, QT_CORE_N2, QT_CORE_NU>;
using CoreD = qt_core::Cascade<double, QT_CORE_N2, QT_CORE_NU>;

template <class S>
qt_core::Params<S, QT_CORE_N2, QT_CORE_NU> loaded(const Scenario& sc) {
  const std::vector<std::uint8_t> blob = core_blob(firmware_core_params(sc));
  qt_core::Params<S, QT_CORE_N2, QT_CORE_NU> p;
  EXPECT_EQ(qt_core::read_blob(blob.data(), blob.size(), p), qt_core::BlobError::ok);
  return p;
}

template <class S>
qt_core::Estimate<S> estimate_of(const VehicleState& s) {
  qt_core::Estimate<S> e;
  e.position_m = s.position_m.cast<S>(), e.velocity_mps = s.velocity_mps.cast<S>();
  e.euler_rad = s.euler_rad.cast<S>(), e.euler_rate_radps = s.euler_rate_radps.cast<S>();
  return e;
}

template <class S>
qt_core::Reference<S, QT_CORE_N2> reference_of(const Draw& d) {
  qt_core::Reference<S, QT_CORE_N2> r;
  r.position_m = d.r.position_m.cast<S>(), r.velocity_mps = d.r.velocity_mps.cast<S>();
  r.acceleration_mps2 = d.r.acceleration_mps2.cast<S>();
  for (int j = 0; j < QT_CORE_N2; ++j)
    r.preview_acceleration_mps2[j] = d.preview.at[static_cast<std::size_t>(j)].acceleration_mps2.cast<S>();
  return r;
}

// GIVEN the float32 core with schedule: spread and the constrained QP at a tilt limit of 0.05 rad and a rate
// limit, where the random draws put every move on its polygon (the QP's worst case)
// WHEN it is updated at every inner period for 40 MPC periods
// THEN no update does more than one unit of the step's work (one QP advance at most), no instant is late,
// and the QPs did real work (iterations seen), so the bound was exercised.
TEST(SpreadSchedule, TheCoreDoesAtMostOneUnitPerUpdateAndIsNeverLate) {
  Scenario sc = spread_scenario("paper_helix");
  sc.outer.tilt_handling = TiltHandling::constrained;
  sc.outer.max_tilt_rad = 0.05;
  sc.outer.max_accel_rate_mps3 = 2.0;
  CoreF core(loaded<float>(sc));
  std::mt19937_64 gen(17);
  const Draw first = draw(gen);
  core.reset(estimate_of<float>(first.s));
  int most_iterations = 0, instants = 0, late = 0, bound = 0;
  for (int k = 0; k < 4000; ++k) {
    const Draw d = draw(gen);
    const long units = core.outer().units_done();
    const long advances = core.outer().qp_advances();
    if (core.outer_due(k * 1000LL) && core.outer().plan().ready) {
      most_iterations = std::max(most_iterations, core.outer().plan().qp_iterations);
      bound += core.outer().plan().tilt_bound;
    }
    const qt_core::Command<float> c = core.update(estimate_of<float>(d.s), reference_of<float>(d), k * 1000LL);
    ASSERT_LE(core.outer().units_done() - units, 1) << k;
    ASSERT_LE(core.outer().qp_advances() - advances, 1) << k;
    instants += (c.flags & qt_core::kOuterUpdated) != 0;
    late += (c.flags & qt_core::kOuterLate) != 0;
  }
  EXPECT_EQ(instants, 40);
  EXPECT_EQ(late, 0);
  EXPECT_GE(bound, 30) << "the draws should hold the first move on the polygon at most instants";
  EXPECT_GE(most_iterations, 6) << "the QPs should have worked (an active set of at least the 2·Nu variables)";
  EXPECT_LE(most_iterations, qt_core::spread_qp_iteration_limit(100, QT_CORE_N2));
}

// GIVEN the core with schedule: spread after one whole MPC period
// WHEN the inner updates of the next period are not called (only the instants are)
// THEN the next instant is flagged late and flies the fallback: the second move of the step applied at the
// instant before, in attitude at the measured yaw (exactly: the same arithmetic); a period with every
// update called after it is on time again.
TEST(SpreadSchedule, AStepThatHasNotEndedFallsBackToThePlanShiftedAndSaysSo) {
  Scenario sc = spread_scenario("paper_helix");
  const qt_core::Params<double, QT_CORE_N2, QT_CORE_NU> params = loaded<double>(sc);
  CoreD core(params);
  std::mt19937_64 gen(23);
  Draw d = draw(gen);
  core.reset(estimate_of<double>(d.s));
  const qt_core::Estimate<double> e = estimate_of<double>(d.s);
  const qt_core::Reference<double, QT_CORE_N2> r = reference_of<double>(d);
  for (int k = 0; k < 100; ++k) core.update(e, r, k * 1000LL);  // period 0, every update
  ASSERT_TRUE(core.outer().plan().ready);
  const Eigen::Vector2d shifted = core.outer().plan().u_c_next;
  qt_core::Command<double> c = core.update(e, r, 100000);  // instant 1: on time
  EXPECT_EQ(c.flags & qt_core::kOuterLate, 0u);
  c = core.update(e, r, 200000);  // instant 2: period 1's updates were not called
  EXPECT_NE(c.flags & qt_core::kOuterLate, 0u);
  EXPECT_NE(c.flags & qt_core::kTiltClamped, 0u) << "a late instant is flagged as bound: its integrals held";
  const qt_core::AttitudeSetpoint<double> a = qt_core::attitude_from_directions(
      shifted.x(), shifted.y(), std::cos(e.euler_rad.z()), std::sin(e.euler_rad.z()), params.outer.sin_max_tilt, false);
  EXPECT_EQ(c.euler_ref_unfiltered_rad.x(), a.roll_rad);
  EXPECT_EQ(c.euler_ref_unfiltered_rad.y(), a.pitch_rad);
  for (int k = 201; k < 300; ++k) core.update(e, r, k * 1000LL);
  c = core.update(e, r, 300000);
  EXPECT_EQ(c.flags & qt_core::kOuterLate, 0u);
}

// GIVEN a scenario with schedule: spread whose MPC period holds too few inner periods for the step's work
// THEN the double controller, export and the blob reader refuse it (naming the key), and accept the period
// just long enough (spread_ticks_ok's edge).
TEST(SpreadSchedule, APeriodTooShortToHoldTheStepIsRefused) {
  const int edge = 2 * qt_core::kSpreadMinQpIterations + 4 + qt_core::spread_setup_units(QT_CORE_N2);
  EXPECT_TRUE(qt_core::spread_ticks_ok(edge, QT_CORE_N2));
  EXPECT_FALSE(qt_core::spread_ticks_ok(edge - 1, QT_CORE_N2));
  Scenario sc = spread_scenario("paper_helix");
  sc.inner.rate_hz = 10.0 * (edge - 1);  // Δt = 0.1 s: edge − 1 inner periods
  try {
    UnderactuatedHinfCascade c(sc.vehicle, sc.inner, sc.outer);
    ADD_FAILURE() << "accepted " << edge - 1 << " inner periods";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("controller.outer.schedule = spread"), std::string::npos) << e.what();
  }
  sc.inner.rate_hz = 500.0;  // 50 inner periods of 2000 us
  ASSERT_GE(50, edge);
  EXPECT_NO_THROW(UnderactuatedHinfCascade(sc.vehicle, sc.inner, sc.outer));
  CoreParams p = firmware_core_params(sc);
  EXPECT_TRUE(p.outer.spread);
  std::vector<std::uint8_t> blob = core_blob(p);
  qt_core::Params<float, QT_CORE_N2, QT_CORE_NU> f;
  EXPECT_EQ(qt_core::read_blob(blob.data(), blob.size(), f), qt_core::BlobError::ok);
  EXPECT_TRUE(f.outer.spread);
  p.inner_period_us = p.outer_period_us / 20;  // 20 < edge: written by hand, past export's check
  blob = core_blob(p);
  EXPECT_EQ(qt_core::read_blob(blob.data(), blob.size(), f), qt_core::BlobError::bad_value);
  Scenario s2 = spread_scenario("paper_helix");
  s2.inner.rate_hz = 200.0;  // 20 inner periods
  try {
    firmware_core_params(s2);
    ADD_FAILURE() << "export accepted 20 inner periods";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("controller.outer.schedule = spread"), std::string::npos) << e.what();
  }
}

// GIVEN the paper's helix and circle and the constrained aggressive circle with schedule: spread
// THEN the float32 core flies them within 1e-4 of the double controller's position ISE, as immediate does
// (CoreF32.PositionIseWithinItsRoundingBudgetOfTheDoubleController, whose budget this is).
TEST(SpreadSchedule, TheFloatCoreFliesWithinItsRoundingBudgetOfTheDoubleController) {
  for (const char* name : {"paper_helix", "paper_circle", "aggressive_circle"}) {
    Scenario sc = spread_scenario(name);
    if (std::string(name) == "aggressive_circle") sc.outer.tilt_handling = TiltHandling::constrained;
    const RunOutput d = run_scenario(with_controller(sc, "underactuated_hinf"), Record::none);
    const RunOutput f = run_scenario(with_controller(sc, "underactuated_hinf_f32"), Record::none);
    ASSERT_EQ(f.sim.status.code, ExitCode::ok) << name;
    const double ise_d = d.metrics.ise[0] + d.metrics.ise[1] + d.metrics.ise[2];
    const double ise_f = f.metrics.ise[0] + f.metrics.ise[1] + f.metrics.ise[2];
    EXPECT_NEAR(ise_f, ise_d, 1e-4 * ise_d) << name;
    EXPECT_NE(ise_f, ise_d) << name << ": bit-identical ISE would mean the float core was not what flew";
  }
}

}  // namespace
}  // namespace quadtrack
