// `quadtrack design` (control/hinf_design.hpp): the hover factorisation it rests on, the step-demand
// computation, the authority of the mixer, and the design's promises (demand within authority, poles
// within the limit, the Theorem's conditions) on every preset.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "control/hinf_design.hpp"
#include "control/hinf_gains.hpp"
#include "control/underactuated_hinf.hpp"
#include "experiments/design.hpp"
#include "experiments/runner.hpp"
#include "io/scenario_loader.hpp"
#include "io/scenario_writer.hpp"
#include "math/rotations.hpp"
#include "model/actuator.hpp"
#include "model/lagrangian.hpp"
#include "model/presets.hpp"

namespace qt = quadtrack;

namespace {

qt::HinfGains hover_gains(const qt::HinfChannelWeights& w, const qt::VehicleParams& v) {
  const qt::PartitionedModel pm = qt::partitioned_model(qt::VehicleState{}, v);
  return qt::hinf_gains(qt::synthesize_hinf(qt::channel_general_weights(w)).design, pm.I_aa, pm.C_aa);
}

// Brute-force peak of I·|ë| for the hover loop: RK4 on [ė, e, ∫e] with a step 1/200 of the fastest pole.
double brute_peak(double inertia, double kd, double kp, double ki, double e0, double t_end) {
  Eigen::Matrix3d A;
  A << -kd, -kp, -ki, 1, 0, 0, 0, 1, 0;
  const double fast = A.eigenvalues().cwiseAbs().maxCoeff();
  const double h = 1.0 / (200.0 * fast);
  Eigen::Vector3d x(0, e0, 0);
  double peak = 0;
  for (double t = 0; t < t_end; t += h) {
    peak = std::max(peak, std::abs(A.row(0).dot(x)));
    const Eigen::Vector3d k1 = A * x, k2 = A * (x + 0.5 * h * k1), k3 = A * (x + 0.5 * h * k2), k4 = A * (x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return inertia * peak;
}

}  // namespace

// The factorisation (s + b)(s² + (σ/ω1)s + ω3/ω1) of the hover loop with per-channel weights: the gains the
// general synthesis gives (eq. 25 solved numerically, then eq. 27) have these roots as their poles.
TEST(Design, HoverLoopFactorsIntoTheShapePairAndTheOmegaUPole) {
  qt::HinfChannelWeights w;
  w.omega1 << 0.1, 0.2, 0.15, 0.3;
  w.omega2 << 3, 2, 1, 0.5;
  w.omega3 << 9, 4, 1, 0.2;
  w.omega_u << 1.5, 3, 5, 10;
  w.gamma = 30;
  const qt::VehicleParams v;  // the paper's vehicle
  const qt::HinfGains k = hover_gains(w, v);
  const double inertia[4] = {v.mass_kg, v.inertia_kgm2.x(), v.inertia_kgm2.y(), v.inertia_kgm2.z()};
  for (int i = 0; i < 4; ++i) {
    const double sigma = std::sqrt(w.omega2[i] * w.omega2[i] + 2 * w.omega1[i] * w.omega3[i]);
    const double b = 1 / (inertia[i] * w.omega_u[i] * w.omega_u[i]);
    // Gains from the synthesis against the closed form; 1e-9 relative: the CARE solutions are exact to rounding.
    EXPECT_NEAR(k.K_D(i, i), sigma / w.omega1[i] + b, 1e-9 * k.K_D(i, i)) << i;
    EXPECT_NEAR(k.K_P(i, i), w.omega3[i] / w.omega1[i] + sigma * b / w.omega1[i], 1e-9 * k.K_P(i, i)) << i;
    EXPECT_NEAR(k.K_I(i, i), w.omega3[i] * b / w.omega1[i], 1e-9 * k.K_I(i, i)) << i;
    // −b is a root of s³ + K_D s² + K_P s + K_I.
    const double p = -b;
    const double residual = p * p * p + k.K_D(i, i) * p * p + k.K_P(i, i) * p + k.K_I(i, i);
    EXPECT_NEAR(residual, 0.0, 1e-9 * (std::abs(p * p * p) + k.K_I(i, i))) << i;
    // Diagonal weights give decoupled gains.
    for (int j = 0; j < 4; ++j)
      if (j != i) {
        EXPECT_NEAR(k.K_P(i, j), 0.0, 1e-9 * k.K_P(i, i));
      }
  }
}

// The exact (matrix-exponential) peak against brute-force RK4 over the whole response, for an overdamped
// loop and a lightly damped one. 1 %: the geometric grid's resolution.
TEST(Design, StepDemandPeakMatchesBruteForceSimulation) {
  EXPECT_NEAR(qt::step_demand_peak(0.5, 33, 110, 54, 0.3), brute_peak(0.5, 33, 110, 54, 0.3, 20), 0.01 * brute_peak(0.5, 33, 110, 54, 0.3, 20));
  // s³ + 2s² + 101s + 50: one real pole near −0.5 and a pair with damping ratio about 0.075.
  const double brute = brute_peak(1.0, 2, 101, 50, 1.0, 30);
  EXPECT_NEAR(qt::step_demand_peak(1.0, 2, 101, 50, 1.0), brute, 0.01 * brute);
  EXPECT_THROW(qt::step_demand_peak(1.0, -1, 1, 1, 1.0), std::invalid_argument);
}

// The mixer's authority at hover: in the x layout each rotor sits L/√2 from both axes, so a roll torque
// τ moves each rotor by τ/(4 L/√2) and the limit is 4 (L/√2) min(f_max − f_h, f_h − f_min); yaw is
// c · 4 · min(...) (two rotors up, two down, by τ/(4c) each); the thrust range is 4 min(...).
TEST(Design, HoverAuthorityOfTheMixerMatchesTheClosedForm) {
  for (const qt::VehiclePreset& p : qt::vehicle_presets()) {
    const qt::Vector4d a = qt::hover_authority(p.vehicle, p.actuator);
    const double fh = p.vehicle.mass_kg * p.vehicle.gravity_mps2 / 4;
    const double slack = std::min(p.actuator.rotor_thrust_max_n - fh, fh - p.actuator.rotor_thrust_min_n);
    // Every preset's rotors sit on the diagonals (x layout or a RotorPy table): all four at |y| = a give
    // roll authority 4·a·slack; a plus layout (two rotors at |y| = l) gives 2·l·slack.
    const qt::RotorTable t = p.actuator.rotor_table(p.vehicle.arm_length_m);
    const double a_y = std::abs(t[0].position_m.y());
    bool diagonal = true;
    for (const qt::Rotor& r : t) diagonal &= std::abs(std::abs(r.position_m.y()) - a_y) < 1e-15 && a_y > 0;
    const double roll = diagonal ? 4 * a_y * slack : 2 * p.vehicle.arm_length_m * slack;
    ASSERT_TRUE(diagonal) << p.name;  // the presets are all quad-x
    // 1e-12 relative: the allocation matrix's inverse is exact to rounding.
    EXPECT_NEAR(a[0], 4 * slack, 1e-12 * 4 * slack) << p.name;
    EXPECT_NEAR(a[1], roll, 1e-12 * roll) << p.name;
    EXPECT_NEAR(a[2], roll, 1e-12 * roll) << p.name;
    EXPECT_NEAR(a[3], 4 * p.actuator.drag_to_thrust_m * slack, 1e-12 * a[3]) << p.name;
  }
}

// On every preset and layout: the designed weights meet the Theorem's conditions, their peak step demand
// from the envelope is within the authority, every hover pole is stable and within the pole limit, and
// the paper's weights — the input — exceed the authority (else there would be nothing to design).
TEST(Design, DesignedWeightsStayWithinAuthorityAndPoleLimitOnEveryPreset) {
  const qt::HinfChannelWeights paper = qt::HinfChannelWeights::uniform(qt::HinfWeights{});
  for (const qt::VehiclePreset& p : qt::vehicle_presets()) {
    for (const qt::RotorLayout layout : {qt::RotorLayout::x, qt::RotorLayout::plus}) {
      qt::ActuatorParams act = p.actuator;
      act.layout = layout;
      qt::WeightDesignOptions o;
      o.motor_time_constant_s = act.motor_time_constant_s;
      const double limit = std::min(o.rate_fraction * o.inner_rate_hz, o.lag_fraction / o.motor_time_constant_s);
      const qt::WeightDesign d = qt::design_hinf_weights(p.vehicle, qt::hover_authority(p.vehicle, act), paper, o);
      EXPECT_NO_THROW(qt::synthesize_hinf(qt::channel_general_weights(d.design))) << p.name;
      const qt::HinfGains k = hover_gains(d.design, p.vehicle);
      const qt::PartitionedModel pm = qt::partitioned_model(qt::VehicleState{}, p.vehicle);
      for (int i = 0; i < 4; ++i) {
        const qt::ChannelWeightDesign& c = d.channels[static_cast<std::size_t>(i)];
        // The demand recomputed from the synthesised gains (not the design's own closed form) is within
        // the authority; 1e-6 relative allows for the bisection's stopping width.
        const double demand = qt::step_demand_peak(pm.I_aa(i, i), k.K_D(i, i), k.K_P(i, i), k.K_I(i, i), o.envelope[i]);
        EXPECT_LE(demand, c.authority * (1 + 1e-6)) << p.name << " channel " << i;
        EXPECT_GT(c.demand_input, c.authority) << p.name << " channel " << i;
        Eigen::Matrix3d A;
        A << -k.K_D(i, i), -k.K_P(i, i), -k.K_I(i, i), 1, 0, 0, 0, 1, 0;
        const Eigen::Vector3cd ev = A.eigenvalues();
        for (int j = 0; j < 3; ++j) {
          EXPECT_LT(ev[j].real(), 0) << p.name;
          EXPECT_LE(std::abs(ev[j]), limit * (1 + 1e-6)) << p.name << " channel " << i;
        }
      }
    }
  }
}

TEST(Design, DesigningTheDesignsOutputChangesNoWeight) {
  // The design scales a shape onto its limits, so the limits of the designed weights are 1 to rounding:
  // designing them again keeps every weight to the bit (it shifted the hummingbird's yaw ω2, ω3 by an ulp).
  // Just outside: a shape 1e-9 beyond the authority limit is scaled back onto it, not kept.
  const qt::HinfChannelWeights paper = qt::HinfChannelWeights::uniform(qt::HinfWeights{});
  for (const qt::VehiclePreset& p : qt::vehicle_presets()) {
    qt::WeightDesignOptions o;
    o.motor_time_constant_s = p.actuator.motor_time_constant_s;
    const Eigen::Vector4d authority = qt::hover_authority(p.vehicle, p.actuator);
    const qt::WeightDesign once = qt::design_hinf_weights(p.vehicle, authority, paper, o);
    const qt::WeightDesign twice = qt::design_hinf_weights(p.vehicle, authority, once.design, o);
    EXPECT_EQ(twice.design.omega1, once.design.omega1) << p.name;
    EXPECT_EQ(twice.design.omega2, once.design.omega2) << p.name;
    EXPECT_EQ(twice.design.omega3, once.design.omega3) << p.name;
    EXPECT_EQ(twice.design.omega_u, once.design.omega_u) << p.name;
    EXPECT_EQ(twice.design.gamma, once.design.gamma) << p.name;
    for (int i = 0; i < 4; ++i) {
      const std::size_t c = static_cast<std::size_t>(i);
      if (once.channels[c].lambda == 1.0) continue;  // a channel the design did not scale sits on no limit
      qt::HinfChannelWeights wider = once.design;
      const double grow = 1.0 + 1e-9;  // the shape's poles 1e-9 faster: its limit is 1/(1 + 1e-9)
      wider.omega2[i] *= grow;
      wider.omega3[i] *= grow * grow;
      const qt::WeightDesign back = qt::design_hinf_weights(p.vehicle, authority, wider, o);
      EXPECT_LT(back.channels[c].lambda, 1.0) << p.name << " channel " << i;
      // Scaled back onto the limit: the designed ω2 again, to a few ulp (1e-14 relative).
      EXPECT_NEAR(back.design.omega2[i], once.design.omega2[i], 1e-14 * once.design.omega2[i]) << p.name << " channel " << i;
    }
  }
}

// Weights a vehicle cannot hover with, and ω3 = 0, are refused with the reason.
TEST(Design, RefusesNoAuthorityAndNoIntegralAction) {
  const qt::VehicleParams v;
  qt::HinfChannelWeights w = qt::HinfChannelWeights::uniform(qt::HinfWeights{});
  qt::Vector4d a(1.0, 0.1, 0.1, 0.01);
  a[0] = -1.0;  // hover thrust outside the thrust range
  EXPECT_THROW(qt::design_hinf_weights(v, a, w, {}), std::invalid_argument);
  a[0] = 1.0;
  w.omega3[2] = 0;
  EXPECT_THROW(qt::design_hinf_weights(v, a, w, {}), std::invalid_argument);
}

// channel_weights round-trips through the writer and the loader, and the loader refuses a γ that does not
// exceed every ω_u, naming the key.
TEST(Design, ChannelWeightsRoundTripAndAreChecked) {
  const std::string text = R"(name: t
reference: {type: hover, position_m: [0, 0, 1]}
controller:
  inner:
    channel_weights: {omega1: [0.1, 0.1, 0.1, 0.1], omega2: [1, 3, 3, 0.5], omega3: [1, 9, 9, 0.2], omega_u: [1.2, 3.2, 3.2, 16], gamma: 40}
)";
  const qt::Scenario s = qt::load_scenario_text(text, "t.yaml");
  ASSERT_TRUE(s.inner.channels);
  const qt::Scenario back = qt::load_scenario_text(qt::scenario_to_yaml(s), "back.yaml");
  ASSERT_TRUE(back.inner.channels);
  EXPECT_EQ(back.inner.channels->omega_u, s.inner.channels->omega_u);
  EXPECT_EQ(back.inner.channels->gamma, s.inner.channels->gamma);
  std::string low = text;
  low.replace(low.find("gamma: 40"), 9, "gamma: 10");
  try {
    qt::load_scenario_text(low, "t.yaml");
    ADD_FAILURE() << "gamma = 10 < omega_u = 16 was accepted";
  } catch (const qt::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.inner.channel_weights.gamma"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("channel psi"), std::string::npos) << e.what();
  }
  std::string both = text;
  both.replace(both.find("  inner:\n"), 9, "  inner:\n    omega1: 0.1\n");
  EXPECT_THROW(qt::load_scenario_text(both, "t.yaml"), qt::ConfigError);
}

// The behaviour the design exists for: on the Crazyflie preset the paper's weights (controller.defaults:
// paper) diverge within a second from a 0.3 rad roll error, and the designed weights fly the same case to
// the end. They are the preset's defaults (controller.defaults: auto): the scenario as loaded flies them.
TEST(Design, DesignedWeightsFlyTheCrazyflieWhereThePaperWeightsDiverge) {
  const std::string text = R"(name: cf
duration_s: 8
vehicle: {preset: crazyflie2}
initial_state: {position_m: [0, 0, 1], euler_rad: [0.3, 0, 0]}
reference: {type: hover, position_m: [0, 0, 1]}
)";
  const qt::Scenario paper = qt::load_scenario_text(text, "cf.yaml", {"controller.defaults=paper"});
  ASSERT_FALSE(paper.inner.channels);
  EXPECT_NE(qt::run_scenario(paper, qt::Record::none).sim.status.code, qt::ExitCode::ok);
  const qt::DesignReport r = qt::design_weights_report(paper, {});
  const qt::RunOutput flown = qt::run_scenario(r.designed, qt::Record::none);
  EXPECT_EQ(flown.sim.status.code, qt::ExitCode::ok) << flown.sim.status.reason;
  // Within 5 cm of the hover point at the end: the roll error is gone and the integral has settled.
  EXPECT_LT(std::abs(flown.sim.last.state.position_m.z() - 1.0), 0.05);

