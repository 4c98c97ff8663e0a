// Scenario loading, validation messages, overrides and the resolved-scenario writer.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "scratch.hpp"
#include "io/outputs.hpp"
#include "io/scenario_loader.hpp"
#include "io/scenario_writer.hpp"
#include "experiments/env.hpp"
#include "math/number_text.hpp"
#include "math/rotations.hpp"
#include "model/plant.hpp"

namespace quadtrack {
namespace {

const std::string kMinimal = R"(name: t
reference: {type: hover, position_m: [0, 0, 1]}
)";

// The message of the ConfigError thrown by loading `text` with `overrides`, or "" if it loaded.
std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    load_scenario_text(text, "test.yaml", overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioIo, EveryShippedScenarioLoads) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(QUADTRACK_SOURCE_DIR "/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(load_scenario(e.path().string())) << e.path();
    ++n;
  }
  EXPECT_GE(n, 3);
}

TEST(ScenarioIo, DefaultsAreThePapersValues) {
  const Scenario s = load_scenario_text(kMinimal, "t.yaml");
  EXPECT_DOUBLE_EQ(s.vehicle.mass_kg, 0.74);
  EXPECT_DOUBLE_EQ(s.vehicle.inertia_kgm2.z(), 0.0084);
  EXPECT_DOUBLE_EQ(s.inner.weights.omega2, 3.0);
  EXPECT_EQ(s.outer.horizon_N2, 6);
  EXPECT_DOUBLE_EQ(s.outer.R_diag[0], 65.0);
}

