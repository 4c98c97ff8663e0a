#pragma once
// The controller registry: the one list of the controllers quadtrack knows. Each entry says how to build
// the controller from a scenario, at what rate it runs, which parameters it reads (key, unit, default,
// range, description — the `quadtrack controllers` listing and docs/scenario.md's schema rows come from here),
// the bandwidth knob `compare`'s tuning protocol turns, what `gains` prints and what `design` designs. The loader's type check,
// the writer, `compare`, `gains`, the contract, fuzz and allocation tests and the benchmarks iterate it;
// nothing else names the set.
//
// Adding a controller: its own files and one `register_controller` call (a static registration in the
// file that defines it works too: tests/test_registry.cpp registers a test-only one that way). A
// controller registered from outside the built-in sections declares `generic` parameters: the loader
// reads them from `controller.<name>` with their ranges, the writer writes them back, and the factory
// reads them from Scenario::extra_params.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "control/controller.hpp"
#include "control/core_params.hpp"
#include "control/geometric_se3.hpp"
#include "experiments/design.hpp"
#include "experiments/gains.hpp"
#include "experiments/scenario.hpp"

namespace quadtrack {

/// One documented parameter of a controller.
struct ParamInfo {
  std::string key;          ///< dotted key under the scenario's top level, e.g. controller.cascade_pid.rate_hz
  std::string unit;         ///< SI unit, "" for dimensionless
  std::string default_text; ///< the default as printed (a number, a list, "tuned", ...)
  std::string range;        ///< the accepted values, e.g. "> 0", "(0, pi/2)", "dare|none|Q"
  std::string description;
};

/// A parameter of a controller registered from outside: a finite number in [min, max] (min excluded
/// when `min_exclusive`), stored in Scenario::extra_params["controller.<name>.<key>"].
struct GenericParam {
  std::string key, unit, description;
  double default_value = 0.0, min = -1e300, max = 1e300;
  bool min_exclusive = false;
};

struct ControllerEntry {
  std::string name;         ///< controller.type
  std::string description;  ///< one line, for listings
  /// The entry whose law this one runs in other arithmetic (the float32 core: "underactuated_hinf"), or "".
  /// Comparisons of laws (compare's default set, the rotor case matrix) fly the law once, not each build of it.
  std::string implements;
  /// What of the implemented law's settings it cannot take (listed with it), or "".
  std::string limits;
  std::function<std::unique_ptr<Controller>(const Scenario&)> make;
  std::function<double(const Scenario&)> rate_hz;  ///< its update rate: the simulation step must divide 1/rate
  std::vector<ParamInfo> params;                   ///< what it reads (documented)
  std::vector<GenericParam> generic;               ///< parameters stored generically (outside controllers)
  /// The bandwidth compare's tuning protocol sets (empty key: the controller is not tuned by it).
  std::string tuning_key;
  std::function<void(Scenario&, double)> set_bandwidth;
  std::function<double(const Scenario&)> bandwidth;
  /// What `gains` prints (null: "no gains to print").
  std::function<GainsReport(const Scenario&)> gains;
  /// The unit roundoff of the arithmetic its law runs in (double: 2^-53; float32: 2^-24): the contract
  /// tests' tolerances on exact identities scale with it.
  double unit_roundoff = 0x1p-53;
  /// What `design` computes: weights for the scenario's vehicle (null: nothing to design).
  std::function<DesignReport(const Scenario&, const WeightDesignOptions&)> design;
};

/// The firmware core's parameters for a scenario of the paper's cascade (its nominal vehicle, its inner
/// and outer loops, the rotors' authority and, in rotors mode, the plant's rotor table for the mixer):
/// what `quadtrack export` writes and `underactuated_hinf_f32` loads. Throws std::invalid_argument as
/// core_params does.
CoreParams firmware_core_params(const Scenario& s);
/// The blob and its facts for the scenario's horizons (any pair of kCoreHorizons), as `quadtrack export` writes it.
CoreExport firmware_core_export(const Scenario& s);

/// geometric_se3's parameters for a scenario: its `controller.geometric_se3` keys, with the bandwidth
/// rule's motor lag (actuator_lag_s) the plant's motor time constant in rotors mode, 0 in wrench mode.
GeometricSe3Params geometric_se3_params(const Scenario& s);

/// Every registered controller, in registration order (the built-ins first).
const std::vector<ControllerEntry>& registered_controllers();
/// Their names, in the same order.
std::vector<std::string> controller_names();
/// The entry of `name`; throws std::invalid_argument listing the registered names.
const ControllerEntry& controller_entry(const std::string& name);
/// Adds an entry (returns true, for static registration); throws std::invalid_argument for a name
/// registered twice or an entry without a factory or rate.
bool register_controller(ControllerEntry entry);

/// The registry as JSON (name, description, parameters) and as docs/scenario.md's Markdown schema rows.
nlohmann::json controllers_json();
std::string controllers_markdown();

}  // namespace quadtrack
