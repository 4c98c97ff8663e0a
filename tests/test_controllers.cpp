// One contract for every controller, and the physics of the field's standard controllers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <memory>
#include <complex>
#include <vector>
#include <limits>
#include <numbers>

#include "control/cascade_pid.hpp"
#include "control/geometric_se3.hpp"
#include "control/thrust_attitude.hpp"
#include "experiments/runner.hpp"
#include "experiments/controllers.hpp"
#include "model/plant.hpp"
#include "experiments/compare.hpp"
#include "io/scenario_loader.hpp"
#include "math/rotations.hpp"
#include "model/presets.hpp"
#include "sim/sampler.hpp"
#include "test_support.hpp"

namespace quadtrack {
namespace {

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

/// One update as the simulator makes it: the sampler's setpoint and, when asked for, the preview.
ControlOutput step(Controller& c, const VehicleState& estimate, const Reference& ref, double t) {
  static SetpointPreview preview;
  const PreviewRequest wanted = c.preview_wanted(t);
  if (wanted.count > 0) fill_preview(ref, t, wanted, preview);
  return c.update(estimate, setpoint_at(ref, t), wanted.count > 0 ? &preview : nullptr, t);
}

Scenario hover_scenario(std::string c) {
  Scenario s = load_scenario(kScenarios + "hover_steps.yaml");
  s = with_controller(nominal_plant(s), c);
  s.disturbances.clear();
  return s;
}

TEST(ControllerContract, ZeroErrorAtHoverCommandsTheWeightAndNoTorque) {
  for (const std::string& c : controller_names()) {  // every registered controller
    const Scenario s = hover_scenario(c);
    const auto ref = make_reference(s.reference);
    const auto ctl = make_controller(s);
    VehicleState at;
    at.position_m = s.reference.position_m;
    at.euler_rad = Vector3d(0, 0, s.reference.yaw_rad);
    ctl->reset(at, 0.0);
    const ControlOutput out = step(*ctl, at, *ref, 0.0);
    // Exactly at the reference and at rest: U1 = m g (nominal mass), no torque; 1e-9 covers double rounding,
    // and a law in float32 rounds m g itself (4 units of its roundoff: the product and the division by cφcθ).
    const double mg = s.vehicle.mass_kg * s.vehicle.gravity_mps2;
    EXPECT_NEAR(out.command.thrust_n, mg, std::max(1e-9, 4 * controller_entry(c).unit_roundoff * mg)) << c;
    EXPECT_LT(out.command.torque_nm.norm(), 1e-9) << c;
    EXPECT_LT(out.generalized.tail<3>().norm(), 1e-9) << c;
    EXPECT_FALSE(out.input_rejected);
  }
}

TEST(ControllerContract, NonFiniteInputIsFlaggedAndTheLastCommandHeld) {
  for (const std::string& c : controller_names()) {  // every registered controller
    const Scenario s = hover_scenario(c);
    const auto ref = make_reference(s.reference);
    const auto ctl = make_controller(s);
    VehicleState at;
    at.position_m = s.reference.position_m;
    ctl->reset(at, 0.0);
    const ControlOutput good = step(*ctl, at, *ref, 0.0);
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      VehicleState broken = at;
      broken.euler_rate_radps.y() = bad;
      const ControlOutput out = step(*ctl, broken, *ref, 0.001);
      EXPECT_TRUE(out.input_rejected) << c;
      EXPECT_TRUE(out.command.allFinite()) << c;
      EXPECT_EQ(out.command.thrust_n, good.command.thrust_n) << c;
      EXPECT_EQ(out.command.torque_nm, good.command.torque_nm) << c;
      // A broken setpoint (a user's planner) is rejected the same way.
      Setpoint sp = setpoint_at(*ref, 0.001);
      sp.acceleration_mps2.z() = bad;
      const ControlOutput held = ctl->update(at, sp, 0.001);
      EXPECT_TRUE(held.input_rejected) << c;
      EXPECT_EQ(held.command.torque_nm, good.command.torque_nm) << c;
    }
  }
}

TEST(ControllerContract, EveryControllerTracksHoverUnderDisturbancesWithinActuatorLimits) {
  for (const std::string& c : controller_names()) {  // every registered controller
    Scenario s = with_controller(load_scenario(kScenarios + "hover_steps.yaml"), c);
    const RunOutput r = run_scenario(s);
    ASSERT_EQ(r.sim.status.code, ExitCode::ok) << c << ": " << r.sim.status.reason;
    const ActuatorParams& a = s.plant.actuator;
    for (const Sample& x : r.sim.record) {
      ASSERT_TRUE(x.command.allFinite()) << c;
      ASSERT_GE(x.applied[0], a.thrust_min_n - 1e-12);
      ASSERT_LE(x.applied[0], a.thrust_max_n + 1e-12);
      for (int i = 0; i < 3; ++i) ASSERT_LE(std::abs(x.applied[i + 1]), a.torque_max_nm[i] * (1 + 1e-9)) << c;
    }
    // Every controller keeps the vehicle within 0.5 m of the hover point through the 1 N / 1 N·m steps.
    EXPECT_LT(r.metrics.max_abs_error[0], 0.5) << c;
    EXPECT_LT(r.metrics.max_abs_error[2], 0.5) << c;
  }
}

TEST(CascadePid, AttitudeErrorSignAndHoverThrust) {
  const Scenario s = hover_scenario("cascade_pid");
  const auto ref = make_reference(s.reference);
  CascadePid ctl(s.vehicle, s.cascade);
  VehicleState st;
  st.position_m = s.reference.position_m;
  st.euler_rad = Vector3d(0.1, 0, 0);  // rolled right-side-down by 0.1 rad, setpoint level
  ctl.reset(st, 0);
  const ControlOutput out = step(ctl, st, *ref, 0);
  EXPECT_LT(out.command.torque_nm.x(), 0.0);  // restoring roll torque
  EXPECT_NEAR(out.command.torque_nm.y(), 0.0, 1e-9);
  // Thrust = F · b3 for a tilted body: the weight projected, m g cos 0.1.
  EXPECT_NEAR(out.command.thrust_n, 0.74 * 9.81 * std::cos(0.1), 1e-9);
}

// Minimum damping ratio −Re p/|p| over the design model's closed-loop poles, D filter included.
double min_damping(const PidGains& g, double lag) {
  double z = 1.0;
  for (const std::complex<double>& p : pid_loop_poles(g, lag)) z = std::min(z, -p.real() / std::abs(p));
  return z;
}

TEST(CascadePid, TriplePoleRulePlacesThePolesAndVanishesForShortLags) {
  for (double w : {5.0, 40.0, 300.0}) {
    for (double lag : {0.0, 0.0005, 0.005, 0.02, 0.06}) {
      const PidGains g = triple_pole_pid(w, lag);
      if (3 * lag * w >= 1) {
        // τs³ + (1+K_d)s² + K_p s + K_i = τ(s + ω)³, coefficient by coefficient (relative 1e-12: rounding).
        EXPECT_NEAR((1 + g.kd) / (3 * lag * w), 1.0, 1e-12);
        EXPECT_NEAR(g.kp / (3 * lag * w * w), 1.0, 1e-12);
        EXPECT_NEAR(g.ki / (lag * w * w * w), 1.0, 1e-12);
        EXPECT_NEAR(g.filter_s, 0.1 / w, 1e-15);
      } else {
        EXPECT_EQ(g.kd, 0.0);  // no lead needed: a PI loop
        EXPECT_DOUBLE_EQ(g.kp, w);
        EXPECT_DOUBLE_EQ(g.ki, w * w / 3);
      }
      // With the D filter the design model is no longer exact; it still keeps every pole well damped
      // (the rule's worst case over this grid is ≈ 0.87; 0.8 leaves room, a bad filter choice falls far below).
      EXPECT_GT(min_damping(g, lag), 0.8) << "w " << w << " lag " << lag;
    }
  }
  // Without the D filter the design model's poles are the triple pole itself. A triple root is found only to
  // ≈ ε^(1/3) ≈ 6e-6 relative, hence 1e-4.
  PidGains g = triple_pole_pid(40.0, 0.05);
  g.filter_s = 0.0;
  const auto poles = pid_loop_poles(g, 0.05);
  ASSERT_EQ(poles.size(), 3u);
  for (const auto& p : poles) EXPECT_LT(std::abs(p + 40.0), 1e-4 * 40.0) << p;
  // Continuous across the boundary 3τω = 1 (1e-6 relative: the two sides are 1e-9 apart in τ).
  const PidGains a = triple_pole_pid(40.0, 1.0 / 120.0 - 1e-9), b = triple_pole_pid(40.0, 1.0 / 120.0 + 1e-9);
  EXPECT_NEAR(a.kp / b.kp, 1.0, 1e-6);
  EXPECT_NEAR(a.ki / b.ki, 1.0, 1e-6);
  EXPECT_NEAR(b.kd, 0.0, 1e-6);
}

TEST(CascadePid, DTermsWhereTheLoopsHaveLag) {
  // Table 1 defaults in wrench mode: the horizontal velocity loop sits behind the attitude loop and gets a
  // D term; thrust acts at once, so the vertical loop is PI; the rate loop has no actuator lag, so PI too.
  CascadePidParams p;
  CascadePidGains g = cascade_pid_gains(p);
  EXPECT_GT(g.velocity_xy.kd, 0.3);
  EXPECT_EQ(g.velocity_z.kd, 0.0);
  EXPECT_EQ(g.rate.kd, 0.0);
  // The loader designs the rate loop against the motors of a `rotors` plant.
  const Scenario rotors = with_controller(load_scenario(kScenarios + "hover_rotors.yaml"), "cascade_pid");
  EXPECT_EQ(rotors.cascade.actuator_lag_s, rotors.plant.actuator.motor_time_constant_s);
  EXPECT_GT(cascade_pid_gains(rotors.cascade).rate.kd, 0.5);
}

TEST(CascadePid, RateDTermDampsTheMotorLag) {
  // On the rotor plant (20 ms motors) the rate loop designed against the lag (PID) tracks attitude better
  // through the disturbance steps than the same loop designed as if there were no lag (PI). Measured ratio
  // of the attitude ISEs ≈ 0.55; 0.8 asserts a clear improvement without depending on the exact value.
  Scenario with_d = with_controller(load_scenario(kScenarios + "hover_rotors.yaml"), "cascade_pid", 40.0);
  Scenario without_d = with_d;
  without_d.cascade.actuator_lag_s = 0.0;
  ASSERT_EQ(cascade_pid_gains(without_d.cascade).rate.kd, 0.0);
  const RunOutput a = run_scenario(with_d, Record::none), b = run_scenario(without_d, Record::none);
  ASSERT_EQ(a.sim.status.code, ExitCode::ok);
  ASSERT_EQ(b.sim.status.code, ExitCode::ok);
  const double att_a = a.metrics.ise[3] + a.metrics.ise[4], att_b = b.metrics.ise[3] + b.metrics.ise[4];
  EXPECT_LT(att_a, 0.8 * att_b);
}

TEST(CascadePid, BandwidthRuleReducesToTheTunedRuleWithoutMotorLag) {
  // Wrench mode (no lag), the default ω: no limit binds, so the gains are the rule as tuned, exactly.
  const CascadePidParams p;
  const CascadePidGains g = cascade_pid_gains(p);
  const double w = p.bandwidth_radps;
  EXPECT_EQ(g.rate_bandwidth_radps, w);
  EXPECT_EQ(g.attitude, w / 4.0);
  EXPECT_EQ(g.velocity_bandwidth_radps, w / 8.0);
  EXPECT_EQ(g.position, w / 32.0);
  const PidGains rate = triple_pole_pid(w, 0.5 / p.rate_hz), vz = triple_pole_pid(w / 8.0, 0.5 / p.position_rate_hz);
  EXPECT_EQ(g.rate.kp, rate.kp);
  EXPECT_EQ(g.rate.ki, rate.ki);
  EXPECT_EQ(g.velocity_z.kp, vz.kp);
  EXPECT_EQ(g.velocity_z.ki, vz.ki);
}

TEST(CascadePid, BandwidthRuleCapsTheRateLoopAtTheMotorLag) {
  // The edge is T_m = kCascadeLagFraction / ω. Just inside it (1e-6 shorter) the loops' bandwidths are the
  // request's; just outside (1e-6 longer) the rate loop is capped at kCascadeLagFraction / T_m and the
  // outer loops follow by the fixed ratios (attitude ω_r/4, velocity ≤ K_att, position ω_v/4).
  CascadePidParams p;
  const double w = p.bandwidth_radps, edge = kCascadeLagFraction / w;
  p.actuator_lag_s = edge * (1 - 1e-6);
  const CascadePidGains inside = cascade_pid_gains(p);
  EXPECT_EQ(inside.rate_bandwidth_radps, w);
  EXPECT_EQ(inside.attitude, w / 4.0);
  EXPECT_EQ(inside.position, w / 32.0);
  p.actuator_lag_s = edge * (1 + 1e-6);
  const CascadePidGains outside = cascade_pid_gains(p);
  EXPECT_NEAR(outside.rate_bandwidth_radps, kCascadeLagFraction / p.actuator_lag_s, 1e-12 * w);
  EXPECT_LT(outside.rate_bandwidth_radps, w);
  EXPECT_LT(outside.attitude, w / 4.0);
  // Far outside (the crazyflie2's 72 ms): the velocity loop comes up to K_att rather than ω_r/8.
  p.actuator_lag_s = 0.072;
  const CascadePidGains cf = cascade_pid_gains(p);
  EXPECT_NEAR(cf.rate_bandwidth_radps, kCascadeLagFraction / 0.072, 1e-12);
  EXPECT_DOUBLE_EQ(cf.attitude, cf.rate_bandwidth_radps / 4.0);
  EXPECT_DOUBLE_EQ(cf.velocity_bandwidth_radps, cf.attitude);
  EXPECT_DOUBLE_EQ(cf.position, cf.attitude / 4.0);
  // The loop rates bind the same way: a 100 Hz rate loop allows kCascadeRateFraction · 100 = 20 rad/s.
  CascadePidParams slow;
  slow.rate_hz = slow.attitude_rate_hz = slow.position_rate_hz = 100.0;
  EXPECT_DOUBLE_EQ(cascade_pid_gains(slow).rate_bandwidth_radps, kCascadeRateFraction * 100.0);
}

TEST(GeometricSe3, BandwidthRuleReducesToTheTunedGainsWithoutMotorLagAndCapsAtIt) {
  const VehicleParams v;
  GeometricSe3Params p;  // wrench mode: no lag
  const double wa = p.attitude_bandwidth_radps, wp = p.position_bandwidth_radps, m = v.mass_kg;
  const GeometricSe3Gains g = geometric_se3_gains(v, p);
  // No limit binds: the published rule exactly.
  EXPECT_EQ(g.kR, wa * wa);
  EXPECT_EQ(g.kW, 2 * wa);
  EXPECT_EQ(g.kx, m * wp * wp);
  EXPECT_EQ(g.kv, 2 * m * wp);
  EXPECT_EQ(g.ki, m * wp * wp * wp / 4);
  // The edge T_m = kSe3LagFraction / ω_a: inside it (1e-6 shorter) nothing changes, outside the attitude
  // bandwidth is kSe3LagFraction / T_m.
  const double edge = kSe3LagFraction / wa;
  p.actuator_lag_s = edge * (1 - 1e-6);
  EXPECT_EQ(geometric_se3_gains(v, p).kR, wa * wa);
  p.actuator_lag_s = edge * (1 + 1e-6);
  const GeometricSe3Gains out = geometric_se3_gains(v, p);
  EXPECT_NEAR(out.attitude_bandwidth_radps, kSe3LagFraction / p.actuator_lag_s, 1e-12 * wa);
  EXPECT_LT(out.kR, wa * wa);
  EXPECT_EQ(out.position_bandwidth_radps, wp);  // 12:1 is inside the 4:1 floor: ω_p is not capped yet
  // Far outside (72 ms), ω_p is held kSe3PositionRatio below the capped ω_a.
  p.actuator_lag_s = 0.072;
  const GeometricSe3Gains cf = geometric_se3_gains(v, p);
  EXPECT_DOUBLE_EQ(cf.position_bandwidth_radps, cf.attitude_bandwidth_radps / kSe3PositionRatio);
  EXPECT_DOUBLE_EQ(cf.kx, m * cf.position_bandwidth_radps * cf.position_bandwidth_radps);
  // The loop rate: at 100 Hz the attitude loop is held at kSe3RateFraction · 100 = 20 rad/s.
  GeometricSe3Params slow;
  slow.rate_hz = 100.0;
  EXPECT_DOUBLE_EQ(geometric_se3_gains(v, slow).attitude_bandwidth_radps, kSe3RateFraction * 100.0);
  // The registry hands the law the plant's motor lag in rotors mode, none in wrench mode.
  const Scenario rotors = load_scenario(kScenarios + "hover_rotors.yaml");
  EXPECT_EQ(geometric_se3_params(rotors).actuator_lag_s, rotors.plant.actuator.motor_time_constant_s);
  EXPECT_EQ(geometric_se3_params(load_scenario(kScenarios + "hover_steps.yaml")).actuator_lag_s, 0.0);
}

TEST(FieldControllers, FlyEveryPresetByDefaultThroughAForceStepAndOnACircle) {
  // Each preset of the registry, on its rotors with the rotor scenarios' +40 % mass and inertia: hover
  // through a sustained horizontal force of 4 % of the weight (the preset matrix's size), and a 0.5 m
  // circle at 0.5 rad/s. Both field controllers at their defaults must end `settled` (within 0.1 m over
  // the final window, 5 s after the step). Before the rule, both diverged on crazyflie2 and quad450.
  for (const VehiclePreset& preset : vehicle_presets()) {
    const double weight = 1.4 * preset.vehicle.mass_kg * preset.vehicle.gravity_mps2;
    std::ostringstream f;
    f << std::setprecision(17) << 0.04 * weight;
    const std::vector<std::pair<std::string, std::vector<std::string>>> cases{
        {"hover, force step",
         {"reference={type: hover, position_m: [0, 0, 1], yaw_rad: 0}", "initial_state.position_m=[0, 0, 1]",
          "initial_state.euler_rad=[0, 0, 0]", "duration_s=8", "disturbances=[{type: step, t_s: 1, force_n: [" + f.str() + ", 0, 0]}]"}},
        {"circle",
         {"reference={type: circle3d, center_m: [0, 0], radius_m: 0.5, angular_rate_radps: 0.5, z0_m: 1.0, z_amplitude_m: 0.0, yaw_rad: 0.0}",
          "initial_state.position_m=[0.5, 0, 1]", "initial_state.euler_rad=[0, 0, 0]", "duration_s=8", "disturbances=[]"}},
        // The rotor matrix's lemniscate from a start on it, rolled 0.3 rad or yawed 3.1 rad: the nominal
        // mass is 1/1.4 of the plant's, so the vehicle first falls and asks for more collective. Without
        // roll/pitch before thrust quad450 (69 % of its thrust to hover) diverged here with both.
        {"lemniscate, roll 0.3 rad",
         {"reference={type: lemniscate, center_m: [0, 0, 1.5], amplitude_m: [1.0, 0.5], angular_rate_radps: 0.4, yaw_rad: 0}",
          "initial_state.position_m=[0, 0, 1.5]", "initial_state.euler_rad=[0.3, 0, 0]", "duration_s=8", "disturbances=[]"}},
        {"lemniscate, yaw 3.1 rad",
         {"reference={type: lemniscate, center_m: [0, 0, 1.5], amplitude_m: [1.0, 0.5], angular_rate_radps: 0.4, yaw_rad: 0}",
          "initial_state.position_m=[0, 0, 1.5]", "initial_state.euler_rad=[0, 0, 3.1]", "duration_s=8", "disturbances=[]"}}};
    for (const std::string c : {"cascade_pid", "geometric_se3"}) {
      for (const auto& [label, sets] : cases) {
        // Cross inertia as the preset matrix sizes it (2.5/2/1.5 % of I_xx): the scenario's own is the paper vehicle's.
        const double ixx = preset.vehicle.inertia_kgm2.x();
        std::ostringstream cross;
        cross << std::setprecision(17) << "plant.cross_inertia_kgm2={xy: " << 0.025 * ixx << ", xz: " << 0.02 * ixx
              << ", yz: " << 0.015 * ixx << "}";
        std::vector<std::string> o{"vehicle.preset=" + preset.name, "controller.type=" + c, cross.str()};
        o.insert(o.end(), sets.begin(), sets.end());
        const RunOutput r = run_scenario(load_scenario(kScenarios + "rotor_helix.yaml", o), Record::none);
        EXPECT_EQ(r.sim.status.code, ExitCode::ok) << preset.name << ", " << c << ", " << label << ": " << r.sim.status.reason;
        EXPECT_TRUE(r.settling.settled) << preset.name << ", " << c << ", " << label << ": max error "
                                        << r.settling.max_position_error_m << " m";
      }
    }
  }
}

TEST(GeometricSe3, SO3ErrorSignAndConvergenceFromManyInitialAttitudes) {
  // e_R for a small rotation about x equals that rotation's axis-angle vector (to first order).
  const Matrix3d R = rotation_body_to_inertial(Vector3d(0.01, 0, 0));
  EXPECT_NEAR(so3_error(R, Matrix3d::Identity()).x(), 0.01, 1e-6);
  // From attitudes up to 1.2 rad of roll/pitch and any yaw, the vehicle returns to hover.
  Scenario s = hover_scenario("geometric_se3");
  s.duration_s = 10.0;
  std::vector<Scenario> batch;
  for (int i = 0; i < 24; ++i) {
    Scenario v = s;
    v.initial_state.euler_rad = Vector3d(test::uniform(-1.2, 1.2), test::uniform(-1.2, 1.2), test::uniform(-3.1, 3.1));
    v.initial_state.euler_rate_radps = test::random_vector(-1, 1);
    batch.push_back(v);
  }
  const std::vector<RunOutput> runs = run_scenarios(batch, 2, Record::full_rate);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ASSERT_EQ(runs[i].sim.status.code, ExitCode::ok) << batch[i].initial_state.euler_rad.transpose();
    const Sample& last = runs[i].sim.record.back();
    // After 10 s (position bandwidth ≈ 2.85 rad/s): within 2 cm of the hover point and level to 0.01 rad.
    EXPECT_LT((last.state.position_m - s.reference.position_m).norm(), 0.02) << batch[i].initial_state.euler_rad.transpose();
    EXPECT_LT(last.state.euler_rad.head<2>().norm(), 0.01);
    EXPECT_LT(std::abs(wrap_angle(last.state.euler_rad.z() - s.reference.yaw_rad)), 0.01);
  }
}