  // By default the same vehicle flies exactly the design: the same weights (bit for bit: the same
  // computation from the same paper weights) and the same attitude_update, so the same flight.
  const qt::Scenario by_default = qt::load_scenario_text(text, "cf.yaml");
  ASSERT_TRUE(by_default.inner.channels);
  EXPECT_TRUE(by_default.inner_weights_from_rule);
  EXPECT_EQ(by_default.inner.channels->omega_u, r.designed.inner.channels->omega_u);
  EXPECT_EQ(by_default.inner.channels->omega2, r.designed.inner.channels->omega2);
  EXPECT_EQ(by_default.outer.attitude_update, r.designed.outer.attitude_update);
  EXPECT_EQ(qt::run_scenario(by_default, qt::Record::none).sim.last.state.position_m,
            flown.sim.last.state.position_m);
  // A second load of the vehicle takes the rule's kept design: the same bits as the fresh one.
  const qt::Scenario again_loaded = qt::load_scenario_text(text, "cf.yaml");
  EXPECT_EQ(again_loaded.inner.channels->omega_u, r.designed.inner.channels->omega_u);
  EXPECT_EQ(again_loaded.inner.channels->omega3, r.designed.inner.channels->omega3);
  EXPECT_EQ(again_loaded.inner.channels->gamma, r.designed.inner.channels->gamma);
  // `design` on the defaulted scenario starts from the paper's weights again, so it designs the same
  // weights (from its own output it would too: Design.DesigningTheDesignsOutputChangesNoWeight).
  const qt::DesignReport again = qt::design_weights_report(by_default, {});
  EXPECT_EQ(again.designed.inner.channels->omega_u, r.designed.inner.channels->omega_u);
}