TEST(ScenarioIo, ErrorsNameFileLineKeyValueAndExpectation) {
  std::string m = error_of(kMinimal + "vehicle: {mass_kg: -1}\n");
  EXPECT_NE(m.find("test.yaml:3:"), std::string::npos) << m;
  EXPECT_NE(m.find("vehicle.mass_kg"), std::string::npos) << m;
  EXPECT_NE(m.find("'-1'"), std::string::npos) << m;
  EXPECT_NE(m.find("in [0.0001, 100000] [kg]"), std::string::npos) << m;  // the declared range, with its unit

  m = error_of(kMinimal + "vehicle: {mas_kg: 1}\n");
  EXPECT_NE(m.find("vehicle.mas_kg"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown key"), std::string::npos) << m;

  m = error_of(kMinimal + "controller: {inner: {omega3: fast}}\n");
  EXPECT_NE(m.find("controller.inner.omega3"), std::string::npos) << m;
  EXPECT_NE(m.find("'fast'"), std::string::npos) << m;

  m = error_of(kMinimal + "controller: {outer: {horizon_N2: 2, control_horizon_Nu: 3}}\n");
  EXPECT_NE(m.find("controller.outer.horizon_N2"), std::string::npos) << m;
  EXPECT_NE(m.find("control_horizon_Nu"), std::string::npos) << m;

  m = error_of(kMinimal + "controller: {outer: {dt_s: 0.0105}}\n");
  EXPECT_NE(m.find("controller.outer.dt_s"), std::string::npos) << m;
  EXPECT_NE(m.find("whole multiple"), std::string::npos) << m;

  m = error_of(kMinimal + "plant: {cross_inertia_kgm2: {xy: 0.01}}\n");
  EXPECT_NE(m.find("positive definite"), std::string::npos) << m;

  m = error_of(kMinimal + "duration_s: .nan\n");
  EXPECT_NE(m.find("duration_s"), std::string::npos) << m;

  m = error_of(kMinimal + "initial_state: {position_m: [0, 0]}\n");
  EXPECT_NE(m.find("a list of 3"), std::string::npos) << m;

  m = error_of(kMinimal + "controller: {inner: {gamma: 1.0}}\n");
  EXPECT_NE(m.find("omega_u"), std::string::npos) << m;

  m = error_of(kMinimal + "plant: {actuator: {mode: rotors, rotor_thrust_max_n: 1.0}}\n");
  EXPECT_NE(m.find("thrust-to-weight"), std::string::npos) << m;

  m = error_of("name: [unclosed\n");
  EXPECT_NE(m.find("test.yaml:"), std::string::npos) << m;
  EXPECT_NE(m.find("malformed YAML"), std::string::npos) << m;

  m = error_of("name: x\n");
  EXPECT_NE(m.find("reference"), std::string::npos) << m;

  m = error_of(kMinimal + "disturbances: [{type: gust, t_s: 1}]\n");
  EXPECT_NE(m.find("disturbances[0].type"), std::string::npos) << m;
  EXPECT_NE(m.find("step|ramp|pulse"), std::string::npos) << m;
}

TEST(ScenarioIo, OverridesApplyAndAreNamedInErrors) {
  const Scenario s = load_scenario_text(kMinimal, "t.yaml", {"controller.inner.omega3=0", "plant.mass_scale=1.4"});
  EXPECT_EQ(s.inner.weights.omega3, 0.0);
  EXPECT_EQ(s.plant.mass_scale, 1.4);
  const std::string m = error_of(kMinimal, {"controller.inner.omega3=-2"});
  EXPECT_NE(m.find("--set controller.inner.omega3"), std::string::npos) << m;
  EXPECT_NE(error_of(kMinimal, {"controller.inner.omegga3=1"}).find("unknown key"), std::string::npos);
  EXPECT_NE(error_of(kMinimal, {"noequals"}).find("KEY=VALUE"), std::string::npos);
  const Scenario d = load_scenario_text(kMinimal + "disturbances: [{t_s: 1, force_n: [1, 0, 0]}]\n", "t.yaml",
                                        {"disturbances.0.t_s=4"});
  EXPECT_EQ(d.disturbances[0].t_s, 4.0);
}

TEST(ScenarioIo, ResolvedScenarioRoundTrips) {
  for (const char* f : {"paper_helix.yaml", "hover_rotors.yaml"}) {
    const Scenario a = load_scenario(std::string(QUADTRACK_SOURCE_DIR "/scenarios/") + f);
    const std::string ya = scenario_to_yaml(a);
    const Scenario b = load_scenario_text(ya, "resolved.yaml");
    EXPECT_EQ(scenario_to_yaml(b), ya) << f;
    EXPECT_EQ(b.disturbances.size(), a.disturbances.size());
    EXPECT_EQ(b.reference.yaw_rad, a.reference.yaw_rad);  // 17 digits: exact
  }
}

TEST(ScenarioIo, AResolvedFileSwitchedToAnotherControllerKeepsItsOwnControllersKeysUnread) {
  // GIVEN resolved scenarios whose controller writes keys that only it reads inside a section another
  // controller shares (controller.outer: attitude_update and schedule of the paper's cascade; Q_z_diag,
  // R_z of the fully actuated baseline)
  Scenario paper = load_scenario(std::string(QUADTRACK_SOURCE_DIR "/scenarios/paper_circle.yaml"));
  paper.outer.attitude_update = AttitudeUpdate::inner;
  const std::string paper_yaml = scenario_to_yaml(paper);
  ASSERT_NE(paper_yaml.find("attitude_update: inner"), std::string::npos);
  ASSERT_NE(paper_yaml.find("schedule: immediate"), std::string::npos);
  const Scenario base = load_scenario(std::string(QUADTRACK_SOURCE_DIR "/scenarios/paper_circle.yaml"),
                                      {"controller.type=fully_actuated_hinf_mpcxyz"});
  const std::string base_yaml = scenario_to_yaml(base);
  ASSERT_NE(base_yaml.find("Q_z_diag"), std::string::npos);
  // WHEN each is switched by --set controller.type to a controller that does not read those keys
  // THEN it loads (the file's own keys are kept unread, as the file's own sections are), flying the new one
  for (const char* to : {"geometric_se3", "fully_actuated_hinf_mpcxyz", "cascade_pid"}) {
    Scenario s;
    EXPECT_NO_THROW(s = load_scenario_text(paper_yaml, "resolved.yaml", {std::string("controller.type=") + to})) << to;
    EXPECT_EQ(s.controller, to);
  }
  for (const char* to : {"underactuated_hinf", "geometric_se3"}) {
    Scenario s;
    EXPECT_NO_THROW(s = load_scenario_text(base_yaml, "resolved.yaml", {std::string("controller.type=") + to})) << to;
    EXPECT_EQ(s.controller, to);
  }
  // AND the same key given by --set for a controller that does not read it is still refused by name,
  try {
    load_scenario_text(paper_yaml, "resolved.yaml", {"controller.type=geometric_se3", "controller.outer.attitude_update=mpc"});
    ADD_FAILURE() << "a --set attitude_update for geometric_se3 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.outer.attitude_update"), std::string::npos) << e.what();
  }
  // AND without a switch the file's controller still refuses a key that is not its own (no keeping then).
  try {
    load_scenario_text(base_yaml, "resolved.yaml", {"controller.outer.attitude_update=inner"});
    ADD_FAILURE() << "attitude_update was accepted for fully_actuated_hinf_mpcxyz";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.outer.attitude_update"), std::string::npos) << e.what();
  }
}