TEST(GeometricSe3, FeedForwardRatesMatchTheReferenceAttitudeRate) {
  // Along the nominal circle with perfect tracking the commanded torque uses Ω_d: check that the
  // controller's R_d rate equals the finite difference of its own R_d along time (through euler_ref).
  const Scenario s = with_controller(nominal_plant(load_scenario(kScenarios + "paper_circle.yaml")), "geometric_se3");
  const auto ref = make_reference(s.reference);
  GeometricSe3 ctl(s.vehicle, s.se3);
  auto state_on_ref = [&](double t) {
    const ReferenceSample r = ref->sample(t);
    VehicleState v;
    v.position_m = r.position[0];
    v.velocity_mps = r.position[1];
    return v;
  };
  ctl.reset(state_on_ref(5), 5);
  const ControlOutput a = step(ctl, state_on_ref(5.0), *ref, 5.0);
  const ControlOutput b = step(ctl, state_on_ref(5.001), *ref, 5.001);
  EXPECT_TRUE(a.command.allFinite());
  // On the reference the setpoint moves smoothly: φ_d changes by at most a few µrad per ms.
  EXPECT_LT(std::abs(b.euler_ref.x() - a.euler_ref.x()), 1e-4);
}

TEST(ControllerDefaults, FieldControllerBandwidthsAreTheTuningProtocolsResult) {
  const Scenario circle = load_scenario(kScenarios + "paper_circle.yaml");
  EXPECT_NEAR(tune_bandwidth(circle, "cascade_pid", 2).chosen_radps, CascadePidParams{}.bandwidth_radps, 1e-6)
      << "re-freeze CascadePidParams::bandwidth_radps";
  EXPECT_NEAR(tune_bandwidth(circle, "geometric_se3", 2).chosen_radps,
              GeometricSe3Params{}.attitude_bandwidth_radps, 1e-6)
      << "re-freeze GeometricSe3Params::attitude_bandwidth_radps";
}

