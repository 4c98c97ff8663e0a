#include "experiments/controllers.hpp"

#include <mutex>
#include <sstream>
#include <stdexcept>

#include "control/baseline.hpp"
#include "control/cascade.hpp"
#include "control/cascade_f32.hpp"
#include "control/core_params.hpp"
#include "control/cascade_pid.hpp"
#include "control/geometric_se3.hpp"
#include "experiments/schema.hpp"

namespace quadtrack {

namespace {

/// A controller's rows of the scenario schema: the keys it reads (experiments/schema.cpp declares them).
std::vector<ParamInfo> params_of(const std::string& controller) {
  std::vector<ParamInfo> out;
  for (const Field& f : scenario_fields())
    if (in_controller_table(f))
      for (const std::string& o : f.owners)
        if (o == controller) out.push_back({f.key, f.unit, f.default_text, f.range.table(), f.description});
  return out;
}

/// The drag feedforward of the nominal vehicle on the scenario's rotors (their thrust coefficients give the
/// rotor speeds the rotor terms need; a wrench actuator has none, and then only the parasitic drag is on).
DragFeedforward drag_feedforward(const Scenario& s) {
  std::optional<RotorTable> rotors;
  if (s.plant.actuator.mode == ActuatorMode::rotors) rotors = s.plant.actuator.rotor_table(s.vehicle.arm_length_m);
  return DragFeedforward(s.vehicle, rotors);
}

std::vector<ControllerEntry> built_ins() {
  std::vector<ControllerEntry> r;
  auto inner_rate = [](const Scenario& s) { return s.inner.rate_hz; };

  ControllerEntry paper;
  paper.name = "underactuated_hinf";
  paper.description = "the paper's MPCxy + underactuated nonlinear H∞ (Raffo, Ortega & Rubio)";
  paper.make = [](const Scenario& s) {
    // The rotors' authority (rotors mode) makes the law limit its requests and stop winding up; in the
    // paper's wrench mode there is none and the law is the paper's.
    auto c = std::make_unique<UnderactuatedHinfCascade>(s.vehicle, s.inner, s.outer, rotor_authority(s.plant.actuator));
    if (s.outer.drag_feedforward) c->set_drag_feedforward(drag_feedforward(s));
    return c;
  };
  paper.rate_hz = inner_rate;
  paper.params = params_of(paper.name);
  paper.gains = hinf_gains_report;
  paper.design = design_weights_report;
  r.push_back(paper);

  ControllerEntry f32;
  f32.name = "underactuated_hinf_f32";
  f32.description = "the paper's cascade in float32 on the firmware core (qt_core.h), loaded from its exported blob";
  f32.implements = paper.name;
  f32.limits = "within what the core is built for: (horizon_N2, control_horizon_Nu) one of " + core_horizons_text() +
               ", tilt_faces <= " + std::to_string(QT_CORE_MAX_TILT_FACES) +
               ", periods in whole microseconds, max_accel_rate_mps3 0 or >= 0.01 (others are refused by name)";
  f32.make = [](const Scenario& s) {
    const auto authority = rotor_authority(s.plant.actuator);
    const CoreExport e = firmware_core_export(s);
    return std::make_unique<UnderactuatedHinfF32>(e.blob, 1.0 / s.inner.rate_hz, s.outer.dt_s,
                                                  s.vehicle.mass_kg * s.vehicle.gravity_mps2, authority.has_value(),
                                                  e.horizon_N2, e.control_horizon_Nu);
  };
  f32.rate_hz = inner_rate;
  f32.unit_roundoff = 0x1p-24;
  f32.params = params_of(f32.name);
  f32.gains = hinf_gains_report;
  f32.design = design_weights_report;
  r.push_back(f32);

  ControllerEntry baseline;
  baseline.name = "fully_actuated_hinf_mpcxyz";
  baseline.description = "the paper's comparison structure, MPCxyz + fully actuated NL H∞ (reconstructed)";
  baseline.make = [](const Scenario& s) {
    // controller.outer.schedule, attitude_update and reference_thrust are the paper cascade's keys (their schema owners), not
    // the baseline's: `compare`, which reads every section, flies the baseline as its own file would.
    OuterParams outer = s.outer;
    outer.schedule = OuterSchedule::immediate;
    outer.attitude_update = AttitudeUpdate::mpc;
    outer.reference_thrust = ReferenceThrust::hover;
    return std::make_unique<FullyActuatedHinfMpcXyz>(s.vehicle, s.inner, outer, resolved_z_block(s),
                                                     rotor_authority(s.plant.actuator));
  };
  baseline.rate_hz = inner_rate;
  baseline.params = params_of(baseline.name);
  baseline.gains = hinf_gains_report;
  baseline.design = design_weights_report;
  r.push_back(baseline);

  ControllerEntry pid;
  pid.name = "cascade_pid";
  pid.description = "a PX4-style cascade: P position, PID velocity, P attitude (quaternion), PID body rates";
  pid.make = [](const Scenario& s) {
    auto c = std::make_unique<CascadePid>(s.vehicle, s.cascade);
    c->set_allocation_anti_windup(s.plant.actuator.mode == ActuatorMode::rotors);
    if (const auto a = rotor_authority(s.plant.actuator, s.vehicle.arm_length_m)) c->set_yaw_authority(*a);
    return c;
  };
  pid.rate_hz = [](const Scenario& s) { return s.cascade.rate_hz; };
  pid.params = params_of(pid.name);
  pid.tuning_key = "controller.cascade_pid.bandwidth_radps";
  pid.set_bandwidth = [](Scenario& s, double w) { s.cascade.bandwidth_radps = w; };
  pid.bandwidth = [](const Scenario& s) { return s.cascade.bandwidth_radps; };
  pid.gains = cascade_pid_gains_report;
  r.push_back(pid);

  ControllerEntry se3;
  se3.name = "geometric_se3";
  se3.description = "Lee, Leok & McClamroch's geometric tracking law on SE(3), with an optional position integral";
  se3.make = [](const Scenario& s) {
    auto c = std::make_unique<GeometricSe3>(s.vehicle, geometric_se3_params(s));
    if (s.se3.drag_feedforward) c->set_drag_feedforward(drag_feedforward(s));
    c->set_allocation_anti_windup(s.plant.actuator.mode == ActuatorMode::rotors);
    if (const auto a = rotor_authority(s.plant.actuator, s.vehicle.arm_length_m)) c->set_yaw_authority(*a);
    return c;
  };
  se3.rate_hz = [](const Scenario& s) { return s.se3.rate_hz; };
  se3.params = params_of(se3.name);
  se3.tuning_key = "controller.geometric_se3.attitude_bandwidth_radps";
  se3.set_bandwidth = [](Scenario& s, double w) {
    s.se3.attitude_bandwidth_radps = w;
    s.se3.position_bandwidth_radps = w / 12.0;  // the protocol keeps the 12:1 time-scale separation
  };
  se3.bandwidth = [](const Scenario& s) { return s.se3.attitude_bandwidth_radps; };
  se3.gains = geometric_se3_gains_report;
  r.push_back(se3);
  return r;
}

}  // namespace

GeometricSe3Params geometric_se3_params(const Scenario& s) {
  GeometricSe3Params p = s.se3;
  // The bandwidth rule's motor lag: the plant's motors in rotors mode (the wrench actuator has none).
  p.actuator_lag_s = s.plant.actuator.mode == ActuatorMode::rotors ? s.plant.actuator.motor_time_constant_s : 0.0;
  return p;
}

namespace {

/// The core's refusal of an outer key the file never set says where its value came from.
template <class F>
auto refusing_with_defaults(const Scenario& s, F f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    std::string from_rule;
    for (const auto& [set, key] : {std::pair{s.outer_from_rule.attitude_update, "controller.outer.attitude_update"},
                                   std::pair{s.outer_from_rule.reference_thrust, "controller.outer.reference_thrust"},
                                   std::pair{s.outer_from_rule.drag_feedforward, "controller.outer.drag_feedforward"}})
      if (set && what.find(std::string(key) + " =") != std::string::npos) from_rule += (from_rule.empty() ? "" : ", ") + std::string(key);
    if (from_rule.empty()) throw;
    throw std::invalid_argument(what + " (the file sets none of " + from_rule + ": the values are controller.defaults: " +
                                (s.controller_defaults == ControllerDefaults::design ? "design" : "auto") +
                                "'s choice for a vehicle that is not the paper's)");
  }
}

}  // namespace

