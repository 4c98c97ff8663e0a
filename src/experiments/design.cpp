#include "experiments/design.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "experiments/controllers.hpp"

namespace quadtrack {

namespace {

const char* const kChannel[4] = {"z", "phi", "theta", "psi"};
const char* const kUnit[4] = {"N", "N m", "N m", "N m"};
const char* const kEnvelopeUnit[4] = {"m", "rad", "rad", "rad"};

nlohmann::json weights_json(const HinfChannelWeights& w, int i) {
  return {{"omega1", w.omega1[i]}, {"omega2", w.omega2[i]}, {"omega3", w.omega3[i]}, {"omega_u", w.omega_u[i]}};
}

nlohmann::json poles_json(const std::array<std::complex<double>, 3>& p) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& z : p) j.push_back({z.real(), z.imag()});
  return j;
}

std::string poles_text(const std::array<std::complex<double>, 3>& p) {
  std::string s;
  char b[64];
  for (const auto& z : p) {
    if (std::abs(z.imag()) > 1e-9 * std::abs(z))
      std::snprintf(b, sizeof b, " %.4g%+.4gi", z.real(), z.imag());
    else
      std::snprintf(b, sizeof b, " %.4g", z.real());
    s += b;
  }
  return s;
}

/// The outer loop's recommended settings for a vehicle that is not the paper's (Table 1's mass and
/// inertia), set on `s`; returns the keys it set. Each only where the file gives none (a scenario that
/// chose one, the paper's value included, keeps it), and the last two only with inner_feedforward, with
/// which they were measured (with `inner` or `mpc` the drag feedforward takes away the part of the drag
/// that their later feedforward cancelled by accident, and tracks worse: docs/YAW_TRACKING.md):
/// - controller.outer.attitude_update: inner_feedforward (with the exact inversion): eq. 34 inverted at
///   every inner step with the present yaw, eq. 35's feedforward from the present setpoint (docs/CONTROLLERS.md, "Fast yaw");
/// - controller.outer.reference_thrust: tilted, the thrust the reference's acceleration needs ("The reference's thrust");
/// - controller.outer.drag_feedforward: true, the nominal aerodynamics fed forward ("Drag feedforward"; nothing
///   while vehicle.aero is off).
/// docs/YAW_TRACKING.md measures them. The paper's vehicle keeps the paper's cascade, so its pages stay the
/// paper's. Both `design --write` and controller.defaults apply it.
Scenario::OuterKeys recommend_outer(Scenario& s) {
  Scenario::OuterKeys set;
  if (is_paper_vehicle(s.vehicle) || s.controller != "underactuated_hinf") return set;
  if (!s.outer_given.attitude_update && s.outer.attitude_inversion == AttitudeInversion::exact &&
      s.outer.attitude_update == AttitudeUpdate::mpc) {
    s.outer.attitude_update = AttitudeUpdate::inner_feedforward;
    set.attitude_update = true;
  }
  if (s.outer.attitude_update != AttitudeUpdate::inner_feedforward) return set;
  if (!s.outer_given.reference_thrust && s.outer.reference_thrust == ReferenceThrust::hover) {
    s.outer.reference_thrust = ReferenceThrust::tilted;
    set.reference_thrust = true;
  }
  if (!s.outer_given.drag_feedforward && !s.outer.drag_feedforward) {
    s.outer.drag_feedforward = true;
    set.drag_feedforward = true;
  }
  return set;
}

/// The keys of `keys` with the values `s` has, as `design` reports them: "controller.outer.attitude_update: inner_feedforward, ...".
std::string outer_keys_text(const Scenario& s, const Scenario::OuterKeys& keys) {
  std::vector<std::string> parts;
  if (keys.attitude_update) parts.push_back(std::string("controller.outer.attitude_update: ") + attitude_update_word(s.outer.attitude_update));
  if (keys.reference_thrust)
    parts.push_back(std::string("controller.outer.reference_thrust: ") + (s.outer.reference_thrust == ReferenceThrust::tilted ? "tilted" : "hover"));
  if (keys.drag_feedforward) parts.push_back(std::string("controller.outer.drag_feedforward: ") + (s.outer.drag_feedforward ? "true" : "false"));
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : ", ") + p;
  return out;
}

}  // namespace