// controller.defaults at its edges: the paper's vehicle keeps the paper's weights and cascade under auto
// (the paper's pages); a weight the file gives, or an attitude_update it gives, is never replaced; design
// applies to the paper's vehicle too when asked, without the outer loop's recommendation (which is for
// another vehicle only, as `design --write`); and a written scenario reloads to the same weights.
TEST(Design, ControllerDefaultsFillOnlyWhatTheFileLeavesUnset) {
  const std::string paper_vehicle = R"(name: p
reference: {type: hover, position_m: [0, 0, 1]}
)";
  const qt::Scenario p = qt::load_scenario_text(paper_vehicle, "p.yaml");
  EXPECT_FALSE(p.inner.channels);
  EXPECT_FALSE(p.inner_weights_from_rule);
  EXPECT_EQ(p.outer.attitude_update, qt::AttitudeUpdate::mpc);
  const qt::Scenario pd = qt::load_scenario_text(paper_vehicle, "p.yaml", {"controller.defaults=design"});
  ASSERT_TRUE(pd.inner.channels);
  EXPECT_EQ(pd.outer.attitude_update, qt::AttitudeUpdate::mpc);

  const std::string preset = R"(name: h
vehicle: {preset: hummingbird}
reference: {type: hover, position_m: [0, 0, 1]}
)";
  const qt::Scenario h = qt::load_scenario_text(preset, "h.yaml");
  ASSERT_TRUE(h.inner.channels);
  // The outer loop's recommended settings, each set by the rule.
  EXPECT_EQ(h.outer.attitude_update, qt::AttitudeUpdate::inner_feedforward);
  EXPECT_EQ(h.outer.reference_thrust, qt::ReferenceThrust::tilted);
  EXPECT_TRUE(h.outer.drag_feedforward);
  EXPECT_TRUE(h.outer_from_rule.attitude_update && h.outer_from_rule.reference_thrust && h.outer_from_rule.drag_feedforward);
  // One weight given: the file's weights (the rest the paper's), no designed weights.
  const qt::Scenario given = qt::load_scenario_text(preset, "h.yaml", {"controller.inner.omega3=0"});
  EXPECT_FALSE(given.inner.channels);
  EXPECT_EQ(given.inner.weights.omega3, 0.0);
  EXPECT_EQ(given.inner.weights.omega_u, 1.5);
  const qt::Scenario update = qt::load_scenario_text(preset, "h.yaml", {"controller.outer.attitude_update=mpc"});
  EXPECT_TRUE(update.inner.channels);
  EXPECT_EQ(update.outer.attitude_update, qt::AttitudeUpdate::mpc);
  EXPECT_FALSE(update.outer_from_rule.attitude_update);
  // and with the paper's update given, neither the tilted thrust nor the drag feedforward: they were measured
  // with inner_feedforward, and with mpc or inner the drag feedforward tracks worse (docs/YAW_TRACKING.md)
  EXPECT_EQ(update.outer.reference_thrust, qt::ReferenceThrust::hover);
  EXPECT_FALSE(update.outer.drag_feedforward);
  const qt::Scenario inner = qt::load_scenario_text(preset, "h.yaml", {"controller.outer.attitude_update=inner"});
  EXPECT_EQ(inner.outer.reference_thrust, qt::ReferenceThrust::hover);
  EXPECT_FALSE(inner.outer.drag_feedforward);
  // A reference_thrust given is the file's; the others are still the rule's.
  const qt::Scenario hover = qt::load_scenario_text(preset, "h.yaml", {"controller.outer.reference_thrust=hover"});
  EXPECT_EQ(hover.outer.reference_thrust, qt::ReferenceThrust::hover);
  EXPECT_FALSE(hover.outer_from_rule.reference_thrust);
  EXPECT_EQ(hover.outer.attitude_update, qt::AttitudeUpdate::inner_feedforward);
  EXPECT_TRUE(hover.outer.drag_feedforward);
  const qt::Scenario no_drag = qt::load_scenario_text(preset, "h.yaml", {"controller.outer.drag_feedforward=false"});
  EXPECT_FALSE(no_drag.outer.drag_feedforward);
  EXPECT_EQ(qt::design_weights_report(no_drag, {}).designed.outer.drag_feedforward, false);
  // and `design --write` keeps it too (it replaced an explicit mpc before).
  EXPECT_EQ(qt::design_weights_report(update, {}).designed.outer.attitude_update, qt::AttitudeUpdate::mpc);
  const qt::Scenario designed = qt::design_weights_report(h, {}).designed;
  EXPECT_EQ(designed.outer.attitude_update, qt::AttitudeUpdate::inner_feedforward);
  EXPECT_EQ(designed.outer.reference_thrust, qt::ReferenceThrust::tilted);
  EXPECT_TRUE(designed.outer.drag_feedforward);
  // design --write writes the three as the file's own
  const std::string designed_yaml = qt::scenario_to_yaml(designed);
  for (const char* line : {"attitude_update: inner_feedforward", "reference_thrust: tilted", "drag_feedforward: true"})
    EXPECT_NE(designed_yaml.find(line), std::string::npos) << line;
  // The field controllers have their own rules: the key is not theirs, and nothing changes for them.
  const qt::Scenario se3 = qt::load_scenario_text(preset, "h.yaml", {"controller.type=geometric_se3"});
  EXPECT_FALSE(se3.inner.channels);
  // Written back, the rule's choices are not written (as the baselines' bandwidth rules write no gains):
  // the reload applies the rule again, to the same weights bit for bit, and a --set of the rule on the
  // written file still acts (it did nothing while the written weights counted as the file's).
  const std::string written = qt::scenario_to_yaml(h);
  EXPECT_EQ(written.find("channel_weights"), std::string::npos) << written;
  for (const char* key : {"attitude_update", "reference_thrust", "drag_feedforward"})
    EXPECT_EQ(written.find(key), std::string::npos) << key << " in " << written;
  const qt::Scenario back = qt::load_scenario_text(written, "back.yaml");
  ASSERT_TRUE(back.inner.channels);
  EXPECT_TRUE(back.inner_weights_from_rule);
  EXPECT_EQ(back.inner.channels->omega_u, h.inner.channels->omega_u);
  EXPECT_EQ(back.inner.channels->gamma, h.inner.channels->gamma);
  EXPECT_EQ(back.outer.attitude_update, qt::AttitudeUpdate::inner_feedforward);
  EXPECT_EQ(back.outer.reference_thrust, qt::ReferenceThrust::tilted);
  EXPECT_TRUE(back.outer.drag_feedforward);
  const qt::Scenario back_paper = qt::load_scenario_text(written, "back.yaml", {"controller.defaults=paper"});
  EXPECT_FALSE(back_paper.inner.channels);
  EXPECT_EQ(back_paper.outer.attitude_update, qt::AttitudeUpdate::mpc);
  EXPECT_EQ(back_paper.outer.reference_thrust, qt::ReferenceThrust::hover);
  EXPECT_FALSE(back_paper.outer.drag_feedforward);
  // A weight given keeps the weights the file's, but not the outer loop's part (design --write writes
  // it whatever the weights).
  EXPECT_EQ(given.outer.attitude_update, qt::AttitudeUpdate::inner_feedforward);
  // The vehicle within 1e-9 of Table 1's is the paper's: 0.1 · 7.4 is 0.7400000000000001.
  EXPECT_FALSE(qt::load_scenario_text(paper_vehicle, "p.yaml", {"vehicle.mass_kg=0.7400000000000001"}).inner.channels);
  EXPECT_TRUE(qt::load_scenario_text(paper_vehicle, "p.yaml", {"vehicle.mass_kg=0.7401"}).inner.channels);
}

