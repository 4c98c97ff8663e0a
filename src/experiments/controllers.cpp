#include "experiments/controllers.hpp"

#include <mutex>
#include <sstream>
#include <stdexcept>

#include "control/baseline.hpp"
#include "control/cascade.hpp"
#include "control/cascade_pid.hpp"
#include "control/geometric_se3.hpp"

namespace quadtrack {

namespace {

std::vector<ParamInfo> inner_params() {
  return {
      {"controller.inner.omega1", "", "0.1", "> 0", "eq. 28 weight on the error rate"},
      {"controller.inner.omega2", "", "3", ">= 0", "eq. 28 weight on the error"},
      {"controller.inner.omega3", "", "9", ">= 0", "eq. 28 weight on the error integral (0 removes integral action: the paper's ablation)"},
      {"controller.inner.omega_u", "", "1.5", "> 0", "eq. 28 weight on the additional control u"},
      {"controller.inner.gamma", "", "3", "> omega_u", "attenuation level γ"},
      {"controller.inner.weights", "", "—", "{Q: 12x12, S: 12x4, R: 4x4, gamma}", "instead of the ω's: general W'W = [[Q, S], [Sᵀ, R]], eq. 25 solved numerically (docs/HINF.md)"},
      {"controller.inner.channel_weights", "", "—", "{omega1, omega2, omega3, omega_u: [z, phi, theta, psi], gamma}",
       "instead of the ω's: eq. 28 weights per channel (what `quadtrack design --write` writes; docs/CONTROLLERS.md)"},
      {"controller.inner.rate_hz", "Hz", "1000", "> 0", "inner-loop rate"},
  };
}

std::vector<ParamInfo> outer_params() {
  return {
      {"controller.outer.dt_s", "s", "0.1", "> 0, a whole number of inner periods", "MPC sampling time Δt"},
      {"controller.outer.horizon_N2", "", "6", "integer in [1, 200], >= control_horizon_Nu", "prediction horizon N2"},
      {"controller.outer.control_horizon_Nu", "", "3", "integer in [1, 200]", "control horizon Nu"},
      {"controller.outer.Q_diag", "", "[5, 5, 10, 5, 5, 10]", "6 numbers > 0", "weights on [x̃ ũ0 ∫x̃ ỹ ṽ0 ∫ỹ]"},
      {"controller.outer.R_diag", "", "[65, 65]", "2 numbers > 0", "weights on [ũx ũy]"},
      {"controller.outer.terminal", "", "dare", "dare|dare_plus_q|none|Q", "terminal weight on the last predicted error, on top of Q: dare (total X, the DARE cost-to-go), dare_plus_q (total Q + X), none (total Q), Q (total 2Q)"},
      {"controller.outer.max_tilt_rad", "rad", "0.6", "(0, pi/2)", "limit on the thrust-axis tilt of the attitude setpoints"},
      {"controller.outer.tilt_handling", "", "clamp", "clamp|constrained", "clamp: the unconstrained optimum scaled into the tilt limit afterwards (the paper's experiments); constrained: the MPC solved as a QP with the tilt (and rate) limits on every move"},
      {"controller.outer.tilt_faces", "", "16", "[3, 64]", "constrained: faces of the polygon inscribed in the tilt disk"},
      {"controller.outer.max_accel_rate_mps3", "m/s^3", "0", ">= 0", "constrained: limit on the change of the commanded horizontal acceleration per axis (0: none)"},
      {"controller.outer.prefilter_bandwidth_radps", "rad/s", "10", "> 0", "second-order prefilter of φ_d, θ_d (reconstruction)"},
      {"controller.outer.prefilter", "", "true", "true|false", "false: no prefilter, the attitude loop gets the MPC's staircase φ_d, θ_d with zero rate and acceleration (a hypothesis switch, docs/SENSITIVITY.md)"},
      {"controller.outer.attitude_inversion", "", "exact", "exact|small_angle", "φ_d, θ_d from the thrust directions: eq. 34 inverted exactly, or its linearisation about hover (a hypothesis switch, docs/SENSITIVITY.md)"},
  };
}

template <class T>
std::vector<T> concat(std::vector<T> a, const std::vector<T>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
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
    return std::make_unique<UnderactuatedHinfCascade>(s.vehicle, s.inner, s.outer, rotor_authority(s.plant.actuator));
  };
  paper.rate_hz = inner_rate;
  paper.params = concat(inner_params(), outer_params());
  paper.gains = hinf_gains_report;
  paper.design = design_weights_report;
  r.push_back(paper);

  ControllerEntry baseline;
  baseline.name = "fully_actuated_hinf_mpcxyz";
  baseline.description = "the paper's comparison structure, MPCxyz + fully actuated NL H∞ (reconstructed)";
  baseline.make = [](const Scenario& s) {
    return std::make_unique<FullyActuatedHinfMpcXyz>(s.vehicle, s.inner, s.outer, resolved_z_block(s),
                                                     rotor_authority(s.plant.actuator));
  };
  baseline.rate_hz = inner_rate;
  baseline.params = concat(concat(inner_params(), outer_params()),
                           {{"controller.outer.Q_z_diag", "", "[5, 5, 10]", "3 numbers > 0", "the z block's weights on [z̃ w̃0 ∫z̃]"},
                            {"controller.outer.R_z", "1/N^2", "1e-4 (tuned)", "> 0", "the z block's weight on Ũ1 (the tune-baseline protocol's result)"},
                            {"controller.outer.thrust_min_n", "N", "the actuator's", "a finite number", "constrained: lower bound on U1 on every move (unset: plant.actuator's collective minimum)"},
                            {"controller.outer.thrust_max_n", "N", "the actuator's", "> thrust_min_n", "constrained: upper bound on U1 on every move (unset: plant.actuator's collective maximum)"}});
  baseline.gains = hinf_gains_report;
  baseline.design = design_weights_report;
  r.push_back(baseline);

