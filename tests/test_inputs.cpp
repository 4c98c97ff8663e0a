// Inputs held to physics and to their meaning, and the one schema the loader, the writer, the
// tables and the Python layer share. Each test walks a limit's neighbourhood: just inside and just
// outside, a value reached another way (a scale, a sweep sample, an alias), and the tool it must agree with.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "experiments/campaign.hpp"
#include "experiments/runner.hpp"
#include "experiments/schema.hpp"
#include "io/campaign_files.hpp"
#include "io/scenario_loader.hpp"
#include "io/scenario_writer.hpp"
#include "metrics/metrics.hpp"
#include "trajectory/waypoints.hpp"

namespace quadtrack {
namespace {

const std::string kBase = "name: t\nduration_s: 2\nreference: {type: hover, position_m: [0, 0, 1]}\n";

std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}, bool every = false) {
  try {
    load_scenario_text(text, "t.yaml", overrides, every);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_REFUSED_WITH(msg, fragment) \
  do {                                      \
    const std::string m_ = (msg);           \
    EXPECT_FALSE(m_.empty()) << "accepted"; \
    EXPECT_NE(m_.find(fragment), std::string::npos) << m_; \
  } while (0)

// --------------------------------------------------------------------------------------------------
// 1. Physics, also after scaling and sampling.

TEST(Inputs, AnInertiaNoRigidBodyHasIsRefusedWrittenScaledOrSampled) {
  // A lamina (Izz = Ixx + Iyy) is the limit and is a rigid body; 1e-9 beyond it is not.
  EXPECT_EQ(error_of(kBase + "vehicle: {inertia_kgm2: [0.004, 0.004, 0.008]}\n"), "");
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {inertia_kgm2: [0.004, 0.004, 0.00800001]}\n"), "vehicle.inertia_kgm2");
  // Any axis, not only z.
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {inertia_kgm2: [0.02, 0.004, 0.008]}\n"), "each at most the sum");
  // Produced by plant.inertia_scale from a valid nominal: named by the key that produced it.
  const std::string lamina = kBase + "vehicle: {inertia_kgm2: [0.004, 0.004, 0.008]}\n";
  EXPECT_REFUSED_WITH(error_of(lamina, {"plant.inertia_scale=[1, 1, 1.01]"}), "plant.inertia_scale");
  EXPECT_EQ(error_of(lamina, {"plant.inertia_scale=[1, 1, 0.99]"}), "");
  // Cross terms that make the full tensor indefinite.
  EXPECT_REFUSED_WITH(error_of(lamina, {"plant.cross_inertia_kgm2={xy: 0.005}"}), "positive definite");
  // The paper's Table 1 (the default) is not a rigid body's: accepted as the default, refused as written
  // unless the scenario says so.
  EXPECT_EQ(error_of(kBase), "");
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {inertia_kgm2: [0.004, 0.004, 0.0084]}\n"), "inertia_check: positive_definite");
  EXPECT_EQ(error_of(kBase + "vehicle: {inertia_kgm2: [0.004, 0.004, 0.0084], inertia_check: positive_definite}\n"), "");
  // Scaled from such a source: no worse than the source's own ratio (1.05) by more than 1 %. A uniform
  // scale keeps the ratio; the paper's +40 % plant with its cross terms is 0.03 % worse.
  EXPECT_EQ(error_of(kBase, {"plant.inertia_scale=1.4", "plant.cross_inertia_kgm2={xy: 0.0001, xz: 0.00008, yz: 0.00006}"}), "");
  EXPECT_EQ(error_of(kBase, {"plant.inertia_scale=[1, 1, 1.0099]"}), "");   // ratio 1.0604, inside 1.0605
  EXPECT_REFUSED_WITH(error_of(kBase, {"plant.inertia_scale=[1, 1, 1.0101]"}), "1 % beyond the source's own inertia");
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {preset: crazyflie2}\n", {"plant.inertia_scale=[1, 1, 100]"}), "plant.inertia_scale");
  // Drawn by a sweep: the sample is invalid_config, not flown; the others fly.
  Scenario s = load_scenario_text(lamina + "uncertainty: {parameters: {Izz: [0.9, 1.1]}, sampling: vertices}\n", "t.yaml");
  const std::vector<UncertaintySample> samples = draw_samples(s.uncertainty);
  ASSERT_EQ(samples.size(), 2u);
  std::atomic<int> progress{0};
  const std::vector<SweepRow> rows = run_sweep(s, s.uncertainty, samples, 1, 0, 1, std::atomic<bool>{false}, progress);
  ASSERT_EQ(rows.size(), 2u);
  int invalid = 0;
  for (const SweepRow& r : rows) {
    if (r.factors[0] > 1) {
      EXPECT_EQ(r.status, ExitCode::invalid_config);
      EXPECT_NE(r.reason.find("plant.inertia_scale"), std::string::npos) << r.reason;
      ++invalid;
    } else {
      EXPECT_EQ(r.status, ExitCode::ok) << r.reason;
    }
  }
  EXPECT_EQ(invalid, 1);
}

TEST(Inputs, ARunIsAtLeastOneStepAndItsLogAtLeastOneRowAfterTheFirst) {
  EXPECT_EQ(error_of(kBase, {"duration_s=0.001", "simulation.log_rate_hz=1000"}), "");  // exactly one step, one row
  EXPECT_REFUSED_WITH(error_of(kBase, {"duration_s=0.0009"}), "at least one simulation step");
  EXPECT_EQ(error_of(kBase, {"simulation.log_rate_hz=0.5"}), "");  // one row at t = 2 s
  EXPECT_REFUSED_WITH(error_of(kBase, {"simulation.log_rate_hz=0.4"}), "simulation.log_rate_hz");
}

TEST(Inputs, GeometryAndReferencesOutsideTheirWorkingRangeAreRefusedWithTheRange) {
  // Each key at its declared limit loads; just beyond it is refused with the key and the range.
  EXPECT_EQ(error_of(kBase, {"vehicle.arm_length_m=0.001"}), "");
  EXPECT_REFUSED_WITH(error_of(kBase, {"vehicle.arm_length_m=0.00099"}), "vehicle.arm_length_m: got '0.00099', expected a finite number in [0.001, 100] [m]");
  EXPECT_REFUSED_WITH(error_of(kBase, {"vehicle.arm_length_m=1e300"}), "[0.001, 100]");
  const std::string helix = "reference: {type: helix, radius_m: 1e5, angular_rate_radps: 1000}";
  EXPECT_EQ(error_of("name: t\nduration_s: 2\n" + helix + "\n"), "");  // r ω⁴ = 1e17: finite
  EXPECT_REFUSED_WITH(error_of("name: t\nduration_s: 2\nreference: {type: helix, angular_rate_radps: 1000.001}\n"),
                      "reference.angular_rate_radps");
  EXPECT_REFUSED_WITH(error_of("name: t\nduration_s: 2\nreference: {type: lemniscate, amplitude_m: [1e200, 1]}\n"),
                      "reference.amplitude_m[0]");
  // Waypoints so close that the spline's derivatives overflow: refused naming the point, not "controller".
  const std::string close = "name: t\nduration_s: 2\nreference: {type: waypoints, points: [{t_s: 0, position_m: [0, 0, 1]}, "
                            "{t_s: 1e-300, position_m: [1, 0, 1]}]}\n";
  const std::string m = error_of(close);
  EXPECT_REFUSED_WITH(m, "reference.points[1].t_s = 1e-300");
  EXPECT_EQ(m.find(": controller"), std::string::npos) << m;
}

// --------------------------------------------------------------------------------------------------
// 2. Nothing non-finite is written.

TEST(Inputs, AnOverflowingIseStopsTheMetricsAtTheirLastFiniteValues) {
  MetricsAccumulator acc;
  Sample a, b, c;
  a.t = 0, b.t = 1, c.t = 2;
  a.state.position_m = Vector3d(1e150, 0, 0);  // e² = 1e300: finite
  b.state.position_m = Vector3d(1e150, 0, 0);
  c.state.position_m = Vector3d(1e200, 0, 0);  // e² overflows
  acc.add(a);
  acc.add(b);
  EXPECT_EQ(acc.stop_reason(), nullptr);
  const double before = acc.result().ise[0];
  acc.add(c);
  ASSERT_NE(acc.stop_reason(), nullptr);
  EXPECT_EQ(acc.result().ise[0], before);  // the row that would overflow was not added
  EXPECT_TRUE(std::isfinite(acc.result().iae[0]));
}

TEST(Inputs, ASweepWithNoOkRunHasNoStatisticsRatherThanZeros) {
  std::vector<SweepRow> rows(3);
  for (SweepRow& r : rows) r.status = ExitCode::diverged;
  const nlohmann::json j = nlohmann::json::parse(summary_json(summarise(rows), rows, false));
  EXPECT_EQ(j["ok_runs"], 0);
  EXPECT_FALSE(j.contains("ise")) << j.dump();
  rows[1].status = ExitCode::ok;
  rows[1].ise = {1, 2, 3, 4, 5, 6};
  const nlohmann::json k = nlohmann::json::parse(summary_json(summarise(rows), rows, false));
  EXPECT_EQ(k["ok_runs"], 1);
  EXPECT_DOUBLE_EQ(k["ise"]["z"]["worst"].get<double>(), 3.0);
}

TEST(Inputs, ACampaignInWhichNoSampleCanFlyIsRefusedBeforeAnyRun) {
  const std::string lamina = kBase + "vehicle: {inertia_kgm2: [0.004, 0.004, 0.008]}\n";
  // Refused by check_campaign, which validate, run and sweep call on the plan they use (the corpus shows
  // the CLI refusing it), and by Python's sweep.
  const Scenario none = load_scenario_text(lamina + "uncertainty: {parameters: {Izz: [1.01, 1.5]}, samples: 5}\n", "t.yaml");
  try {
    check_campaign(none);
    ADD_FAILURE() << "a campaign in which no sample can fly was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("uncertainty: none of the 5 samples gives a plant that can be flown"), std::string::npos)
        << e.what();
  }
  // Just inside: one sample of five below the lamina flies.
  Scenario s = load_scenario_text(lamina + "uncertainty: {parameters: {Izz: [0.5, 1.5]}, samples: 5}\n", "t.yaml");
  EXPECT_FALSE(no_sample_flies(s, s.uncertainty, draw_samples(s.uncertainty)).has_value());
  s.uncertainty.ranges[0] = {1.01, 1.5};  // what sweep --samples or the Python layer may change afterwards
  const auto why = no_sample_flies(s, s.uncertainty, draw_samples(s.uncertainty));
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("sample 0: plant.inertia_scale"), std::string::npos) << *why;
}

// --------------------------------------------------------------------------------------------------
// 3. Every key given has an effect, or is refused.

TEST(Inputs, AnotherControllersSettingsAreRefusedNamingWhoReadsThem) {
  // In the file, and with --set.
  EXPECT_REFUSED_WITH(error_of(kBase + "controller: {type: cascade_pid, inner: {omega3: 2}}\n"), "controller.inner.omega3");
  EXPECT_REFUSED_WITH(error_of(kBase + "controller: {geometric_se3: {rate_hz: 500}}\n"), "a setting of geometric_se3");
  EXPECT_REFUSED_WITH(error_of(kBase, {"controller.type=cascade_pid", "controller.outer.horizon_N2=6"}),
                      "controller.outer.horizon_N2");
  EXPECT_REFUSED_WITH(error_of(kBase, {"controller.outer.R_z=1"}), "fully_actuated_hinf_mpcxyz");
  // The chosen controller's own sections load.
  EXPECT_EQ(error_of(kBase + "controller: {type: cascade_pid, cascade_pid: {rate_hz: 500, attitude_rate_hz: 250, position_rate_hz: 50}}\n"), "");
  // A file written for one controller, switched to another by --set controller.type, keeps its own
  // controller's sections (unread) rather than being refused for them.
  EXPECT_EQ(error_of(kBase + "controller: {inner: {omega3: 8}}\n", {"controller.type=geometric_se3"}), "");
  // compare flies every controller: it reads every section.
  EXPECT_EQ(error_of(kBase + "controller: {inner: {omega3: 8}, cascade_pid: {rate_hz: 500}}\n", {}, true), "");
  // The writer writes only the chosen controller's sections, so a resolved scenario loads again.
  const Scenario pid = load_scenario_text(kBase, "t.yaml", {"controller.type=cascade_pid"});
  const std::string yaml = scenario_to_yaml(pid);
  EXPECT_EQ(yaml.find("inner:"), std::string::npos) << yaml;
  EXPECT_EQ(error_of(yaml), "");
}

TEST(Inputs, UncertaintyParametersThePlantDoesNotHaveAreRefusedWithWhy) {
  const std::string u = "uncertainty: {parameters: {";
  EXPECT_REFUSED_WITH(error_of(kBase + u + "motor_time_constant: [0.5, 2]}}\n"), "wrench mode");
  EXPECT_REFUSED_WITH(error_of(kBase + u + "drag_to_thrust: [0.5, 2]}}\n"), "wrench mode");
  EXPECT_REFUSED_WITH(error_of(kBase + u + "cross_inertia: [0.5, 2]}}\n"), "plant.cross_inertia_kgm2 is zero");
  EXPECT_EQ(error_of(kBase + "plant: {cross_inertia_kgm2: {xy: 0.0001}}\n" + u + "cross_inertia: [0.5, 2]}}\n"), "");
  const std::string rotors = kBase + "plant: {actuator: {mode: rotors, motor_time_constant_s: 0}}\n";
  EXPECT_REFUSED_WITH(error_of(rotors + u + "motor_time_constant: [0.5, 2]}}\n"), "motor_time_constant_s is 0");
  EXPECT_EQ(error_of(rotors + u + "drag_to_thrust: [0.5, 2]}}\n"), "");
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {preset: hummingbird}\n" + u + "drag_to_thrust: [0.5, 2]}}\n"), "k_M/k_F");
}

