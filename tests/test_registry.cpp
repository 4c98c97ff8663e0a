// The controller registry is the only list of controllers. This file registers a test-only controller
// — its own class and one registration, no other file edited — and checks that the loader, the writer,
// the runner and every contract test (tests/test_controllers.cpp iterates the registry) take it; and
// that the built-ins' documented parameters are exactly what the loader accepts and the writer writes.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "control/geometric_se3.hpp"
#include "experiments/runner.hpp"
#include "experiments/controllers.hpp"
#include "io/scenario_loader.hpp"
#include "io/scenario_writer.hpp"

namespace quadtrack {
namespace {

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

/// A test-only controller: Lee et al.'s law behind a class of its own, its attitude bandwidth a generic
/// parameter of the registry (so the loader reads it from controller.test_se3_wrapper).
class TestSe3Wrapper final : public Controller {
 public:
  TestSe3Wrapper(const VehicleParams& nominal, double attitude_bandwidth_radps)
      : law_(nominal, [&] {
          GeometricSe3Params p;
          p.attitude_bandwidth_radps = attitude_bandwidth_radps;
          p.position_bandwidth_radps = attitude_bandwidth_radps / 12.0;
          return p;
        }()) {}
  void reset(const VehicleState& s, double t) override { law_.reset(s, t); }
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& sp, const SetpointPreview* p, double t) override {
    return law_.update(s, sp, p, t);
  }
  double period_s() const override { return law_.period_s(); }
  std::string name() const override { return "test_se3_wrapper"; }

 private:
  GeometricSe3 law_;
};

const bool kRegistered = register_controller([] {
  ControllerEntry e;
  e.name = "test_se3_wrapper";
  e.description = "a test-only controller registered by tests/test_registry.cpp";
  e.generic = {{"attitude_bandwidth_radps", "rad/s", "attitude bandwidth of the wrapped SE(3) law", 34.2, 0.0, 1e4, true}};
  e.make = [](const Scenario& s) {
    const auto it = s.extra_params.find("controller.test_se3_wrapper.attitude_bandwidth_radps");
    return std::make_unique<TestSe3Wrapper>(s.vehicle, it != s.extra_params.end() ? it->second : 34.2);
  };
  e.rate_hz = [](const Scenario&) { return 1000.0; };
  return e;
}());

TEST(Registry, AControllerRegisteredFromOutsideIsLoadedWrittenFlownAndContractTested) {
  ASSERT_TRUE(kRegistered);
  const std::vector<std::string> names = controller_names();
  // The contract tests iterate controller_names(), so they fly it too.
  EXPECT_NE(std::find(names.begin(), names.end(), "test_se3_wrapper"), names.end());
  const std::string path = kScenarios + "hover_steps.yaml";
  const Scenario s = load_scenario(path, {"controller.type=test_se3_wrapper",
                                          "controller.test_se3_wrapper.attitude_bandwidth_radps=30"});
  EXPECT_EQ(s.controller, "test_se3_wrapper");
  EXPECT_EQ(s.extra_params.at("controller.test_se3_wrapper.attitude_bandwidth_radps"), 30.0);
  // Its range comes from the registry: a bad value names the key.
  try {
    load_scenario(path, {"controller.type=test_se3_wrapper", "controller.test_se3_wrapper.attitude_bandwidth_radps=-1"});
    ADD_FAILURE() << "a negative bandwidth was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.test_se3_wrapper.attitude_bandwidth_radps"), std::string::npos) << e.what();
  }
  // The writer writes it back and the loader reads that back to the same scenario.
  const std::string yaml = scenario_to_yaml(s);
  const Scenario again = load_scenario_text(yaml, "resolved.yaml");
  EXPECT_EQ(again.extra_params, s.extra_params);
  EXPECT_EQ(again.controller, "test_se3_wrapper");
  // It flies: the hover scenario ends ok.
  const RunOutput r = run_scenario(s, Record::none);
  EXPECT_EQ(r.sim.status.code, ExitCode::ok) << r.sim.status.reason;
  // And it is listed with its parameter.
  bool listed = false;
  for (const auto& c : controllers_json())
    if (c["name"] == "test_se3_wrapper")
      listed = c["parameters"][0]["key"] == "controller.test_se3_wrapper.attitude_bandwidth_radps";
  EXPECT_TRUE(listed);
}

/// The keys the loader accepts in a section, read from its "expected one of:" message for an unknown key.
std::set<std::string> accepted_keys(const std::string& controller, const std::string& section) {
  try {
    load_scenario(kScenarios + "hover_steps.yaml", {"controller.type=" + controller, section + ".zz_not_a_key=1"});
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    const auto at = m.find("one of: ");
    if (at == std::string::npos) return {};
    std::set<std::string> keys;
    std::stringstream list(m.substr(at + 8));
    for (std::string k; std::getline(list, k, ',');) {
      k.erase(0, k.find_first_not_of(' '));
      keys.insert(section + "." + k);
    }
    return keys;
  }
  return {};
}

TEST(Registry, TheBuiltInsDocumentExactlyTheParametersTheLoaderAcceptsAndTheWriterWrites) {
  for (const std::string name : {"underactuated_hinf", "fully_actuated_hinf_mpcxyz", "cascade_pid", "geometric_se3"}) {
    const ControllerEntry& e = controller_entry(name);
    std::set<std::string> sections, documented;
    for (const ParamInfo& p : e.params) {
      documented.insert(p.key);
      sections.insert(p.key.substr(0, p.key.rfind('.')));
    }
    std::set<std::string> accepted;
    for (const std::string& sec : sections) {
      const std::set<std::string> k = accepted_keys(name, sec);
      ASSERT_FALSE(k.empty()) << name << " " << sec;
      accepted.insert(k.begin(), k.end());
    }
    EXPECT_EQ(documented, accepted) << name << ": the registry's table and the loader disagree";
    // Every documented key is in the resolved scenario the writer produces (the general and the
    // per-channel H∞ weights only when they are given: tests/test_design.cpp round-trips channel_weights).
    // The constrained loop's keys are written in the mode that reads them: loaded in that mode here.
    std::vector<std::string> sets{"controller.type=" + name};
    if (sections.count("controller.outer")) sets.push_back("controller.outer.tilt_handling=constrained");
    const YAML::Node resolved = YAML::Load(scenario_to_yaml(load_scenario(kScenarios + "hover_steps.yaml", sets)));
    for (const std::string& key : documented) {
      if (key == "controller.inner.weights" || key == "controller.inner.channel_weights") continue;
      YAML::Node n = YAML::Clone(resolved);
      std::stringstream parts(key);
      for (std::string p; std::getline(parts, p, '.');) n = n[p];
      EXPECT_TRUE(n.IsDefined() && !n.IsNull()) << name << ": the writer does not write " << key;
    }
  }
}

}  // namespace
}  // namespace quadtrack