// What changes the controller of a loaded scenario applies the rule again (compare flies every
// controller from one file): a file written for geometric_se3 on a preset flies underactuated_hinf with
// the design and the recommended outer loop, and the float32 law with the design and the paper's (it has no other), as each would
// loaded from a file of its own type.
TEST(Design, ControllerDefaultsFollowAChangeOfController) {
  const std::string text = R"(name: h
vehicle: {preset: quad450}
reference: {type: hover, position_m: [0, 0, 1]}
controller: {type: geometric_se3}
)";
  qt::Scenario s = qt::load_scenario_text(text, "h.yaml");
  EXPECT_FALSE(s.inner.channels);
  for (const char* type : {"underactuated_hinf", "underactuated_hinf_f32", "fully_actuated_hinf_mpcxyz", "underactuated_hinf"}) {
    s.controller = type;
    qt::apply_controller_defaults(s);
    const qt::Scenario own = qt::load_scenario_text(text, "h.yaml", {std::string("controller.type=") + type});
    ASSERT_TRUE(s.inner.channels) << type;
    EXPECT_EQ(s.inner.channels->omega_u, own.inner.channels->omega_u) << type;
    EXPECT_EQ(s.outer.attitude_update, own.outer.attitude_update) << type;
  }
  EXPECT_EQ(s.outer.attitude_update, qt::AttitudeUpdate::inner_feedforward);
  EXPECT_TRUE(s.outer.drag_feedforward);
  s.controller = "cascade_pid";
  qt::apply_controller_defaults(s);
  EXPECT_FALSE(s.inner.channels);
  EXPECT_EQ(s.outer.attitude_update, qt::AttitudeUpdate::mpc);
  EXPECT_EQ(s.outer.reference_thrust, qt::ReferenceThrust::hover);
  EXPECT_FALSE(s.outer.drag_feedforward);
}