// --------------------------------------------------------------------------------------------------
// 4. YAML means what it says.

TEST(Inputs, ASetBelowAnAliasChangesThatPlaceOnly) {
  const std::string text = "name: t\nduration_s: 2\nreference: {type: hover, position_m: &p [0, 0, 1]}\n"
                           "initial_state: {position_m: *p}\n";
  const Scenario s = load_scenario_text(text, "t.yaml", {"reference.position_m.2=2"});
  EXPECT_EQ(s.reference.position_m.z(), 2.0);
  EXPECT_EQ(s.initial_state.position_m.z(), 1.0);  // yaml-cpp shares the node: it would be 2 without the copy
  const Scenario t = load_scenario_text(text, "t.yaml", {"initial_state.position_m=[0, 0, 3]"});
  EXPECT_EQ(t.reference.position_m.z(), 1.0);
  EXPECT_EQ(t.initial_state.position_m.z(), 3.0);
  // A shared mapping, changed below.
  const std::string maps = "name: t\nduration_s: 2\nreference: {type: hover}\n"
                           "disturbances: [&d {type: step, t_s: 1, force_n: [1, 0, 0]}, *d]\n";
  const Scenario u = load_scenario_text(maps, "t.yaml", {"disturbances.1.t_s=1.5"});
  ASSERT_EQ(u.disturbances.size(), 2u);
  EXPECT_EQ(u.disturbances[0].t_s, 1.0);
  EXPECT_EQ(u.disturbances[1].t_s, 1.5);
}