TEST(ScenarioIo, AYawSwingAmplitudeAtRateZeroIsRefusedAndAmplitudeZeroIsNoSwing) {
  const std::string f = std::string(QUADTRACK_SOURCE_DIR "/scenarios/rotorpy_yaw_circle.yaml");
  // An amplitude at rate 0 would fly ψ_d = yaw_rad + A sin 0, no swing at all: refused, naming the rate.
  try {
    load_scenario(f, {"reference.yaw_swing_rate_radps=0"});
    ADD_FAILURE() << "an amplitude at rate 0 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("reference.yaw_swing_rate_radps = 0"), std::string::npos) << e.what();
  }
  // Just inside the edge: a tiny rate is a (slow) swing, and amplitude 0 with any rate is the documented none.
  EXPECT_NO_THROW(load_scenario(f, {"reference.yaw_swing_rate_radps=1e-9"}));
  EXPECT_NO_THROW(load_scenario(f, {"reference.yaw_swing_rad=0"}));
}

TEST(ScenarioIo, AtomicDirectoryLeavesNothingWhenNotCommittedAndReplacesWhenCommitted) {
  const std::filesystem::path root = quadtrack::test_tmp() / "quadtrack_atomic_test";
  std::filesystem::remove_all(root);
  const std::filesystem::path target = root / "out";
  {
    AtomicDirectory d(target, "test");
    std::ofstream(d.staging() / "a.txt") << "half";
  }  // not committed: as if the run failed
  EXPECT_FALSE(std::filesystem::exists(target));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(root), {}), 0);
  for (const char* content : {"first", "second"}) {
    AtomicDirectory d(target, "test");
    std::ofstream(d.staging() / "a.txt") << content;
    d.commit();
  }
  std::ifstream in(target / "a.txt");
  std::string got;
  in >> got;
  EXPECT_EQ(got, "second");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(root), {}), 1);  // no staging left over
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

TEST(Presets, APresetFillsTheVehicleAndRotorsAndAnyFieldOverridesIt) {
  const std::string dir = QUADTRACK_SOURCE_DIR "/scenarios/";
  const Scenario s = load_scenario(dir + "rotor_waypoints.yaml", {"vehicle.preset=hummingbird", "plant.actuator.motor_time_constant_s=0.02"});
  EXPECT_EQ(s.vehicle.mass_kg, 0.5);
  EXPECT_EQ(s.plant.actuator.mode, ActuatorMode::rotors);
  EXPECT_EQ(s.plant.actuator.thrust_coefficient, 5.57e-6);
  EXPECT_NEAR(s.plant.actuator.rotor_thrust_max_n, 5.57e-6 * 1500 * 1500, 1e-12);  // derived: k_F ω_max²
  EXPECT_EQ(s.plant.actuator.motor_time_constant_s, 0.02);                         // the override
  // Written and read back: the same scenario (the writer writes the resolved speed model).
  const Scenario back = load_scenario_text(scenario_to_yaml(s), "round trip");
  EXPECT_EQ(scenario_to_yaml(back), scenario_to_yaml(s));
  // A thrust-level key beside a speed-model preset is ambiguous: refused, naming the key.
  try {
    load_scenario(dir + "rotor_waypoints.yaml", {"vehicle.preset=crazyflie2", "plant.actuator.rotor_thrust_max_n=1"});
    ADD_FAILURE() << "accepted rotor_thrust_max_n beside a speed-model preset";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("plant.actuator.rotor_thrust_max_n"), std::string::npos) << e.what();
  }
  try {
    load_scenario(dir + "rotor_waypoints.yaml", {"vehicle.preset=bumblebee"});
    ADD_FAILURE() << "accepted an unknown preset";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("crazyflie2"), std::string::npos) << e.what();  // lists the presets
  }
}