WeightDesignOptions design_options_for(const Scenario& s, WeightDesignOptions o) {
  o.motor_time_constant_s = s.plant.actuator.mode == ActuatorMode::rotors ? s.plant.actuator.motor_time_constant_s : 0.0;
  o.inner_rate_hz = s.inner.rate_hz;
  return o;
}

DesignReport design_weights_report(const Scenario& s, const WeightDesignOptions& options) {
  if (s.inner.general && !s.inner.channels)
    throw std::invalid_argument(s.source_file + ": controller.inner.weights: the design starts from eq. 28 weights "
                                "(controller.inner.omega1.. or controller.inner.channel_weights), not general Q, S, R");
  // Weights the defaults' rule chose are not the file's: the design starts from the paper's, as the rule did.
  const HinfChannelWeights input = s.inner.channels && !s.inner_weights_from_rule ? *s.inner.channels
                                                                                   : HinfChannelWeights::uniform(s.inner.weights);
  const WeightDesignOptions o = design_options_for(s, options);
  const Vector4d authority = hover_authority(s.vehicle, s.plant.actuator);
  const WeightDesign d = design_hinf_weights(s.vehicle, authority, input, o);

  DesignReport r;
  r.designed = s;
  r.designed.inner.channels = d.design;
  r.designed.inner.general = channel_general_weights(d.design);
  // The designed scenario's weights and attitude_update are its own: design --write writes them.
  r.designed.inner_weights_from_rule = false;
  r.designed.inner_weights_given = true;
  // The outer loop's recommended settings (those the rule chose already are the scenario's values).
  const Scenario::OuterKeys set = recommend_outer(r.designed);
  const Scenario::OuterKeys recommended{set.attitude_update || s.outer_from_rule.attitude_update,
                                        set.reference_thrust || s.outer_from_rule.reference_thrust,
                                        set.drag_feedforward || s.outer_from_rule.drag_feedforward};
  r.designed.outer_from_rule = {};
  r.designed.outer_given = {true, true, true};

  nlohmann::json& j = r.json;
  j["scenario"] = s.name;
  j["controller"] = s.controller;
  j["actuator"] = s.plant.actuator.mode == ActuatorMode::rotors ? "rotors" : "wrench";
  j["options"] = {{"envelope", {o.envelope[0], o.envelope[1], o.envelope[2], o.envelope[3]}},
                  {"authority_fraction", o.authority_fraction}, {"lag_fraction", o.lag_fraction},
                  {"rate_fraction", o.rate_fraction}, {"motor_time_constant_s", o.motor_time_constant_s},
                  {"inner_rate_hz", o.inner_rate_hz}};
  j["gamma"] = {{"input", d.input.gamma}, {"design", d.design.gamma}};
  // controller.defaults chose these weights already: only with the options the rule designs with.
  const bool flies = s.inner_weights_from_rule && default_design_options(s, options);
  j["flies_by_default"] = flies;
  j["theorem"] = "all conditions of the Theorem hold";
  std::ostringstream os;
  os << s.name << ": H-infinity weights for the vehicle's authority (" << j["actuator"].get<std::string>()
     << " mode, nominal mass " << s.vehicle.mass_kg << " kg";
  if (o.motor_time_constant_s > 0) os << ", motor lag " << o.motor_time_constant_s << " s";
  os << ", inner loop " << o.inner_rate_hz << " Hz)\n"
     << (flies ? "the scenario gives no weights and flies these designed ones (controller.defaults); the input is the paper's\n"
         : s.inner_weights_from_rule ? "the scenario gives no weights and flies the design with the default options (controller.defaults), not these; the input is the paper's\n"
                                     : "")
     << "criterion: the step response from the error envelope demands at most " << o.authority_fraction
     << " of the authority at hover; fastest pole <= " << d.channels[0].pole_limit << " rad/s\n\n";
  char line[512];
  std::snprintf(line, sizeof line, "%-6s %9s %11s | %-46s | %-46s\n", "", "envelope", "authority",
                "input weights: demand, margin, poles [rad/s]", "designed: demand, margin, poles [rad/s]");
  os << line;
  for (int i = 0; i < 4; ++i) {
    const ChannelWeightDesign& c = d.channels[static_cast<std::size_t>(i)];
    j["channels"][kChannel[i]] = {
        {"inertia", c.inertia}, {"envelope", c.envelope}, {"authority", c.authority}, {"unit", kUnit[i]},
        {"pole_limit_radps", c.pole_limit}, {"shape_scale", c.lambda}, {"omega_u_pole_radps", c.b},
        {"limited_by", c.limited_by},
        {"input", {{"weights", weights_json(d.input, i)}, {"peak_demand", c.demand_input},
                   {"margin", c.authority / c.demand_input}, {"poles", poles_json(c.poles_input)}}},
        {"design", {{"weights", weights_json(d.design, i)}, {"peak_demand", c.demand_design},
                    {"margin", c.authority / c.demand_design}, {"poles", poles_json(c.poles_design)}}}};
    char in[160], de[160];
    std::snprintf(in, sizeof in, "%9.3g %-4s x%-7.3g%s", c.demand_input, kUnit[i], c.authority / c.demand_input,
                  poles_text(c.poles_input).c_str());
    std::snprintf(de, sizeof de, "%9.3g %-4s x%-7.3g%s", c.demand_design, kUnit[i], c.authority / c.demand_design,
                  poles_text(c.poles_design).c_str());
    char env[32];
    std::snprintf(env, sizeof env, "%.3g %s", c.envelope, kEnvelopeUnit[i]);
    std::snprintf(line, sizeof line, "%-6s %9s %7.3g %-3s | %-46s | %-46s\n", kChannel[i], env, c.authority, kUnit[i], in, de);
    os << line;
  }
  os << "\nmargin = authority / peak step demand (>= 1: within the authority). Designed weights:\n";
  for (int i = 0; i < 4; ++i) {
    const ChannelWeightDesign& c = d.channels[static_cast<std::size_t>(i)];
    std::snprintf(line, sizeof line, "  %-6s omega1 %-8.4g omega2 %-9.4g omega3 %-9.4g omega_u %-9.4g (shape x%.3g, omega_u pole %.4g rad/s, set by the %s)\n",
                  kChannel[i], d.design.omega1[i], d.design.omega2[i], d.design.omega3[i], d.design.omega_u[i], c.lambda, c.b,
                  c.limited_by.c_str());
    os << line;
  }
  os << "  gamma " << d.design.gamma << " (gamma / max omega_u as in the input weights; gamma cancels from the gains)\n"
     << "The Theorem's conditions hold (synthesize_hinf).\n";
  j["outer"] = {{"attitude_update", attitude_update_word(r.designed.outer.attitude_update)},
                {"reference_thrust", r.designed.outer.reference_thrust == ReferenceThrust::tilted ? "tilted" : "hover"},
                {"drag_feedforward", r.designed.outer.drag_feedforward}};
  if (recommended.any()) {
    std::string sections;
    for (const auto& [on, name] : {std::pair{recommended.attitude_update, "\"Fast yaw\""},
                                   std::pair{recommended.reference_thrust, "\"The reference's thrust\""},
                                   std::pair{recommended.drag_feedforward, "\"Drag feedforward\""}})
      if (on) sections += (sections.empty() ? "" : ", ") + std::string(name);
    os << "Outer loop (--write): " << outer_keys_text(r.designed, recommended)
       << " (the vehicle is not the paper's; docs/CONTROLLERS.md, " << sections << ")\n";
  }
  r.text = os.str();
  return r;
}