TEST(Inputs, YamlIsReadAsItsCoreSchemaSaysNeverGuessed) {
  // Explicit tags: !!str on text is honoured; any other tag is refused, never ignored.
  EXPECT_EQ(load_scenario_text(kBase + "description: !!str 12\n", "t.yaml").description, "12");
  EXPECT_REFUSED_WITH(error_of(kBase + "simulation: {dt_s: !!float 0.001}\n"), "explicit YAML tag");
  EXPECT_REFUSED_WITH(error_of(kBase, {"duration_s=!!int 2"}), "explicit");
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: !!map {mass_kg: 1}\n"), "explicit YAML tag");
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {mass_kg: !custom 1}\n"), "explicit YAML tag");
  // Numbers: a leading zero (octal or decimal?), hex and quoted strings are refused.
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {mass_kg: 010}\n"), "leading zero is ambiguous");
  EXPECT_REFUSED_WITH(error_of(kBase, {"uncertainty.samples=010"}), "uncertainty");  // no section: unknown below
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {mass_kg: 0x1}\n"), "vehicle.mass_kg");
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {mass_kg: '1'}\n"), "a quoted string, not a number");
  EXPECT_EQ(error_of(kBase + "vehicle: {mass_kg: 0.5}\n"), "");  // 0.5 and 0 are not leading zeros
  EXPECT_EQ(error_of(kBase + "plant: {actuator: {thrust_min_n: 0}}\n"), "");
  EXPECT_EQ(error_of(kBase + "vehicle: {mass_kg: 5e-1}\n"), "");
  // Booleans: true or false, not YAML 1.1's yes/on.
  EXPECT_REFUSED_WITH(error_of(kBase, {"simulation.mat=yes"}), "true or false");
  EXPECT_EQ(error_of(kBase, {"simulation.mat=true"}), "");
  // Nesting beyond the parser's depth says so.
  std::string deep = kBase + "x: " + std::string(600, '[') + std::string(600, ']') + "\n";
  EXPECT_REFUSED_WITH(error_of(deep), "nested deeper than the parser's limit");
  std::string mid = kBase + "x: " + std::string(80, '[') + std::string(80, ']') + "\n";
  EXPECT_REFUSED_WITH(error_of(mid), "nested deeper than 64 levels");
  // Non-ASCII in keys and values escaped; an empty key named as empty.
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {mass\xe2\x80\x8b_kg: 1}\n"), "vehicle.mass\\u200b_kg");
  EXPECT_REFUSED_WITH(error_of(kBase + "vehicle: {mass_kg: \"1\xc2\xa0\"}\n"), "1\\u00a0");
  EXPECT_REFUSED_WITH(error_of(kBase, {"reference.type=h\xd0\xbever"}), "h\\u043ever");  // a Cyrillic o
  EXPECT_REFUSED_WITH(error_of(kBase + "\"\": 1\n"), "'' (empty): got an unknown key");
}