namespace {

// The rotor matrix's plant for a preset (tools/rotor_cases.py: the rotor scenario's +40 % mass and inertia,
// cross inertia 2.5/2/1.5 % of I_xx), here without its disturbance steps.
std::vector<std::string> preset_overrides(const qt::VehiclePreset& p) {
  const double ixx = p.vehicle.inertia_kgm2.x();
  std::ostringstream cross;
  cross << std::setprecision(17) << "plant.cross_inertia_kgm2={xy: " << 0.025 * ixx << ", xz: " << 0.02 * ixx
        << ", yz: " << 0.015 * ixx << "}";
  return {"vehicle.preset=" + p.name, cross.str(), "disturbances=[]"};
}

struct YawLimitParts {
  double limit, braking, lag, kp_over_kd;
};

// rotor_yaw_error_limit's two bounds recomputed from the hover gains (its header's formulas).
YawLimitParts yaw_limit_parts(const qt::Scenario& s) {
  const qt::HinfDesign d = qt::inner_design(s.inner);
  const qt::PartitionedModel pm = qt::partitioned_model(qt::VehicleState{}, s.vehicle);
  const qt::HinfGains k = qt::hinf_gains(d, pm.I_aa, qt::Matrix4d::Zero());
  const qt::RotorAuthority a = *qt::rotor_authority(s.plant.actuator);
  const double alpha = a.yaw_torque_max_nm(s.vehicle.mass_kg * s.vehicle.gravity_mps2) / s.vehicle.inertia_kgm2.z();
  const double kd_kp = k.K_D(3, 3) / k.K_P(3, 3);
  return {qt::rotor_yaw_error_limit(d, s.vehicle, a), 2.0 * alpha * kd_kp * kd_kp,
          qt::kYawLagTurnRad * kd_kp / a.motor_time_constant_s, 1.0 / kd_kp};
}

}  // namespace