bool is_paper_vehicle(const VehicleParams& v) {
  // Table 1's values to 1 part in 10⁹: a mass computed as 0.1 · 7.4 (0.7400000000000001) is the paper's.
  const VehicleParams table1;
  auto same = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::abs(b); };
  return same(v.mass_kg, table1.mass_kg) && same(v.inertia_kgm2.x(), table1.inertia_kgm2.x()) &&
         same(v.inertia_kgm2.y(), table1.inertia_kgm2.y()) && same(v.inertia_kgm2.z(), table1.inertia_kgm2.z());
}

bool default_design_options(const Scenario& s, const WeightDesignOptions& options) {
  const WeightDesignOptions a = design_options_for(s, options), b = design_options_for(s, WeightDesignOptions{});
  return a.envelope == b.envelope && a.authority_fraction == b.authority_fraction && a.lag_fraction == b.lag_fraction &&
         a.rate_fraction == b.rate_fraction;
}

void apply_controller_defaults(Scenario& s) {
  // Undo what an earlier call set: the rule is re-applied to the scenario as it is now.
  if (s.inner_weights_from_rule) {
    s.inner.channels.reset();
    s.inner.general.reset();
    s.inner_weights_from_rule = false;
  }
  if (s.outer_from_rule.attitude_update) s.outer.attitude_update = AttitudeUpdate::mpc;
  if (s.outer_from_rule.reference_thrust) s.outer.reference_thrust = ReferenceThrust::hover;
  if (s.outer_from_rule.drag_feedforward) s.outer.drag_feedforward = false;
  s.outer_from_rule = {};
  if (!controller_entry(s.controller).design) return;  // the H∞ structures (the field controllers have their own rules)
  const bool design = s.controller_defaults == ControllerDefaults::design ||
                      (s.controller_defaults == ControllerDefaults::automatic && !is_paper_vehicle(s.vehicle));
  if (!design) return;
  // The outer loop's part, as design_weights_report recommends it (whatever the weights).
  s.outer_from_rule = recommend_outer(s);
  if (s.inner_weights_given) return;
  // The design takes ~10 ms (a bisection over matrix exponentials per channel), and a process loads the
  // same vehicle many times (an Env per worker, a reload per --set, a fuzz run): the designed weights are
  // kept per input they depend on (the nominal vehicle, the authority, the motor lag, the loop rate and the
  // paper's weights it starts from), so every load of one vehicle gets the bit-identical design.
  const WeightDesignOptions o = design_options_for(s, WeightDesignOptions{});
  const Vector4d authority = hover_authority(s.vehicle, s.plant.actuator);
  const HinfWeights& w = s.inner.weights;
  std::vector<double> key = {s.vehicle.mass_kg, s.vehicle.gravity_mps2, s.vehicle.inertia_kgm2.x(), s.vehicle.inertia_kgm2.y(),
                             s.vehicle.inertia_kgm2.z(), authority[0], authority[1], authority[2], authority[3],
                             o.motor_time_constant_s, o.inner_rate_hz, w.omega1, w.omega2, w.omega3, w.omega_u, w.gamma};
  static std::mutex mutex;
  static std::map<std::vector<double>, HinfChannelWeights> designs;
  std::optional<HinfChannelWeights> found;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    if (const auto it = designs.find(key); it != designs.end()) found = it->second;
  }
  if (!found) {
    // design_weights_report's design (its input is the paper's weights here: none are given), without its report.
    found = design_hinf_weights(s.vehicle, authority, HinfChannelWeights::uniform(w), o).design;
    const std::lock_guard<std::mutex> lock(mutex);
    if (designs.size() >= 256) designs.clear();  // a bound, not a policy: a process flies a few vehicles
    designs.emplace(std::move(key), *found);
  }
  s.inner.channels = *found;
  s.inner.general = channel_general_weights(*found);
  s.inner_weights_from_rule = true;
}

}  // namespace quadtrack