// --------------------------------------------------------------------------------------------------
// 5. Cost grows gently with input size.

TEST(Inputs, TheBandedSplineSolvesTheSameSystemAsADenseOne) {
  // Through 5 points the banded solve must give the spline the conditions define: positions at the knots,
  // derivatives 1..2k−2 continuous across them (C⁴ minimum jerk, k = 3; C⁶ minimum snap, k = 4), and
  // derivatives 1..k−1 zero at both ends. Tolerance 1e-9 on positions: a well-conditioned 30x30 or 40x40
  // solve, rounding only; 1e-5 relative on a derivative's jump across a knot sampled 1e-9 s either side,
  // which the next derivative moves by about 2e-9 relative, far below it.
  std::vector<Waypoint> pts{{0.0, {0, 0, 1}}, {1.0, {1, 0, 1}}, {2.5, {1, 2, 1.5}}, {3.0, {0, 1, 1}}, {5.0, {0, 0, 2}}};
  for (const SplineOrder order : {SplineOrder::minimum_jerk, SplineOrder::minimum_snap}) {
    const int k = order == SplineOrder::minimum_snap ? 4 : 3;
    const WaypointSpline sp(pts, 0.0, order);
    for (const Waypoint& w : pts) EXPECT_LT((sp.sample(w.t_s).position[0] - w.position_m).norm(), 1e-9) << w.t_s;
    for (std::size_t i = 1; i + 1 < pts.size(); ++i)
      for (int d = 1; d <= 4; ++d) {  // the sample carries derivatives up to 4: both orders' continuity there
        const double t = pts[i].t_s, h = 1e-9;
        const double scale = std::max(1.0, sp.sample(t - h).position[d].norm());
        EXPECT_LT((sp.sample(t - h).position[d] - sp.sample(t + h).position[d]).norm() / scale, 1e-5) << "k " << k << " knot " << i << " d " << d;
      }
    for (int d = 1; d <= k - 1; ++d) {
      EXPECT_LT(sp.sample(1e-12).position[d].norm(), 1e-6) << "k " << k << " d " << d;
      EXPECT_LT(sp.sample(5.0 - 1e-12).position[d].norm(), 1e-6) << "k " << k << " d " << d;
    }
    // Just outside the edge: the first derivative left free at the ends is not zero there (the jerk of the
    // minimum-jerk spline, the snap of the minimum-snap one): the conditions are exactly k − 1 deep.
    EXPECT_GT(sp.sample(1e-12).position[k].norm(), 1e-2) << "k " << k;
  }
}

