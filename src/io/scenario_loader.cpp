#include "io/scenario_loader.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <unordered_set>

#include "control/cascade.hpp"
#include "model/presets.hpp"
#include "experiments/runner.hpp"
#include "experiments/campaign.hpp"
#include "experiments/controllers.hpp"
#include "experiments/schema.hpp"
#include "io/outputs.hpp"
#include "io/scenario_checks.hpp"
#include "io/yaml_reader.hpp"
#include "math/rotations.hpp"

namespace quadtrack {

namespace {

using namespace yaml_reading;  // the strict reader (io/yaml_reader.hpp)

template <int R, int C>
Eigen::Matrix<double, R, C> read_matrix(const Context& c, const YAML::Node& n, const std::string& key) {
  const std::string exp = "a " + num(R) + "x" + num(C) + " matrix as a list of " +
                          num(R) + " rows of " + num(C) + " finite numbers";
  if (!n.IsSequence() || static_cast<int>(n.size()) != R) fail(c, n, key, show(n), exp);
  Eigen::Matrix<double, R, C> m;
  for (int i = 0; i < R; ++i) {
    if (!n[i].IsSequence() || static_cast<int>(n[i].size()) != C) fail(c, n[i], key + "[" + num(i) + "]", show(n[i]), exp);
    for (int j = 0; j < C; ++j) {
      double v = 0;
      bool ok = n[i][j].IsScalar();
      if (ok) {
        try {
          v = n[i][j].as<double>();
        } catch (const YAML::Exception&) {
          ok = false;
        }
      }
      if (!ok || !std::isfinite(v)) fail(c, n[i][j], key + "[" + num(i) + "][" + num(j) + "]", show(n[i][j]), "a finite number");
      m(i, j) = v;
    }
  }
  return m;
}

HinfGeneralWeights read_general_weights(const Context& c, YAML::Node n, const std::string& path) {
  MapReader r(c, n, path);
  HinfGeneralWeights w;
  for (const char* k : {"Q", "S", "R", "gamma"})
    if (!r.has(k)) fail(c, n, r.key(k), "nothing", "Q (12x12), S (12x4), R (4x4) and gamma");
  w.Q = read_matrix<12, 12>(c, r.node("Q"), r.key("Q"));
  w.S = read_matrix<12, 4>(c, r.node("S"), r.key("S"));
  w.R = read_matrix<4, 4>(c, r.node("R"), r.key("R"));
  w.gamma = r.number("gamma", 0.0);
  r.finish();
  try {
    synthesize_hinf(w);
  } catch (const HinfInfeasible& e) {
    throw ConfigError(c.where(n, path) + ": " + path + ": " + e.what());
  }
  return w;
}

Disturbance read_disturbance(const Context& c, YAML::Node n, const std::string& path) {
  MapReader r(c, n, path);
  Disturbance d;
  const std::string type = r.choice("type", "step");
  d.type = type == "step"               ? DisturbanceType::step
           : type == "ramp"             ? DisturbanceType::ramp
           : type == "pulse"            ? DisturbanceType::pulse
           : type == "one_minus_cosine" ? DisturbanceType::one_minus_cosine
                                        : DisturbanceType::dryden;
  d.t_s = r.number("t_s", 0.0);
  if (d.type == DisturbanceType::dryden) {
    d.duration_s = r.number("duration_s", 0.0);
    d.airspeed_mps = r.number("airspeed_mps", d.airspeed_mps);
    d.altitude_m = r.number("altitude_m", d.altitude_m);
    if (d.altitude_m > 304.8) fail(c, r.node("altitude_m"), r.key("altitude_m"), num(d.altitude_m), "at most 304.8 m (1000 ft)");
    d.wind_speed_20ft_mps = r.number("wind_speed_20ft_mps", d.wind_speed_20ft_mps);
    d.seed = static_cast<unsigned long>(r.integer("seed", 1));
    for (const char* k : {"force_n", "moment_nm"})
      if (r.has(k)) fail(c, r.node(k), r.key(k), show(r.node(k)), "no force or moment: Dryden turbulence acts through plant.linear_drag_nspm");
    r.finish();
    return d;
  }
  if (d.type != DisturbanceType::step) {
    if (!r.has("duration_s")) fail(c, n, r.key("duration_s"), "nothing", "a duration > 0 [s] for a " + type);
    d.duration_s = r.number("duration_s", 0.0);
    if (!(d.duration_s > 0))
      fail(c, r.node("duration_s"), r.key("duration_s"), show(r.node("duration_s")), "a duration > 0 [s] for a " + type);
  } else if (r.has("duration_s")) {
    fail(c, r.node("duration_s"), r.key("duration_s"), show(r.node("duration_s")),
         "no duration for a step (it is persistent); use type: pulse");
  }
  d.force_n = r.vector<3>("force_n", Vector3d::Zero());
  d.moment_nm = r.vector<3>("moment_nm", Vector3d::Zero());
  r.finish();
  return d;
}

/// What a section's own code does at a key of the walk: read it instead (a list, the rotor table), or
/// check it right after the walk read it (for a nested section: after its keys, before its finish()).
/// Keyed by the dotted key; each is given the reader of the key's section (of the section itself, after).
using Hook = std::function<void(MapReader&)>;
struct Hooks {
  std::map<std::string, Hook> instead, after;
};

/// Reads every declared key below `r`'s section through its binding, in declared order: a key that does
/// not apply to the scenario as read so far is not read (given, it is refused naming its reader, or left
/// for finish() to report unknown), a nested section is walked in turn, and a key without a binding is
/// left to its section's code (a hook, or code before or after the walk).
void walk(const Context& c, MapReader& r, Scenario& s, const Hooks& h) {
  const std::string& section = r.path();
  for (const Field* first : section_fields(section)) {
    const Field& f = active_declaration(*first, s);
    const std::string k = f.key.substr(section.empty() ? 0 : section.size() + 1);
    if (!applies(f, s)) {
      // The file's own controller's key under a --set controller.type that reads another: kept unread.
      if (c.kept_for_file_controller(f.owners, f.key) && r.self().IsMap() && r.self()[k].IsDefined()) r.allow(k);
      else r.refuse_if_present(k);
      continue;
    }
    const auto run = [&](const std::map<std::string, Hook>& hooks, MapReader& at) {
      const auto it = hooks.find(f.key);
      if (it != hooks.end()) it->second(at);
      return it != hooks.end();
    };
    if (run(h.instead, r)) continue;
    if (f.bind.nested) {
      MapReader sub(c, r.node(k), f.key);
      walk(c, sub, s, h);
      run(h.after, sub);
      sub.finish();
      continue;
    }
    if (f.bind.bound() && r.has(k)) f.bind.set(s, r.value(k, f));
    run(h.after, r);
  }
}

/// What one section leaves for a later one's checks.
struct Loading {
  bool preset_rotors = false;  // a preset brings rotors: plant.actuator defaults to them
  YAML::Node aero_node;        // vehicle.aero, for a message about it once the actuator is known
  YAML::Node arm_node;         // vehicle.arm_length_m when written, checked against a rotor table
  bool arm_written = false;
};

void read_vehicle(const Context& c, MapReader& top, Scenario& s, Loading& l, const Hooks& h) {
  MapReader v(c, top.node("vehicle"), "vehicle");
  if (v.has("preset")) {
    std::string names;
    for (const VehiclePreset& p : vehicle_presets()) names += (names.empty() ? "" : "|") + p.name;
    const std::string name = v.text("preset", "");
    const VehiclePreset* preset = find_vehicle_preset(name);
    if (!preset) fail(c, v.node("preset"), v.key("preset"), "'" + name + "'", "one of " + names);
    s.vehicle = preset->vehicle;  // every field below may override it
    s.plant.actuator = preset->actuator;
    l.preset_rotors = true;
  }
  // The paper's Table 1 inertia (the default) has Izz = 0.0084 > Ixx + Iyy = 0.008, which no rigid body
  // has, and RotorPy's Crazyflie (the crazyflie2 preset) Izz = 2.89e-5 > 2 x 1.43e-5. An inertia taken
  // from such a source unchanged is flown as given (inertia_check defaults to positive_definite); one a
  // scenario writes must be a rigid body's unless the scenario says inertia_check: positive_definite.
  const auto rigid = [](const Vector3d& J) {
    for (int i = 0; i < 3; ++i)
      if (J[i] > (J[(i + 1) % 3] + J[(i + 2) % 3]) * (1 + 1e-12)) return false;
    return true;
  };
  s.rigid_body_inertia = v.has("inertia_kgm2") || rigid(s.vehicle.inertia_kgm2);
  walk(c, v, s, h);
  l.aero_node = v.node("aero");
  l.arm_written = v.has("arm_length_m");
  if (l.arm_written) l.arm_node = v.node("arm_length_m");
  if (s.rigid_body_inertia) {
    // A rigid body's principal moments obey the triangle inequality (I_x = ∫(y² + z²) dm ≤ I_y + I_z,
    // equal for a lamina). Relative slack 1e-12: a lamina written in decimals rounds either way.
    const Vector3d& J = s.vehicle.inertia_kgm2;
    for (int i = 0; i < 3; ++i) {
      const double others = J[(i + 1) % 3] + J[(i + 2) % 3];
      if (J[i] > others * (1 + 1e-12))
        fail(c, v.node("inertia_kgm2"), v.key("inertia_kgm2"),
             v.has("inertia_kgm2") ? show(v.node("inertia_kgm2"))
                                   : "[" + num(J[0]) + ", " + num(J[1]) + ", " + num(J[2]) + "] (not written: the default or the preset's)",
             "principal moments of a rigid body: each at most the sum of the other two (" +
                 std::string("xyz").substr(i, 1) + ": " + num(J[i]) + " > " + num(others) +
                 "); or set vehicle.inertia_check: positive_definite to fly a model that is not one (the paper's Table 1 is not)");
    }
  }
  v.finish();
}

/// plant.actuator.layout or plant.actuator.rotors (rotors mode): the rotor table as written, or the
/// layout shorthand's expansion (a preset's table unless the scenario gives either).
void read_rotor_table(const Context& c, MapReader& a, ActuatorParams& ap, const Loading& l) {
  if (a.has("layout") && a.has("rotors"))
    fail(c, a.node("layout"), a.key("layout"), show(a.node("layout")),
         "no value beside plant.actuator.rotors (the layout is a shorthand for a rotor table: give one of them)");
  if (a.has("layout")) {
    ap.layout = a.choice("layout", "plus") == "plus" ? RotorLayout::plus : RotorLayout::x;
  } else if (a.has("rotors")) {
    const YAML::Node rows = a.node("rotors");
    if (!rows.IsSequence() || rows.size() != 4)
      fail(c, rows, a.key("rotors"), show(rows),
           "a list of 4 rotors {position_m: [x, y, z], direction: +1|-1} (quadtrack flies quadrotors)");
    ap.layout = RotorLayout::table;
    for (std::size_t k = 0; k < 4; ++k) {
      const std::string path = a.key("rotors") + "[" + num(k) + "]";
      MapReader w(c, rows[k], path);
      RotorSpec& r = ap.rotors[k];
      if (!w.has("position_m")) fail(c, rows[k], path + ".position_m", "nothing", "a list of 3 numbers [m]");
      r.position_m = w.vector<3>("position_m", Vector3d::Zero());
      if (!w.has("direction"))
        fail(c, rows[k], path + ".direction", "nothing",
             "+1 (drag torque on the body along +z_B: spins clockwise seen from above) or -1");
      // A plain number equal to +1 or -1 (1.0 too, as a float array from Python writes it).
      const YAML::Node d = w.node("direction");
      double value = 0.0;
      if (d.IsScalar() && d.Tag() == "?" && plain_decimal(d)) {
        try {
          value = d.as<double>();
        } catch (const YAML::Exception&) {
          value = 0.0;
        }
      }
      if (value == 1.0 || value == -1.0) {
        r.direction = value > 0 ? 1 : -1;
      } else {
        fail(c, d, path + ".direction", show(d), "+1 (drag torque on the body along +z_B: spins clockwise seen from above) or -1");
      }
      r.thrust_coefficient = w.number("thrust_coefficient_n_s2", 0.0);
      r.moment_coefficient = w.number("moment_coefficient_nm_s2", 0.0);
      w.finish();
    }
  } else if (!l.preset_rotors) {
    ap.layout = RotorLayout::plus;
  }
  // The datasheet model (thrust k_F ω², drag torque k_M ω², motor lag on ω) derives the thrust-level
  // keys, so giving them too would be ambiguous; without it, its own keys mean nothing.
  if (a.has("thrust_coefficient_n_s2") || ap.thrust_coefficient > 0) {
    for (const char* k : {"rotor_thrust_min_n", "rotor_thrust_max_n", "drag_to_thrust_m"})
      if (a.has(k))
        fail(c, a.node(k), a.key(k), show(a.node(k)),
             "no value: with thrust_coefficient_n_s2 (k_F) the rotor thrusts are k_F w^2 and the drag-to-thrust "
             "ratio is k_M/k_F; set rotor_speed_min_radps / rotor_speed_max_radps / moment_coefficient_nm_s2 instead");
  } else {
    for (const char* k : {"moment_coefficient_nm_s2", "rotor_speed_min_radps", "rotor_speed_max_radps"})
      if (a.has(k)) fail(c, a.node(k), a.key(k), show(a.node(k)), "no value without thrust_coefficient_n_s2 (the speed model's k_F)");
  }
}

void read_actuator(const Context& c, MapReader& a, Scenario& s, const Loading& l) {
  ActuatorParams& ap = s.plant.actuator;
  if (l.preset_rotors) ap.mode = ActuatorMode::rotors;  // the default mode with a preset
  Hooks h;
  h.instead["plant.actuator.layout"] = [&](MapReader&) { read_rotor_table(c, a, ap, l); };
  h.instead["plant.actuator.rotors"] = [](MapReader&) {};  // read with the layout
  h.after["plant.actuator.thrust_max_n"] = [&](MapReader&) {
    if (ap.thrust_max_n <= ap.thrust_min_n)
      fail(c, a.node("thrust_max_n"), a.key("thrust_max_n"), num(ap.thrust_max_n), "a thrust above thrust_min_n = " + num(ap.thrust_min_n));
  };
  h.after["plant.actuator.rotor_thrust_max_n"] = [&](MapReader&) {
    if (!a.has("thrust_coefficient_n_s2") && ap.rotor_thrust_max_n <= ap.rotor_thrust_min_n)
      fail(c, a.node("rotor_thrust_max_n"), a.key("rotor_thrust_max_n"), num(ap.rotor_thrust_max_n), "a thrust above rotor_thrust_min_n");
  };
  h.after["plant.actuator.rotor_speed_max_radps"] = [&](MapReader&) {
    if (ap.rotor_speed_max_radps <= ap.rotor_speed_min_radps)
      fail(c, a.node("rotor_speed_max_radps"), a.key("rotor_speed_max_radps"), num(ap.rotor_speed_max_radps),
           "a speed above rotor_speed_min_radps = " + num(ap.rotor_speed_min_radps));
  };
  walk(c, a, s, h);
  if (ap.speed_model()) ap.derive_from_speed_model();
  if (ap.layout == RotorLayout::table && ap.mode == ActuatorMode::rotors)
    for (std::size_t k = 0; k < 4; ++k)
      for (const char* key : {"thrust_coefficient_n_s2", "moment_coefficient_nm_s2"})
        if ((key[0] == 't' ? ap.rotors[k].thrust_coefficient : ap.rotors[k].moment_coefficient) > 0 && !ap.speed_model())
          fail(c, a.node("rotors")[k][key], a.key("rotors") + "[" + num(k) + "]." + key, show(a.node("rotors")[k][key]),
               "no value without plant.actuator.thrust_coefficient_n_s2 (the speed model's k_F; the thrust-level "
               "model's yaw torque per unit thrust is drag_to_thrust_m)");
  if (s.vehicle.aero.enabled && s.vehicle.aero.rotor_terms() && !ap.speed_model())
    fail(c, l.aero_node["enabled"].IsDefined() ? l.aero_node["enabled"] : l.aero_node, "vehicle.aero.enabled", "true",
         "false here, or the speed model (plant.actuator.mode: rotors with thrust_coefficient_n_s2): the rotor terms "
         "(rotor_drag, induced_inflow, translational_lift, flapping_moment) act on the rotor speeds; set those 0 "
         "for parasitic drag alone");
  a.finish();
}

void read_plant(const Context& c, MapReader& top, Scenario& s, const Loading& l) {
  MapReader p(c, top.node("plant"), "plant");
  MapReader a(c, p.node("actuator"), "plant.actuator");
  Hooks h;
  h.instead["plant.inertia_scale"] = [&](MapReader&) {  // one factor, or one per axis
    if (p.has("inertia_scale") && p.node("inertia_scale").IsSequence())
      s.plant.inertia_scale = p.vector<3>("inertia_scale", Vector3d::Ones());
    else
      s.plant.inertia_scale = Vector3d::Constant(p.number("inertia_scale", 1.0));
  };
  h.instead["plant.actuator"] = [&](MapReader&) { read_actuator(c, a, s, l); };
  walk(c, p, s, h);
  p.finish();
  try {
    s.plant_params().validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(c.where(top.node("plant"), "plant") + ": plant: " + e.what());
  }
  const ActuatorParams& ap = s.plant.actuator;
  if (ap.mode != ActuatorMode::rotors || ap.layout != RotorLayout::table) return;
  // A rotor table places the rotors itself; the arm length then only describes the vehicle (animate
  // draws it), so it must be the table's: derived when not written, refused when it disagrees.
  double hub = 0.0;
  for (const RotorSpec& r : ap.rotors) hub = std::max(hub, std::hypot(r.position_m.x(), r.position_m.y()));
  if (l.arm_written) {
    if (std::abs(s.vehicle.arm_length_m - hub) > 1e-6 * hub)
      fail(c, l.arm_node, "vehicle.arm_length_m", show(l.arm_node),
           "the rotor table's hub distance " + rounded_number(hub, 9) + " m, to 1e-6 of it (the rotors come from " +
               (a.has("rotors") ? std::string("plant.actuator.rotors") : "the preset's table") +
               ", which places them; set plant.actuator.layout: x|plus to place them at an arm length)");
    return;
  }
  // The derived arm length must lie in the key's own range, or the scenario.yaml a run writes would not
  // load again.
  const Range& range = field("vehicle.arm_length_m").range;
  if (!range.admits(hub))
    fail(c, a.node("rotors"), "plant.actuator.rotors", a.has("rotors") ? show(a.node("rotors")) : "the preset's table",
         "rotor hubs whose largest distance from the centre of mass in the xy-plane (" + num(hub) +
             " m here) is what vehicle.arm_length_m admits: " + range.expected("m"));
  s.vehicle.arm_length_m = hub;
}

void read_waypoints(const Context& c, MapReader& r, ReferenceParams& rp) {
  const YAML::Node pts = r.node("points");
  if (!pts.IsSequence() || pts.size() == 0)
    fail(c, pts, r.key("points"), show(pts), "a list of {t_s, position_m[, yaw_rad]} with at least one point");
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const std::string path = r.key("points") + "[" + num(k) + "]";
    MapReader w(c, pts[k], path);
    Waypoint wp;
    if (!w.has("t_s")) fail(c, pts[k], path + ".t_s", "nothing", "a time [s]");
    wp.t_s = w.number("t_s", 0.0);
    if (k > 0 && !(wp.t_s > rp.points.back().t_s))
      fail(c, w.node("t_s"), path + ".t_s", show(w.node("t_s")), "a time after the previous point's " + num(rp.points.back().t_s) + " s");
    if (!w.has("position_m")) fail(c, pts[k], path + ".position_m", "nothing", "a list of 3 numbers [m]");
    wp.position_m = w.vector<3>("position_m", Vector3d::Zero());
    if (k == 0) rp.points_yaw_given = w.has("yaw_rad");  // a yaw on every point or on none, as the first
    const bool y = rp.points_yaw_given;
    if (w.has("yaw_rad") != y)
      fail(c, y ? pts[k] : w.node("yaw_rad"), path + ".yaw_rad", y ? "nothing" : show(w.node("yaw_rad")),
           std::string(y ? "a yaw [rad], as reference.points[0] gives one" : "no yaw, as reference.points[0] gives none") +
               " (give yaw_rad on every point or on none)");
    if (y) wp.yaw_rad = w.number("yaw_rad", 0.0);
    w.finish();
    rp.points.push_back(wp);
  }
}

void read_reference(const Context& c, MapReader& top, Scenario& s, const YAML::Node& root) {
  if (!top.has("reference") && c.reference_optional) {
    // A controller for another simulator's loop, every update bringing its own setpoint: no path here.
    s.reference_given = false;
    s.reference.type = ReferenceType::hover;
    return;
  }
  if (!top.has("reference")) fail(c, root, "reference", "nothing", "a reference with a type");
  MapReader r(c, top.node("reference"), "reference");
  if (!r.has("type")) fail(c, top.node("reference"), "reference.type", "nothing", "one of helix|circle3d|lemniscate|hover|waypoints");
  Hooks h;
  h.instead["reference.points"] = [&](MapReader&) { read_waypoints(c, r, s.reference); };
  walk(c, r, s, h);
  r.finish();
}

void read_inner(const Context& c, MapReader& ctl, Scenario& s, const Hooks& hooks) {
  MapReader in(c, ctl.node("inner"), "controller.inner");
  if (in.has("weights") && in.has("channel_weights"))
    fail(c, in.node("channel_weights"), in.key("channel_weights"), show(in.node("channel_weights")),
         "either controller.inner.weights or controller.inner.channel_weights, not both");
  for (const char* form : {"weights", "channel_weights"}) {
    if (!in.has(form)) continue;
    for (const char* k : {"omega1", "omega2", "omega3", "omega_u", "gamma"})
      if (in.has(k))
        fail(c, in.node(k), in.key(k), show(in.node(k)), std::string("either the four omegas (eq. 28) or controller.inner.") + form + ", not both");
  }
  // The weights' forms first: the four omegas apply only without them.
  if (in.has("weights")) s.inner.general = read_general_weights(c, in.node("weights"), in.key("weights"));
  if (in.has("channel_weights")) {
    MapReader cw(c, in.node("channel_weights"), in.key("channel_weights"));
    for (const char* k : {"omega1", "omega2", "omega3", "omega_u", "gamma"})
      if (!cw.has(k)) fail(c, in.node("channel_weights"), cw.key(k), "nothing", "omega1, omega2, omega3, omega_u ([z, phi, theta, psi] each) and gamma");
    s.inner.channels.emplace();
    walk(c, cw, s, hooks);
    const HinfChannelWeights& ch = *s.inner.channels;
    validated_at(c, cw, [&] { ch.validate(); });  // gamma > omega_u on every channel
    try {
      synthesize_hinf(channel_general_weights(ch));
    } catch (const HinfInfeasible& e) {
      throw ConfigError(c.where(in.node("channel_weights"), in.key("channel_weights")) + ": " + in.key("channel_weights") + ": " + e.what());
    }
    cw.finish();
    s.inner.general = channel_general_weights(ch);
  }
  Hooks h = hooks;
  h.instead["controller.inner.weights"] = h.instead["controller.inner.channel_weights"] = [](MapReader&) {};  // read above
  walk(c, in, s, h);
  if (!s.inner.general) validated_at(c, in, [&] { s.inner.weights.validate(); });  // gamma > omega_u: HinfWeights::validate
  in.finish();
}

void read_outer(const Context& c, MapReader& ctl, Scenario& s, const Hooks& hooks) {
  MapReader out(c, ctl.node("outer"), "controller.outer");
  OuterParams& o = s.outer;
  Hooks h = hooks;
  h.after["controller.outer.thrust_max_n"] = [&](MapReader&) {
    const ZWeights& z = s.outer_z;
    if (z.thrust_min_n && z.thrust_max_n && !(*z.thrust_min_n < *z.thrust_max_n))
      fail(c, out.node("thrust_max_n"), out.key("thrust_max_n"), num(*z.thrust_max_n), "a thrust > thrust_min_n = " + num(*z.thrust_min_n));
  };
  walk(c, out, s, h);
  // A key the loop never reads is refused, not accepted without a word: the user meant something else.
  // Except a file's key whose mode a --set switched off (`--set controller.outer.prefilter=false` on a
  // file that gives the prefilter's bandwidth): the file is written for the other mode, the key waits.
  auto no_effect = [&](const char* key, const char* mode, const std::string& because) {
    const std::string k = std::string("controller.outer.") + key, m = std::string("controller.outer.") + mode;
    if (out.has(key) && (c.overridden.count(k) || !c.overridden.count(m)))
      fail(c, out.node(key), out.key(key), show(out.node(key)), "nothing here: " + because);
  };
  if (o.tilt_handling == TiltHandling::clamp)
    for (const char* k : {"tilt_faces", "max_accel_rate_mps3"})
      no_effect(k, "tilt_handling", "it has no effect with tilt_handling: clamp (only the constrained loop reads it); "
                                    "remove it, or set controller.outer.tilt_handling: constrained");
  if (!o.prefilter)
    no_effect("prefilter_bandwidth_radps", "prefilter", "it has no effect with prefilter: false; remove it, or set "
                                                        "controller.outer.prefilter: true");
  validated_at(c, out, [&] { o.validate(); });  // N2 >= Nu and the rest: OuterParams::validate
  try {
    whole_ratio(o.dt_s, 1.0 / s.inner.rate_hz, "dt");
  } catch (const std::invalid_argument&) {
    fail(c, out.node("dt_s"), out.key("dt_s"), num(o.dt_s), "a whole multiple of the inner period 1/rate_hz = " + num(1.0 / s.inner.rate_hz) + " s");
  }
  out.finish();
}

void read_controller(Context& c, MapReader& top, Scenario& s, const Hooks& hooks) {
  MapReader ctl(c, top.node("controller"), "controller");
  s.controller = ctl.choice("type", "underactuated_hinf", controller_names());
  c.controller = s.controller;
  // Controllers registered from outside the built-in sections: their generic parameters, with ranges.
  Hooks h = hooks;
  for (const ControllerEntry& entry : registered_controllers()) {
    if (entry.generic.empty()) continue;
    h.instead["controller." + entry.name] = [](MapReader&) {};
    MapReader g(c, ctl.node(entry.name), "controller." + entry.name);
    for (const GenericParam& p : entry.generic) s.extra_params[g.key(p.key)] = g.number(p.key, p.default_value);
    g.finish();
  }
  // The rate loop's design lag: the motors' time constant when the plant models them.
  s.cascade.actuator_lag_s = s.plant.actuator.mode == ActuatorMode::rotors ? s.plant.actuator.motor_time_constant_s : 0.0;
  h.after["controller.cascade_pid"] = [&](MapReader& cp) {
    const CascadePidParams& k = s.cascade;
    for (const char* key : {"attitude_rate_hz", "position_rate_hz"}) {
      const double rate = std::string(key) == "attitude_rate_hz" ? k.attitude_rate_hz : k.position_rate_hz;
      try {
        whole_ratio(1.0 / rate, 1.0 / k.rate_hz, key);
      } catch (const std::invalid_argument&) {
        fail(c, cp.node(key), cp.key(key), num(rate), "a rate that divides rate_hz = " + num(k.rate_hz));
      }
    }
  };
  h.instead["controller.type"] = [](MapReader&) {};  // read above: the other keys are read for it
  h.instead["controller.inner"] = [&](MapReader&) { read_inner(c, ctl, s, hooks); };
  h.instead["controller.outer"] = [&](MapReader&) { read_outer(c, ctl, s, hooks); };
  walk(c, ctl, s, h);
  ctl.finish();
}

void read_disturbances(const Context& c, MapReader& top, Scenario& s) {
  const YAML::Node ds = top.node("disturbances");
  if (!ds.IsDefined() || ds.IsNull()) return;
  if (!ds.IsSequence()) fail(c, ds, "disturbances", show(ds), "a list of disturbances");
  for (std::size_t k = 0; k < ds.size(); ++k) s.disturbances.push_back(read_disturbance(c, ds[k], "disturbances[" + num(k) + "]"));
}

/// The step against the controller's period, the log's rate, the sensor delay and the run's length.
void check_simulation(const Context& c, MapReader& sim, const MapReader& top, const Scenario& s) {
  const double controller_rate = controller_entry(s.controller).rate_hz(s);
  try {
    whole_ratio(1.0 / controller_rate, s.sim_dt_s, "dt");
  } catch (const std::invalid_argument&) {
    fail(c, sim.node("dt_s"), sim.key("dt_s"), num(s.sim_dt_s), "a step that divides the controller period 1/" + num(controller_rate) + " s");
  }
  try {
    whole_ratio(1.0 / s.log_rate_hz, s.sim_dt_s, "dt");
  } catch (const std::invalid_argument&) {
    fail(c, sim.node("log_rate_hz"), sim.key("log_rate_hz"), num(s.log_rate_hz),
         "a rate whose period is a whole number of simulation steps (dt_s = " + num(s.sim_dt_s) + " s)");
  }
  if (s.sensors.delay_s >= s.duration_s)
    fail(c, top.self()["sensors"], "sensors.delay_s", num(s.sensors.delay_s),
         "a delay shorter than the run (duration_s = " + num(s.duration_s) + " s): the controllers would see only the initial state");
  if (s.sensors.delay_s > 0) {
    const double steps = s.sensors.delay_s / s.sim_dt_s;
    if (std::abs(steps - std::round(steps)) > 1e-9 * std::max(1.0, steps) || steps > 1e6)
      fail(c, top.self()["sensors"], "sensors.delay_s", num(s.sensors.delay_s),
           "a whole number of simulation steps (dt_s = " + num(s.sim_dt_s) + " s), at most 1e6");
  }
  const YAML::Node duration = top.self()["duration_s"];
  if (s.duration_s / s.sim_dt_s > 1e8) fail(c, duration, "duration_s", num(s.duration_s), "at most 1e8 simulation steps");
  // A run is at least one step long, and its log holds a row after the first.
  const double steps = s.duration_s / s.sim_dt_s;  // the simulator flies round(steps): refuse what it would change
  if (std::abs(steps - std::round(steps)) > 1e-9 * std::max(1.0, steps) && steps >= 1)
    fail(c, duration, "duration_s", num(s.duration_s),
         "a whole number of simulation steps (simulation.dt_s = " + num(s.sim_dt_s) + " s), e.g. " + num(std::round(steps) * s.sim_dt_s) + " s");
  if (s.duration_s < s.sim_dt_s * (1 - 1e-12))
    fail(c, duration, "duration_s", num(s.duration_s), "at least one simulation step (simulation.dt_s = " + num(s.sim_dt_s) + " s)");
  if (1.0 / s.log_rate_hz > s.duration_s * (1 + 1e-12))
    fail(c, sim.node("log_rate_hz"), sim.key("log_rate_hz"), num(s.log_rate_hz),
         "a rate of at least one row per run after the first: >= 1/duration_s = " + num(1.0 / s.duration_s) + " Hz");
}

void read_uncertain_parameters(const Context& c, MapReader& u, Scenario& s) {
  UncertaintySet& us = s.uncertainty;
  const YAML::Node params = u.node("parameters");
  if (!params.IsMap() || params.size() == 0) fail(c, params, u.key("parameters"), show(params), "a mapping of parameter: [lo, hi] factors");
  MapReader pr(c, params, u.key("parameters"));
  for (const char* known : kUncertainParameters) pr.allow(known);
  for (const auto& kv : params) {
    const std::string name = kv.first.as<std::string>();
    if (std::find(kUncertainParameters.begin(), kUncertainParameters.end(), name) == kUncertainParameters.end()) continue;
    const Eigen::Vector2d r = pr.vector<2>(name, Eigen::Vector2d::Ones());
    if (!(r[1] >= r[0])) fail(c, pr.node(name), pr.key(name), show(pr.node(name)), "[lo, hi] with lo <= hi");
    us.names.push_back(name);
    us.ranges.emplace_back(r[0], r[1]);
  }
  pr.finish();  // reports any name that is not a known parameter
  // A parameter the chosen plant does not have would be sampled to no effect: refused, with why.
  const ActuatorParams& ap = s.plant.actuator;
  for (const std::string& name : us.names) {
    std::string why;
    if ((name == "motor_time_constant" || name == "drag_to_thrust") && ap.mode == ActuatorMode::wrench)
      why = "the plant is in wrench mode (plant.actuator.mode), which has no motors";
    else if (name == "motor_time_constant" && ap.motor_time_constant_s == 0)
      why = "plant.actuator.motor_time_constant_s is 0: a factor on no lag is no lag";
    else if (name == "drag_to_thrust" && ap.speed_model())
      why = "the datasheet rotor model derives the drag-to-thrust ratio from k_M/k_F; vary them instead";
    else if (name == "cross_inertia" && s.plant.cross_inertia_kgm2.isZero(0))
      why = "plant.cross_inertia_kgm2 is zero: a factor on zero is zero";
    if (!why.empty()) fail(c, pr.node(name), pr.key(name), show(pr.node(name)), "a parameter that changes this plant; " + why);
  }
}

Scenario read_scenario(const YAML::Node& root, Context& c) {
  Scenario s;
  s.source_file = c.file;
  MapReader top(c, root, "");
  if (!root.IsMap()) fail(c, root, "(top level)", show(root), "a mapping with the scenario keys");
  Loading l;
  Hooks h;
  h.after["name"] = [&](MapReader&) {
    if (!valid_scenario_name(s.name))
      fail(c, top.node("name"), "name", show(top.node("name")),
           "a plain name: 1 to 100 letters, digits, '.', '_' or '-', starting with a letter or digit (it names "
           "output directories such as results/<name>; put free text in description)");
  };
  h.instead["vehicle"] = [&](MapReader&) { read_vehicle(c, top, s, l, h); };
  h.instead["plant"] = [&](MapReader&) { read_plant(c, top, s, l); };
  h.after["initial_state.euler_rad"] = [&](MapReader& i) {
    // The Euler-angle laws stop at |φ|, |θ| = π/2, and the plant's quaternion can round an angle a hair
    // below it onto it: an initial state must keep 1e-3 rad from the singularity, or the run ends at t = 0.
    const Vector3d& e = s.initial_state.euler_rad;
    if (std::abs(e.x()) > std::numbers::pi / 2 - 1e-3 || std::abs(e.y()) > std::numbers::pi / 2 - 1e-3)
      fail(c, i.node("euler_rad"), i.key("euler_rad"), show(i.node("euler_rad")),
           "roll and pitch within pi/2 - 0.001 = " + num(std::numbers::pi / 2 - 1e-3) + " rad of level (the Euler angles' singularity)");
  };
  h.after["initial_state.body_rate_radps"] = [&](MapReader& i) { check_initial_rates(c, i, s); };
  h.after["wind.steady_mps"] = [&](MapReader& wind) { check_steady_wind(c, wind, s); };
  h.instead["reference"] = [&](MapReader&) { read_reference(c, top, s, root); };
  h.instead["controller"] = [&](MapReader&) { read_controller(c, top, s, h); };
  h.instead["disturbances"] = [&](MapReader&) { read_disturbances(c, top, s); };
  h.after["simulation"] = [&](MapReader& sim) { check_simulation(c, sim, top, s); };
  h.instead["uncertainty"] = [&](MapReader&) {
    if (!top.has("uncertainty")) return;
    MapReader u(c, top.node("uncertainty"), "uncertainty");
    Hooks uh;
    uh.instead["uncertainty.parameters"] = [&](MapReader&) { read_uncertain_parameters(c, u, s); };
    walk(c, u, s, uh);
    u.finish();
    // Whether any sample can fly is checked by the commands that use the plan (check_campaign), once
    // their own options (--samples, --seed, --sampling) have changed it.
  };
  h.after["metrics.window_s"] = [&](MapReader& m) {
    if (m.has("window_s") && (!(s.metrics_window_end_s > s.metrics_window_start_s) || s.metrics_window_start_s >= s.duration_s))
      fail(c, m.node("window_s"), m.key("window_s"), show(m.node("window_s")), "[start, end] with start < end and start < duration_s");
  };
  walk(c, top, s, h);
  top.finish();
  return s;
}

/// Builds what a run builds from the controller section (the MPC's DARE, the H∞ gains, the reference) so
/// that a design that cannot be built is a configuration error at load, named by its key, in every
/// command alike — not an internal error once a run starts.
void check_design(const Scenario& s, const YAML::Node& root, const Context& c) {
  const YAML::Node ref_node = root.IsMap() && root["reference"].IsDefined() ? root["reference"] : root;
  std::shared_ptr<const Reference> reference;
  try {
    reference = make_reference(s.reference);
  } catch (const std::invalid_argument& e) {
    // "reference.points[3].t_s = 2: expected ...": the key the message starts with.
    const std::string what = e.what();
    const std::string key = what.rfind("reference", 0) == 0 ? what.substr(0, what.find_first_of(" :")) : "reference";
    throw ConfigError(c.where(ref_node, key) + ": " + what);
  }
  check_reference_path(s, *reference, ref_node, c);
  std::string key = "controller";
  try {
    (void)make_controller(s);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    YAML::Node n = root.IsMap() && root["controller"].IsDefined() ? root["controller"] : root;
    if (what.rfind("controller.", 0) == 0) {
      // A message that starts with its key ("controller.outer.attitude_update = inner: ..."): that key, at
      // its own line when the file (or a --set) gives it, else at the nearest section that is there.
      key = what.substr(0, what.find_first_of(" :="));
      YAML::Node at = root;
      std::size_t from = 0;
      while (at.IsMap() && from < key.size()) {
        const std::size_t dot = key.find('.', from);
        const YAML::Node next = at[key.substr(from, dot == std::string::npos ? std::string::npos : dot - from)];
        if (!next.IsDefined()) break;
        at.reset(next);
        if (at.Mark().line >= 0) n.reset(at);
        from = dot == std::string::npos ? key.size() : dot + 1;
      }
      throw ConfigError(c.where(n, key) + ": the controller cannot be built from these settings: " + what);
    }
    if (what.find("dare") != std::string::npos) key = "controller.outer";
    else if (what.find("care") != std::string::npos || what.find("hinf") != std::string::npos) key = "controller.inner";
    throw ConfigError(c.where(n, key) + ": " + key + ": the controller cannot be built from these settings: " + what);
  }
  // A design that builds may still have no solution: gains that overflow (ω1 = 1e-80), a pole that is not
  // finite. Its controller would reject every update; refuse it here, as `gains` reports it.
  if (const auto& entry = controller_entry(s.controller); entry.gains) {
    const GainsReport g = entry.gains(s);
    const std::string why = !g.no_solution.empty() ? g.no_solution : beyond_arithmetic(g, entry.unit_roundoff);
    if (!why.empty()) {
      const YAML::Node n = root.IsMap() && root["controller"].IsDefined() ? root["controller"] : root;
      throw ConfigError(c.where(n, g.key) + ": " + g.key + ": the design has no solution for these settings: " + why);
    }
  }
}

Scenario load(YAML::Node root, Context& c, const std::vector<std::string>& overrides) {
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  check_tree(root, "", [&](const YAML::Node& n) { return c.where(n, ""); });
  // The controller the file was written for (before --set): its sections stay valid under a switch.
  if (root.IsMap() && root["controller"].IsMap() && root["controller"]["type"].IsScalar())
    c.file_controller = root["controller"]["type"].Scalar();
  else
    c.file_controller = "underactuated_hinf";
  // The nodes an alias shares with its anchor (yaml-cpp shares one node between them): an override
  // below either place must change that place only, so the shared node is copied there first.
  std::set<long> aliased;
  if (!overrides.empty()) {  // only an override can write through an alias
    std::map<long, int> seen;
    std::function<void(const YAML::Node&)> walk = [&](const YAML::Node& n) {
      if (n.Mark().pos >= 0 && ++seen[n.Mark().pos] > 1) {
        aliased.insert(n.Mark().pos);
        return;  // its children were counted the first time
      }
      if (n.IsMap())
        for (const auto& kv : n) walk(kv.second);
      else if (n.IsSequence())
        for (const auto& e : n) walk(e);
    };
    walk(root);
  }
  for (const std::string& o : overrides) apply_override(root, o, c, aliased);
  try {
    Scenario s = read_scenario(root, c);
    apply_defaults(s, root, c);
    check_design(s, root, c);
    return s;
  } catch (const YAML::Exception& e) {
    // A value of a shape no reader expected (e.g. a mapping used as a key): still the file's fault.
    std::ostringstream os;
    os << c.file;
    if (e.mark.line >= 0) os << ":" << e.mark.line + 1 << ":" << e.mark.column + 1;
    os << ": invalid scenario: " << e.msg;
    throw ConfigError(os.str());
  }
}

}  // namespace