  ControllerEntry pid;
  pid.name = "cascade_pid";
  pid.description = "a PX4-style cascade: P position, PID velocity, P attitude (quaternion), PID body rates";
  pid.make = [](const Scenario& s) {
    auto c = std::make_unique<CascadePid>(s.vehicle, s.cascade);
    c->set_allocation_anti_windup(s.plant.actuator.mode == ActuatorMode::rotors);
    return c;
  };
  pid.rate_hz = [](const Scenario& s) { return s.cascade.rate_hz; };
  pid.params = {
      {"controller.cascade_pid.bandwidth_radps", "rad/s", "≈ 39.88 (tuned)", "> 0", "ω_r: every gain from it by the triple-pole rule"},
      {"controller.cascade_pid.max_tilt_rad", "rad", "0.6", "(0, pi/2)", "tilt limit of the thrust vector"},
      {"controller.cascade_pid.velocity_integral_limit_mps2", "m/s^2", "8", ">= 0", "cap of the velocity integral's contribution"},
      {"controller.cascade_pid.rate_integral_limit_radps2", "rad/s^2", "500", ">= 0", "cap of the rate integral's contribution"},
      {"controller.cascade_pid.rate_hz", "Hz", "1000", "> 0", "body-rate loop rate"},
      {"controller.cascade_pid.attitude_rate_hz", "Hz", "250", "> 0, divides rate_hz", "attitude loop rate"},
      {"controller.cascade_pid.position_rate_hz", "Hz", "100", "> 0, divides rate_hz", "position and velocity loop rate"},
      {"controller.cascade_pid.actuator_lag_s", "s", "the motor time constant in rotors mode, else 0", ">= 0", "the lag the rate loop's D term is designed against"},
      {"controller.cascade_pid.derivative_filter_ratio", "", "10", "> 0", "D terms low-passed at this multiple of the loop's bandwidth"},
  };
  pid.tuning_key = "controller.cascade_pid.bandwidth_radps";
  pid.set_bandwidth = [](Scenario& s, double w) { s.cascade.bandwidth_radps = w; };
  pid.bandwidth = [](const Scenario& s) { return s.cascade.bandwidth_radps; };
  pid.gains = cascade_pid_gains_report;
  r.push_back(pid);

  ControllerEntry se3;
  se3.name = "geometric_se3";
  se3.description = "Lee, Leok & McClamroch's geometric tracking law on SE(3), with an optional position integral";
  se3.make = [](const Scenario& s) {
    auto c = std::make_unique<GeometricSe3>(s.vehicle, s.se3);
    c->set_allocation_anti_windup(s.plant.actuator.mode == ActuatorMode::rotors);
    return c;
  };
  se3.rate_hz = [](const Scenario& s) { return s.se3.rate_hz; };
  se3.params = {
      {"controller.geometric_se3.attitude_bandwidth_radps", "rad/s", "≈ 34.2 (tuned)", "> 0", "ω_a: k_R = ω_a², k_Ω = 2ω_a (normalised by J)"},
      {"controller.geometric_se3.position_bandwidth_radps", "rad/s", "≈ 2.85", "> 0", "ω_p: k_x = m ω_p², k_v = 2 m ω_p"},
      {"controller.geometric_se3.integral", "", "true", "true|false", "the position integral (false: the original law)"},
      {"controller.geometric_se3.integral_limit_n", "N", "5", ">= 0", "cap of |k_i ∫e_x| per axis"},
      {"controller.geometric_se3.rate_hz", "Hz", "1000", "> 0", "update rate"},
  };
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
  for (const GenericParam& g : entry.generic) {
    std::ostringstream range;
    range << (g.min_exclusive ? "> " : ">= ") << g.min;
    if (g.max < 1e300) range << ", <= " << g.max;
    std::ostringstream def;
    def << g.default_value;
    entry.params.push_back({"controller." + entry.name + "." + g.key, g.unit, def.str(), range.str(), g.description});
  }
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
                   {"parameters", params}});
  }
  return all;
}

std::string controllers_markdown() {
  std::ostringstream os;
  for (const ControllerEntry& e : registry()) {
    os << "**`" << e.name << "`** — " << e.description << ".\n\n| key | unit | default | range | meaning |\n|---|---|---|---|---|\n";
    for (const ParamInfo& p : e.params)
      os << "| `" << p.key << "` | " << (p.unit.empty() ? "—" : p.unit) << " | " << p.default_text << " | " << p.range
         << " | " << p.description << " |\n";
    os << "\n";
  }
  return os.str();
}

}  // namespace quadtrack
