// Randomised ("fuzz") tests of the scenario loader and of every controller's update, meant to run under
// AddressSanitizer and UndefinedBehaviorSanitizer (scripts/test.sh builds them so). The contract: no crash,
// no undefined behaviour; the loader either loads or throws ConfigError; every controller output is finite
// and, after the actuator stage, within the actuator's limits.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "experiments/runner.hpp"
#include "experiments/controllers.hpp"
#include "experiments/compare.hpp"
#include "io/scenario_loader.hpp"
#include "sim/sampler.hpp"

namespace quadtrack {
namespace {

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

double nasty(std::mt19937_64& g) {
  static const double specials[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                    -std::numeric_limits<double>::infinity(), 1e300, -1e300, 4.9e-324, -2.2e-308, 0.0,
                                    1e-12, 1.5707963267948966, 3.141592653589793, 1e6};
  std::uniform_int_distribution<int> pick(0, 19);
  const int k = pick(g);
  if (k < 12) return specials[k];
  return std::normal_distribution<double>(0.0, k < 16 ? 1.0 : 100.0)(g);
}

TEST(Fuzz, ControllersNeverEmitNonFiniteOrOutOfLimitCommands) {
  std::mt19937_64 g(2026);
  long inputs = 0;
  for (const std::string& c : controller_names()) {  // every registered controller
    const Scenario s = with_controller(load_scenario(kScenarios + "paper_helix.yaml"), c);
    const auto ref = make_reference(s.reference);
    const auto ctl = make_controller(s);
    const QuadrotorPlant plant(s.plant_params());
    const ActuatorParams& a = s.plant.actuator;
    ctl->reset(s.initial_state, 0.0);
    const auto preview_buffer = std::make_unique<SetpointPreview>();
    std::uniform_real_distribution<double> coin(0.0, 1.0);
    for (int k = 0; k < 250000; ++k, ++inputs) {
      VehicleState st = s.initial_state;
      // Mostly plausible states with some entries replaced by nasty values, so both paths are exercised.
      std::normal_distribution<double> n(0.0, 0.3);
      for (int i = 0; i < 3; ++i) {
        st.position_m[i] += n(g);
        st.velocity_mps[i] = n(g);
        st.euler_rad[i] = n(g);
        st.euler_rate_radps[i] = n(g);
      }
      const int hits = coin(g) < 0.5 ? 0 : 1 + static_cast<int>(coin(g) * 3);
      for (int h = 0; h < hits; ++h) {
        const int field = static_cast<int>(coin(g) * 12) % 12;
        double& v = field < 3 ? st.position_m[field] : field < 6 ? st.velocity_mps[field - 3]
                  : field < 9 ? st.euler_rad[field - 6] : st.euler_rate_radps[field - 9];
        v = nasty(g);
      }
      const double t = coin(g) < 0.001 ? nasty(g) : 1e-3 * k;
      // The setpoint from the reference, sometimes with a nasty entry (a user's planner can send anything).
      Setpoint sp = setpoint_at(*ref, std::isfinite(t) ? std::fmod(std::abs(t), 40.0) : 0.0);
      if (coin(g) < 0.05) {
        const int field = static_cast<int>(coin(g) * 6) % 6;
        double& v = field < 3 ? sp.position_m[field] : field == 3 ? sp.acceleration_mps2.z() : field == 4 ? sp.yaw_rad : sp.snap_mps4.x();
        v = nasty(g);
      }
      const PreviewRequest wanted = ctl->preview_wanted(t);
      SetpointPreview& preview = *preview_buffer;
      if (wanted.count > 0 && std::isfinite(t)) fill_preview(*ref, std::fmod(std::abs(t), 40.0), wanted, preview);
      const ControlOutput out = ctl->update(st, sp, wanted.count > 0 && std::isfinite(t) ? &preview : nullptr, t);
      ASSERT_TRUE(out.command.allFinite()) << c << " at input " << k;
      const Vector3d eta = st.euler_rad.allFinite() ? Vector3d(st.euler_rad) : Vector3d::Zero();
      const ActuatorCommand u = plant.actuator().command(out.command, eta);
      ASSERT_TRUE(std::isfinite(u.thrust_n));
      ASSERT_GE(u.thrust_n, a.thrust_min_n);
      ASSERT_LE(u.thrust_n, a.thrust_max_n);
      if (std::abs(std::cos(eta.y())) > 1e-3) {
        ASSERT_TRUE(u.torque_body_nm.allFinite()) << c;
      }
    }
  }
  std::cout << "[fuzz] controller inputs tried: " << inputs << "\n";
  EXPECT_GE(inputs, 1000000);
}

std::string mutate(std::string text, std::mt19937_64& g) {
  static const std::vector<std::string> tokens = {"[", "]", "{", "}", ":", "-", ",", ".nan", ".inf", "-.inf", "1e309",
                                                  "-1", "0", "null", "~", "\"", "'", "&a", "*a", "!!str", "\n", "  ",
                                                  "mass_kg: 0", "type: helix", "1e-320", "999999999999"};
  std::uniform_int_distribution<int> op(0, 3);
  const int edits = 1 + std::uniform_int_distribution<int>(0, 4)(g);
  for (int e = 0; e < edits && !text.empty(); ++e) {
    const std::size_t pos = std::uniform_int_distribution<std::size_t>(0, text.size() - 1)(g);
    switch (op(g)) {
      case 0: text.erase(pos, std::uniform_int_distribution<std::size_t>(1, 8)(g)); break;
      case 1: text.insert(pos, tokens[std::uniform_int_distribution<std::size_t>(0, tokens.size() - 1)(g)]); break;
      case 2: text[pos] = static_cast<char>(std::uniform_int_distribution<int>(1, 127)(g)); break;
      default: {
        // replace a number-looking run by a nasty value
        std::size_t end = pos;
        while (end < text.size() && (std::isdigit(static_cast<unsigned char>(text[end])) || text[end] == '.')) ++end;
        text.replace(pos, end - pos, tokens[7 + std::uniform_int_distribution<std::size_t>(0, 5)(g)]);
      }
    }
  }
  return text;
}

TEST(Fuzz, TheLoaderLoadsOrSaysWhyNeverCrashes) {
  std::vector<std::string> texts;
  for (const auto& e : std::filesystem::directory_iterator(kScenarios)) {
    if (e.path().extension() != ".yaml") continue;
    std::ifstream f(e.path());
    std::stringstream ss;
    ss << f.rdbuf();
    texts.push_back(ss.str());
  }
  std::mt19937_64 g(7);
  long loaded = 0, rejected = 0;
  const std::vector<std::string> keys = {"duration_s", "vehicle.mass_kg", "plant.inertia_scale", "controller.inner.omega3",
                                         "controller.outer.horizon_N2", "simulation.dt_s", "reference.radius_m",
                                         "disturbances.0.t_s", "sensors.delay_s", "uncertainty.samples", "nope.key"};
  for (int k = 0; k < 20000; ++k) {
    const std::string& base = texts[static_cast<std::size_t>(k) % texts.size()];
    std::vector<std::string> sets;
    if (k % 3 == 0) {
      std::ostringstream v;
      v << keys[static_cast<std::size_t>(k / 3) % keys.size()] << "=" << nasty(g);
      sets.push_back(v.str());
    }
    try {
      load_scenario_text(k % 5 == 0 ? base : mutate(base, g), "fuzz.yaml", sets);
      ++loaded;
    } catch (const ConfigError& e) {
      const std::string m = e.what();
      ASSERT_TRUE(m.find("fuzz.yaml") != std::string::npos || m.find("--set") != std::string::npos) << m;
      ++rejected;
    }
    // Any other exception type escapes and fails the test.
  }
  std::cout << "[fuzz] scenario texts tried: " << loaded + rejected << " (" << loaded << " loaded, " << rejected
            << " rejected with a message)\n";
  EXPECT_GT(loaded, 0);
  EXPECT_GT(rejected, 0);
}

}  // namespace
}  // namespace quadtrack