CoreParams firmware_core_params(const Scenario& s) {
  const PlantParams plant = s.plant_params();
  const Actuator actuator(plant.actuator, plant.arm_length_m);
  return refusing_with_defaults(s, [&] { return core_params(s.vehicle, s.inner, s.outer, rotor_authority(s.plant.actuator), &actuator); });
}

CoreExport firmware_core_export(const Scenario& s) {
  const PlantParams plant = s.plant_params();
  const Actuator actuator(plant.actuator, plant.arm_length_m);
  return refusing_with_defaults(s, [&] { return core_export(s.vehicle, s.inner, s.outer, rotor_authority(s.plant.actuator), &actuator); });
}

namespace {

std::vector<ControllerEntry>& registry() {
  static std::vector<ControllerEntry> entries = built_ins();
  return entries;
}

std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

const std::vector<ControllerEntry>& registered_controllers() { return registry(); }

std::vector<std::string> controller_names() {
  std::vector<std::string> names;
  for (const ControllerEntry& e : registry()) names.push_back(e.name);
  return names;
}

const ControllerEntry& controller_entry(const std::string& name) {
  for (const ControllerEntry& e : registry())
    if (e.name == name) return e;
  std::string list;
  for (const ControllerEntry& e : registry()) list += (list.empty() ? "" : ", ") + e.name;
  throw std::invalid_argument("unknown controller '" + name + "': expected one of " + list);
}

bool register_controller(ControllerEntry entry) {
  const std::lock_guard<std::mutex> lock(registry_mutex());
  if (entry.name.empty() || !entry.make || !entry.rate_hz)
    throw std::invalid_argument("register_controller: an entry needs a name, a factory and a rate");
  for (const ControllerEntry& e : registry())
    if (e.name == entry.name) throw std::invalid_argument("register_controller: '" + entry.name + "' is registered twice");
  // A registered controller's parameters join the scenario schema (the loader reads them from there).
  std::vector<Field> fields;
  for (const GenericParam& g : entry.generic) {
    std::ostringstream def;
    def << g.default_value;
    Range r = g.min_exclusive ? number_gt(g.min, g.max) : number_ge(g.min, g.max);
    fields.push_back({"controller." + entry.name + "." + g.key, g.unit, def.str(), r, g.description, {entry.name}, "", ""});
  }
  if (!fields.empty())
    fields.insert(fields.begin(), Field{"controller." + entry.name, "", "", section("{" + entry.generic.front().key + ", ...}"),
                                        entry.description, {entry.name}, "", ""});
  declare_fields(fields);
  for (std::size_t i = 1; i < fields.size(); ++i)  // the parameters, after the section's own row
    entry.params.push_back({fields[i].key, fields[i].unit, fields[i].default_text, fields[i].range.table(), fields[i].description});
  registry().push_back(std::move(entry));
  return true;
}

nlohmann::json controllers_json() {
  nlohmann::json all = nlohmann::json::array();
  for (const ControllerEntry& e : registry()) {
    nlohmann::json params = nlohmann::json::array();
    for (const ParamInfo& p : e.params)
      params.push_back({{"key", p.key}, {"unit", p.unit}, {"default", p.default_text}, {"range", p.range},
                        {"description", p.description}});
    all.push_back({{"name", e.name},
                   {"description", e.description},
                   {"tuned_by_compare", e.tuning_key},
                   {"has_design", static_cast<bool>(e.design)},
                   {"implements", e.implements},
                   {"limits", e.limits},
                   {"parameters", params}});
  }
  return all;
}

std::string controllers_markdown() {
  std::ostringstream os;
  for (const ControllerEntry& e : registry()) {
    if (!e.implements.empty()) {  // the same keys as the law it implements: named, not repeated
      os << "**`" << e.name << "`** — " << e.description << ". It reads the keys of `" << e.implements << "`"
         << (e.limits.empty() ? "" : ", " + e.limits) << ".\n\n";
      continue;
    }
    os << "**`" << e.name << "`** — " << e.description << ".\n\n| key | unit | default | range | meaning |\n|---|---|---|---|---|\n";
    for (const ParamInfo& p : e.params)
      os << "| `" << p.key << "` | " << (p.unit.empty() ? "—" : markdown_cell(p.unit)) << " | " << markdown_cell(p.default_text)
         << " | " << markdown_cell(p.range) << " | " << markdown_cell(p.description) << " |\n";
    os << "\n";
  }
  return os.str();
}

}  // namespace quadtrack