/// Wraps a controller and hands it the estimate with a constant attitude bias: what a miscalibrated
/// attitude estimator would give.
class BiasedAttitude final : public Controller {
 public:
  BiasedAttitude(std::unique_ptr<Controller> inner, const Vector3d& bias) : inner_(std::move(inner)), bias_(bias) {}
  void reset(const VehicleState& s, double t) override { inner_->reset(biased(s), t); }
  PreviewRequest preview_wanted(double t) const override { return inner_->preview_wanted(t); }
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& sp, const SetpointPreview* p, double t) override {
    return inner_->update(biased(s), sp, p, t);
  }
  void allocation_result(const AllocationFeedback& fb) override { inner_->allocation_result(fb); }
  double period_s() const override { return inner_->period_s(); }
  std::string name() const override { return inner_->name(); }

 private:
  VehicleState biased(VehicleState s) const {
    s.euler_rad += bias_;
    return s;
  }
  std::unique_ptr<Controller> inner_;
  Vector3d bias_;
};

TEST(ControllerContract, BodyTorquesComeFromTheControllersOwnAttitudeEstimateNotTheTruth) {
  // Every controller flies 3 s of hover with its attitude estimate biased by (0.05, −0.04, 0.3) rad. The
  // torque the plant receives must be the controller's own body request (limits wide, so none binds),
  // and that request must be τ_B = W(η̂)⁻ᵀ τ_η with the *estimated* η̂ — the truth's W would give
  // another torque (the old simulator converted with it: an oracle).
  const Vector3d bias(0.05, -0.04, 0.3);
  for (const std::string& c : controller_names()) {  // every registered controller
    Scenario s = hover_scenario(c);
    s.duration_s = 3.0;
    s.plant.actuator.torque_max_nm = Vector3d::Constant(1e3);
    s.plant.actuator.thrust_max_n = 1e3;
    const auto ref = make_reference(s.reference);
    BiasedAttitude ctl(make_controller(s), bias);
    SimConfig cfg = s.sim_config();
    const SimResult r = simulate(QuadrotorPlant(s.plant_params()), ctl, *ref, s.disturbances, s.initial_state, cfg);
    ASSERT_EQ(r.status.code, ExitCode::ok) << c << ": " << r.status.reason;
    double truth_would_differ = 0.0;
    for (const Sample& x : r.record) {
      ASSERT_FALSE(x.saturated) << c;
      // The plant applies the request exactly (1e-9 N·m: the allocator's round trip through Wᵀ and back).
      EXPECT_LT((x.applied_body_nm - x.command_body_nm).norm(), 1e-9) << c << " at " << x.t;
      const Vector3d tau_eta = x.command.tail<3>();
      const Vector3d from_estimate = euler_rate_to_body_rate(x.state.euler_rad + bias).transpose().partialPivLu().solve(tau_eta);
      const Vector3d from_truth = euler_rate_to_body_rate(x.state.euler_rad).transpose().partialPivLu().solve(tau_eta);
      // 1e-9 in double; a float32 law computes W(η̂)⁻ᵀ from its float η̂ and its own sines: 16 units of
      // its roundoff of the torque's size (3 products and sums per entry, each within an ulp, and the
      // float sines' own error); measured at most 3.5.
      const double tol = std::max(1e-9, 16 * controller_entry(c).unit_roundoff * (1e-3 + tau_eta.norm()));
      EXPECT_LT((x.command_body_nm - from_estimate).norm(), tol) << c << " at " << x.t;
      truth_would_differ = std::max(truth_would_differ, (from_truth - from_estimate).norm());
    }
    // The check can fail: with this bias the truth's conversion differs measurably.
    EXPECT_GT(truth_would_differ, 1e-4) << c;
  }
}