// The yaw error limit on rotors is the smaller of its braking and motor-lag bounds, so the yaw rate the law
// asks for, r = (K_P/K_D)·e_max, turns the body by at most kYawLagTurnRad in one motor time constant and
// can be braked within e_max, on every preset with its designed weights. On the paper's vehicle (the rotor
// scenarios as written, the paper's weights) the braking bound is the smaller, so its runs are those of the
// braking rule alone; on the Crazyflie the lag bound is (the braking one allows ~26 rad there).
TEST(Design, TheRotorYawErrorLimitKeepsTheAskedYawRateWithinTheMotorLagAndTheBraking) {
  const qt::Scenario paper = qt::load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/rotor_lemniscate.yaml");
  const YawLimitParts p = yaw_limit_parts(paper);
  EXPECT_EQ(p.limit, p.braking);  // exactly: std::min returns the braking bound itself
  EXPECT_GT(p.lag, 5.0 * p.braking);
  for (const qt::VehiclePreset& preset : qt::vehicle_presets()) {
    const qt::Scenario s = qt::load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/rotor_lemniscate.yaml", preset_overrides(preset));
    const YawLimitParts q = yaw_limit_parts(qt::design_weights_report(s, {}).designed);
    EXPECT_EQ(q.limit, std::min(q.braking, q.lag)) << preset.name;
    // 1e-12 relative: the products of the same doubles in another order.
    EXPECT_LE(q.kp_over_kd * q.limit * s.plant.actuator.motor_time_constant_s, qt::kYawLagTurnRad * (1 + 1e-12)) << preset.name;
    if (preset.name == "crazyflie2") {
      EXPECT_GT(q.braking, 3.14159);  // the braking bound alone does not limit a half-turn error
      EXPECT_LT(q.limit, 1.0);
    }
  }
}