TEST(Inputs, AWaypointYawIsTheSameSplineAddedToTheConstantYaw) {
  // reference.points[].yaw_rad (RotorPy's MinSnap yaw_angles): the yaw is yaw_rad plus the spline of the same
  // order through the points' yaws, so it passes through them, is at rest at both ends to the same depth
  // as the position, and its rate is the derivative of its angle; x, y, z do not change to the bit.
  std::vector<Waypoint> pts{{0.0, {0, 0, 1}, 0.0}, {1.0, {1, 0, 1}, 1.2}, {2.5, {1, 2, 1.5}, -1.2}, {3.0, {0, 1, 1}, 0.4}, {5.0, {0, 0, 2}, 0.0}};
  std::vector<Waypoint> flat = pts;
  for (Waypoint& w : flat) w.yaw_rad = 0.0;
  for (const SplineOrder order : {SplineOrder::minimum_jerk, SplineOrder::minimum_snap}) {
    const int k = order == SplineOrder::minimum_snap ? 4 : 3;
    const WaypointSpline yawing(pts, 0.5, order), level(flat, 0.5, order);
    for (const Waypoint& w : pts) EXPECT_NEAR(yawing.sample(w.t_s).yaw[0], 0.5 + w.yaw_rad, 1e-9) << w.t_s;  // rounding of the solve
    for (int d = 1; d <= k - 1; ++d) {
      EXPECT_LT(std::abs(yawing.sample(1e-12).yaw[d]), 1e-6) << "k " << k << " d " << d;
      EXPECT_LT(std::abs(yawing.sample(5.0 - 1e-12).yaw[d]), 1e-6) << "k " << k << " d " << d;
    }
    EXPECT_EQ(yawing.sample(-1.0).yaw[0], 0.5);  // held before the first point and after the last
    EXPECT_EQ(yawing.sample(9.0).yaw[0], 0.5);
    for (double t = 0.05; t < 5.0; t += 0.37) {
      const ReferenceSample a = yawing.sample(t), b = level.sample(t);
      for (int d = 0; d < 5; ++d) EXPECT_EQ(a.position[d], b.position[d]) << "t " << t << " d " << d;
      for (int d = 0; d < 4; ++d) {  // central difference, h = 1e-5: truncation ~h² times the next-but-one derivative
        const double h = 1e-5, fd = (yawing.sample(t + h).yaw[d] - yawing.sample(t - h).yaw[d]) / (2 * h);
        EXPECT_NEAR(a.yaw[d + 1], fd, 1e-4 * std::max(1.0, std::abs(fd))) << "t " << t << " d " << d;
      }
      EXPECT_EQ(b.yaw[0], 0.5);  // no yaw given: the constant yaw, its derivatives zero, to the bit
      for (int d = 1; d < 5; ++d) EXPECT_EQ(b.yaw[d], 0.0);
    }
  }
}