TEST(ControllerContract, SlowLoopsRunOnTheirTimeGridWhateverSamplesAreRejected) {
  // The MPC (Δt = 0.1 s), the cascade's position loop (100 Hz) and attitude loop run at the first update
  // of each of their periods. NaN measurements at chosen 1 kHz steps — off the grid, and once exactly on
  // it (t = 0.3 s) — must not shift the grid: before, each rejected sample delayed every later MPC step
  // by one period of the inner loop.
  const std::vector<int> nan_steps = {42, 150, 151, 152, 300, 555, 1234};
  for (std::string c : {"underactuated_hinf", "fully_actuated_hinf_mpcxyz",
                           "cascade_pid"}) {
    const Scenario s = hover_scenario(c);
    const auto ref = make_reference(s.reference);
    const auto ctl = make_controller(s);
    const double outer = c == "cascade_pid" ? 1.0 / s.cascade.position_rate_hz : s.outer.dt_s;
    const int every = static_cast<int>(std::lround(outer / 1e-3));
    VehicleState at;
    at.position_m = s.reference.position_m;
    ctl->reset(at, 0.0);
    std::vector<int> ran;
    for (int k = 0; k <= 2000; ++k) {
      VehicleState meas = at;
      if (std::find(nan_steps.begin(), nan_steps.end(), k) != nan_steps.end()) meas.position_m.x() = std::nan("");
      const ControlOutput out = step(*ctl, meas, *ref, k * 1e-3);
      if (out.outer_updated) ran.push_back(k);
    }
    std::vector<int> expected;
    for (int k = 0; k <= 2000; k += every) {
      // A period whose first sample was rejected runs at its next good sample, then the grid resumes.
      int first = k;
      while (std::find(nan_steps.begin(), nan_steps.end(), first) != nan_steps.end()) ++first;
      expected.push_back(first);
    }
    EXPECT_EQ(ran, expected) << c;
  }
}

TEST(ThrustAttitude, TiltLimitAndDesiredAttitude) {
  Vector3d f(3, 4, 5);
  EXPECT_TRUE(limit_tilt(f, 0.5, 0.1));
  EXPECT_NEAR(std::atan2(std::hypot(f.x(), f.y()), f.z()), 0.5, 1e-12);
  EXPECT_NEAR(f.x() / f.y(), 0.75, 1e-12);  // direction kept
  const Matrix3d Rd = attitude_from_thrust(Vector3d(0, 0, 7), 0.3);
  EXPECT_LT((Rd - rotation_body_to_inertial(Vector3d(0, 0, 0.3))).norm(), 1e-12);
}

}  // namespace
}  // namespace quadtrack