// The behaviour the lag bound exists for: the designed Crazyflie, on the rotor matrix's lemniscate with its
// +40 % mass and inertia, started 3.1 rad off in yaw either way. Before the bound both H∞ structures spun up
// to ~20 rad/s (1.4 rad per 72 ms motor time constant), could not brake — the heavier vehicle's collective
// leaves less yaw authority than the nominal hover's, and the roll/pitch loops chasing set-points that turn
// with the yaw take most of the rest — and turned 5.9-7.3 rad past the target (a full revolution and more);
// two of the four diverged. Now each turns the short way at the planned rate: it ends ok, its peak yaw rate
// turns the body by at most 2 kYawLagTurnRad per motor time constant (the planned rate plus the overshoot the
// lag adds to it, measured ~1.5×), and it passes the target by less than 1 rad.
TEST(Design, TheDesignedCrazyflieTurnsAHalfTurnYawErrorWithoutSpinningPastTheTarget) {
  const qt::VehiclePreset* cf = nullptr;
  for (const qt::VehiclePreset& p : qt::vehicle_presets())
    if (p.name == "crazyflie2") cf = &p;
  ASSERT_NE(cf, nullptr);
  for (const char* ctl : {"underactuated_hinf", "fully_actuated_hinf_mpcxyz"}) {
    for (double yaw : {3.1, -3.1}) {
      std::vector<std::string> o = preset_overrides(*cf);
      std::ostringstream e;
      e << std::setprecision(17) << "initial_state.euler_rad=[0, 0, " << yaw << "]";
      o.insert(o.end(), {e.str(), "duration_s=4"});
      const qt::Scenario s = qt::load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/rotor_lemniscate.yaml", o);
      // As the matrix flies it: `design --write`'s file, then `run --set controller.type=...`.
      const qt::Scenario flown = qt::load_scenario_text(qt::scenario_to_yaml(qt::design_weights_report(s, {}).designed),
                                                        "designed.yaml", {std::string("controller.type=") + ctl});
      const qt::RunOutput run = qt::run_scenario(flown, qt::Record::log_rate);
      ASSERT_EQ(run.sim.status.code, qt::ExitCode::ok) << ctl << " " << yaw << ": " << run.sim.status.reason;
      // The reference yaw is 0: the short way from ±3.1 rad goes towards 0 against the sign of the start.
      double unwrapped = yaw, previous = yaw, past = -1e9, peak_rate = 0;
      for (const qt::Sample& x : run.sim.record) {
        unwrapped += qt::wrap_angle(x.state.euler_rad.z() - previous);
        previous = x.state.euler_rad.z();
        past = std::max(past, yaw > 0 ? -unwrapped : unwrapped);
        peak_rate = std::max(peak_rate, std::abs(x.state.euler_rate_radps.z()));
      }
      EXPECT_LT(past, 1.0) << ctl << " " << yaw;
      EXPECT_LT(peak_rate * s.plant.actuator.motor_time_constant_s, 2.0 * qt::kYawLagTurnRad) << ctl << " " << yaw;
    }
  }
}