TEST(ScenarioIo, InitialBodyRatesAreThePlantsInitialBodyRatesAtATiltedAttitude) {
  // GIVEN body rates [p, q, r] at a non-level attitude (the Euler-rate matrix far from the identity) WHEN
  // loaded THEN the plant (EnvCore's, built as a run's) starts with exactly those body rates: the loader's
  // W(η)⁻¹ and the plant's W(η) are inverses to rounding, 1e-14 of 2 rad/s.
  const std::string base = "name: b\nduration_s: 1\nreference: {type: hover}\n";
  const Vector3d given(0.5, -1.0, 2.0);
  const Scenario s = load_scenario_text(
      base + "initial_state: {euler_rad: [0.4, -0.6, 1.2], body_rate_radps: [0.5, -1.0, 2.0]}\n", "b.yaml");
  const EnvCore env(s, false);
  EXPECT_LT((env.plant_state().segment<3>(10) - given).norm(), 1e-14);
  // The Euler rates differ from the body rates there (so the conversion did something).
  EXPECT_GT((s.initial_state.euler_rate_radps - given).norm(), 0.5);
  // scenario.yaml holds the body rates as given (not the Euler rates), which reload to the same Euler rates.
  const std::string written = scenario_to_yaml(s);
  EXPECT_NE(written.find("body_rate_radps: [0.5, -1, 2]"), std::string::npos) << written;
  EXPECT_EQ(written.find("euler_rate_radps"), std::string::npos) << written;
  const Scenario again = load_scenario_text(written, "scenario.yaml");
  EXPECT_EQ(again.initial_state.euler_rate_radps, s.initial_state.euler_rate_radps);
  // Level, W(0) is the identity: the Euler rates are the body rates.
  const Scenario level = load_scenario_text(base + "initial_state: {body_rate_radps: [0.5, -1.0, 2.0]}\n", "b.yaml");
  EXPECT_LT((level.initial_state.euler_rate_radps - given).norm(), 1e-15);
}