TEST(Inputs, ASweepSharesOneSplineInsteadOfSolvingItPerSample) {
  std::ostringstream os;
  os << "name: t\nduration_s: 2\nreference: {type: waypoints, points: [";
  for (int i = 0; i < 2000; ++i) os << (i ? ", " : "") << "{t_s: " << i * 0.001 << ", position_m: [" << std::sin(i * 0.01) << ", 0, 1]}";
  os << "]}\nuncertainty: {parameters: {mass: [0.9, 1.1]}, samples: 4}\n";
  const Scenario s = load_scenario_text(os.str(), "t.yaml");
  const std::shared_ptr<const Reference> built = make_reference(s.reference);
  const Scenario sample = apply_sample(s, s.uncertainty, draw_samples(s.uncertainty)[1]);
  EXPECT_EQ(make_reference(sample.reference).get(), built.get());  // the same object: not solved again
  Scenario moved = sample;
  moved.reference.points[3].position_m.x() += 1;
  EXPECT_NE(make_reference(moved.reference).get(), built.get());  // changed points: solved again
  Scenario snap = sample;
  snap.reference.spline = SplineOrder::minimum_snap;
  EXPECT_NE(make_reference(snap.reference).get(), built.get());  // another spline through the same points
}

// --------------------------------------------------------------------------------------------------
// 7. One schema, declared once.