void check_campaign(const Scenario& s) {
  if (s.uncertainty.empty()) return;
  if (const auto why = no_sample_flies(s, s.uncertainty, draw_samples(s.uncertainty)))
    throw ConfigError(s.source_file + ": uncertainty: " + *why);
}

bool valid_scenario_name(const std::string& name) {
  if (name.empty() || name.size() > 100 || !std::isalnum(static_cast<unsigned char>(name[0]))) return false;
  for (char ch : name) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (!(u < 0x80 && (std::isalnum(u) || ch == '.' || ch == '_' || ch == '-'))) return false;
  }
  return true;
}

Scenario load_scenario_text(const std::string& text, const std::string& label,
                            const std::vector<std::string>& overrides, bool every_controller, bool reference_optional) {
  Context c;
  c.file = label;
  c.every_controller = every_controller;
  c.reference_optional = reference_optional;
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw ConfigError(label + ":" + position(text, nul) + ": a NUL byte; a scenario is YAML text, not binary data");
  if (const auto bad = first_invalid_utf8(text); bad != std::string::npos)
    throw ConfigError(label + ":" + position(text, bad) + ": a byte that is not UTF-8; save the file as UTF-8 text");
  YAML::Node root;
  try {
    int line = -1;
    if (has_second_document(text, line, label))
      throw ConfigError(label + (line >= 0 ? ":" + num(line + 1) : std::string()) +
                        ": a second YAML document (after ---); a scenario file holds exactly one");
    root = YAML::Load(text);
    check_quotes(root, text, label);
  } catch (const YAML::DeepRecursion& e) {
    std::ostringstream os;
    os << label << ":" << e.mark.line + 1 << ":" << e.mark.column + 1 << ": malformed YAML: nested deeper than the parser's limit of "
       << e.depth() << " levels; a scenario nests at most 5";
    throw ConfigError(os.str());
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << label << ":" << e.mark.line + 1 << ":" << e.mark.column + 1 << ": malformed YAML: " << e.msg;
    throw ConfigError(os.str());
  }
  return load(root, c, overrides);
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides, bool every_controller,
                       bool reference_optional) {
  std::string text;
  try {
    text = read_file(path, kMaxScenarioBytes);
  } catch (const std::runtime_error& e) {
    throw ConfigError(std::string(e.what()) + " (the scenario file)");
  }
  return load_scenario_text(text, path, overrides, every_controller, reference_optional);
}

}  // namespace quadtrack