TEST(ScenarioIo, BodyAndEulerRatesTogetherAreRefusedNamingTheFileAndBothKeys) {
  const std::string base = "name: b\nduration_s: 1\nreference: {type: hover}\n";
  std::string e;
  try {
    load_scenario_text(base + "initial_state: {euler_rate_radps: [0, 0, 0], body_rate_radps: [0.1, 0, 0]}\n", "b.yaml");
  } catch (const ConfigError& x) {
    e = x.what();
  }
  EXPECT_NE(e.find("b.yaml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("initial_state.body_rate_radps"), std::string::npos) << e;
  EXPECT_NE(e.find("initial_state.euler_rate_radps"), std::string::npos) << e;
  EXPECT_NE(e.find("not both"), std::string::npos) << e;
  // Both by --set: refused as well.
  EXPECT_THROW(load_scenario_text(base, "b.yaml", {"initial_state.euler_rate_radps=[0, 0, 0]",
                                                   "initial_state.body_rate_radps=[0.1, 0, 0]"}),
               ConfigError);
  // One --set over a file's other: the --set wins.
  const std::string file = base + "initial_state: {euler_rad: [0.3, 0.2, 0], euler_rate_radps: [1, 1, 1]}\n";
  const Scenario b = load_scenario_text(file, "b.yaml", {"initial_state.body_rate_radps=[0.1, 0, 0]"});
  EXPECT_LT((QuadrotorPlant::from_state(b.initial_state, Vector4d::Zero()).segment<3>(10) - Vector3d(0.1, 0, 0)).norm(), 1e-15);
  const std::string body_file = base + "initial_state: {body_rate_radps: [1, 1, 1]}\n";
  EXPECT_EQ(load_scenario_text(body_file, "b.yaml", {"initial_state.euler_rate_radps=[0.1, 0, 0]"}).initial_state.euler_rate_radps,
            Vector3d(0.1, 0, 0));
  // The range is the Euler rates': |rate| at most 1e3 rad/s.
  EXPECT_THROW(load_scenario_text(base + "initial_state: {body_rate_radps: [1001, 0, 0]}\n", "b.yaml"), ConfigError);
  EXPECT_NO_THROW(load_scenario_text(base + "initial_state: {body_rate_radps: [1000, 0, 0]}\n", "b.yaml"));
  // The same --set twice over a file with the Euler rates only: the second --set replaces the first, not
  // the file's key, so there is still one rate.
  EXPECT_NO_THROW(load_scenario_text(file, "b.yaml", {"initial_state.body_rate_radps=[0.1, 0, 0]",
                                                      "initial_state.body_rate_radps=[0.2, 0, 0]"}));
}

TEST(ScenarioIo, AFileWithBothRatesIsRefusedWhicheverOfThemASetReplaces) {
  // GIVEN a file that itself gives both rate keys WHEN either is --set THEN still refused: the conflict is
  // the file's, named at the file's other key with its line (a --set only replaces one of the two).
  const std::string file = "name: b\nduration_s: 1\nreference: {type: hover}\n"
                           "initial_state: {euler_rate_radps: [0, 0, 0], body_rate_radps: [0.1, 0, 0]}\n";
  for (const std::string set : {"initial_state.body_rate_radps=[0.2, 0, 0]", "initial_state.euler_rate_radps=[0.2, 0, 0]"}) {
    std::string e;
    try {
      load_scenario_text(file, "b.yaml", {set});
    } catch (const ConfigError& x) {
      e = x.what();
    }
    EXPECT_NE(e.find("b.yaml:4:"), std::string::npos) << set << ": " << e;
    EXPECT_NE(e.find("the file gives both"), std::string::npos) << set << ": " << e;
  }
}

TEST(ScenarioIo, BodyRatesNearThePitchSingularityReloadOrAreRefusedAtLoad) {
  // W(η)⁻¹ grows as 1/cos θ: at θ = 1.5697 (1.1e-3 rad inside the loader's limit), a yaw body rate r gives
  // φ̇ = ψ̇ = r / cos θ ≈ 912 r. r = 1 rad/s: Euler rates 912 rad/s, inside ±1000.
  const std::string base = "name: b\nduration_s: 0.05\nreference: {type: hover}\n";
  const Scenario s = load_scenario_text(base + "initial_state: {euler_rad: [0, 1.5697, 0], body_rate_radps: [0, 0, 1]}\n", "b.yaml");
  EXPECT_GT(s.initial_state.euler_rate_radps.cwiseAbs().maxCoeff(), 900);  // the conversion's gain is there
  // GIVEN its scenario.yaml WHEN reloaded THEN the same run: the same Euler rates bit for bit, the same plant
  // start, the same metrics.
  const Scenario again = load_scenario_text(scenario_to_yaml(s), "scenario.yaml");
  EXPECT_EQ(again.initial_state.euler_rate_radps, s.initial_state.euler_rate_radps);
  EXPECT_EQ(EnvCore(again, false).plant_state(), EnvCore(s, false).plant_state());
  const auto metrics = [](const Scenario& x) {
    nlohmann::json j = metrics_json(run_scenario(x, Record::none));
    j.erase("wall_time_s");  // the clock's, not the run's
    return j.dump();
  };
  EXPECT_EQ(metrics(again), metrics(s));
  // r = 1.1 rad/s: 1003 rad/s, past ±1000 (scenario.yaml could hold no such euler_rate_radps): refused at
  // load with the file's line, the key, the value given and the Euler rates it would need.
  std::string e;
  try {
    load_scenario_text(base + "initial_state: {euler_rad: [0, 1.5697, 0], body_rate_radps: [0, 0, 1.1]}\n", "b.yaml");
  } catch (const ConfigError& x) {
    e = x.what();
  }
  EXPECT_NE(e.find("b.yaml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("initial_state.body_rate_radps: got [0, 0, 1.1]"), std::string::npos) << e;
  EXPECT_NE(e.find("1003."), std::string::npos) << e;
}

TEST(ScenarioIo, AComputedValueJustPastItsLimitIsShownApartFromIt) {
  // GIVEN a yaw body rate whose Euler yaw rate at θ = 0.5 is 1e-12 rad/s past ±1000 rad/s WHEN refused THEN
  // the message shows that rate exactly (it reads back as the same double), not as "1000": 9 digits
  // would print the limit itself, and the user could not see what is wrong.
  const double r = 1000.0 * std::cos(0.5) * (1 + 1e-15);
  const double psi_dot = (body_rate_to_euler_rate(Vector3d(0, 0.5, 0)) * Vector3d(0, 0, r)).z();
  ASSERT_GT(psi_dot, 1000.0);
  ASSERT_LT(psi_dot, 1000.000001);
  std::string e;
  try {
    load_scenario_text("name: b\nduration_s: 1\nreference: {type: hover}\ninitial_state: {euler_rad: [0, 0.5, 0], body_rate_radps: [0, 0, " +
                           exact_number(r) + "]}\n",
                       "b.yaml");
  } catch (const ConfigError& x) {
    e = x.what();
  }
  EXPECT_NE(e.find(", " + exact_number(psi_dot) + "] rad/s"), std::string::npos) << e;
  EXPECT_EQ(e.find(", 1000] rad/s"), std::string::npos) << e;
  EXPECT_EQ(std::strtod(exact_number(psi_dot).c_str(), nullptr), psi_dot);
  // The formatter itself: short where short is exact, whole where it is not.
  EXPECT_EQ(exact_number(0.3), "0.3");
  EXPECT_EQ(exact_number(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(exact_number(1e-3), "0.001");
  EXPECT_EQ(exact_number(0.30000001), "0.30000001");
}

}  // namespace
}  // namespace quadtrack