/// Every dotted key a resolved scenario.yaml holds (list entries as `disturbances[].t_s`).
void keys_of(const YAML::Node& n, const std::string& path, std::set<std::string>& out, bool entry = false) {
  if (!path.empty() && !entry) out.insert(path);
  if (n.IsMap()) {
    for (const auto& kv : n) keys_of(kv.second, path.empty() ? kv.first.Scalar() : path + "." + kv.first.Scalar(), out);
  } else if (n.IsSequence() && n.size() > 0 && n[0].IsMap()) {
    for (const auto& e : n) keys_of(e, path + "[]", out, true);
  }
}

/// The context a declared key needs to apply (its controller, reference type, actuator mode, ...).
std::vector<std::string> context_of(const Field& f) {
  std::vector<std::string> sets;
  if (!f.owners.empty()) sets.push_back("controller.type=" + f.owners.front());
  const std::string& k = f.key;
  auto starts = [&](const char* p) { return k.rfind(p, 0) == 0; };
  if (!f.when.empty()) sets.push_back(f.when);
  else if (starts("reference.center_m") || starts("reference.radius_m") || starts("reference.phase_rad") ||
           starts("reference.z0_m") || starts("reference.climb_rate_mps") || starts("reference.angular_rate_radps"))
    sets.push_back("reference.type=helix");
  else if (starts("reference.z_amplitude_m")) sets.push_back("reference.type=circle3d");
  else if (starts("reference.amplitude_m")) sets.push_back("reference.type=lemniscate");
  else if (starts("reference.spline")) {  // waypoints need their points
    sets.push_back("reference.type=waypoints");
    sets.push_back("reference.points=[{t_s: 0, position_m: [0, 0, 1]}, {t_s: 1, position_m: [1, 0, 1]}]");
  }
  for (const char* r : {"plant.actuator.layout", "plant.actuator.rotor_thrust", "plant.actuator.motor_time",
                        "plant.actuator.drag_to_thrust"})
    if (starts(r)) sets.push_back("plant.actuator.mode=rotors");
  if (starts("wind.")) sets.push_back("plant.linear_drag_nspm=[0.1, 0.1, 0.1]");  // a wind needs drag to act on
  if (starts("reference.yaw_swing_rad")) sets.push_back("reference.yaw_swing_rate_radps=2.5");  // an amplitude needs a rate
  if (starts("controller.outer.tilt_faces") || starts("controller.outer.max_accel_rate"))
    sets.push_back("controller.outer.tilt_handling=constrained");
  return sets;
}

TEST(Schema, EveryDeclaredKeyLoadsIsWrittenAndReloadsToTheSameScenario) {
  int tried = 0;
  for (const Field& f : scenario_fields()) {
    if (f.example.empty()) continue;  // sections, list entries and keys set only with others
    std::vector<std::string> sets = context_of(f);
    if (f.key.rfind("uncertainty.", 0) == 0) sets.push_back("uncertainty.parameters={mass: [0.9, 1.1]}");
    sets.push_back(f.key + "=" + f.example);
    Scenario s;
    try {
      s = load_scenario_text("name: t\nduration_s: 2\nreference: {type: hover}\n", "t.yaml", sets);
    } catch (const ConfigError& e) {
      ADD_FAILURE() << f.key << " = " << f.example << " does not load: " << e.what();
      continue;
    }
    ++tried;
    const std::string once = scenario_to_yaml(s);
    const std::string twice = scenario_to_yaml(load_scenario_text(once, "resolved.yaml"));
    EXPECT_EQ(once, twice) << f.key;  // written, reloaded and written again: identical
    // The written file holds the key with the value set.
    const YAML::Node root = YAML::Load(once);
    YAML::Node n = root;
    std::stringstream ss(f.key);
    for (std::string part; std::getline(ss, part, '.');) n.reset(n[part]);
    ASSERT_TRUE(n.IsDefined()) << f.key << " is not written:\n" << once;
    const YAML::Node want = YAML::Load(f.example);
    if (want.IsScalar() && n.IsScalar()) {
      try {
        EXPECT_DOUBLE_EQ(n.as<double>(), want.as<double>()) << f.key;
      } catch (const YAML::Exception&) {
        EXPECT_EQ(n.Scalar(), want.Scalar()) << f.key;
      }
    } else if (want.IsSequence()) {
      ASSERT_TRUE(n.IsSequence()) << f.key;
      ASSERT_EQ(n.size(), want.size()) << f.key;
      for (std::size_t i = 0; i < want.size(); ++i) EXPECT_DOUBLE_EQ(n[i].as<double>(), want[i].as<double>()) << f.key;
    }
  }
  EXPECT_GE(tried, 90);  // every settable scalar and list key of the built-ins
}

TEST(Schema, TheWriterWritesOnlyDeclaredKeysAndTheLoaderAsksOnlyForDeclaredOnes) {
  // The writer: every key of every shipped scenario's resolved form is declared.
  for (const auto& e : std::filesystem::directory_iterator(QUADTRACK_SOURCE_DIR "/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    std::set<std::string> keys;
    keys_of(YAML::Load(scenario_to_yaml(load_scenario(e.path().string()))), "", keys);
    for (const std::string& k : keys) EXPECT_TRUE(declared(k)) << e.path().filename() << ": " << k;
  }
  // The loader: an undeclared key is a logic error the tests see, never a silent default.
  EXPECT_THROW(field("vehicle.no_such_key"), std::logic_error);
  // Every declared range is a predicate the loader checks: its example is admitted, NaN never.
  for (const Field& f : scenario_fields()) {
    if (f.range.kind != Range::Kind::number && f.range.kind != Range::Kind::integer) continue;
    EXPECT_FALSE(f.range.admits(std::numeric_limits<double>::quiet_NaN())) << f.key;
    EXPECT_FALSE(f.range.admits(std::numeric_limits<double>::infinity())) << f.key;
  }
}

}  // namespace
}  // namespace quadtrack
