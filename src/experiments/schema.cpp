#include "experiments/schema.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "experiments/scenario.hpp"
#include "math/number_text.hpp"
#include "model/presets.hpp"

namespace quadtrack {

namespace {

constexpr double kBig = std::numeric_limits<double>::max();

/// A limit in a table or a message: 12 digits, more where it takes them to be the limit exactly.
std::string g(double v) { return exact_number(v, 12); }

}  // namespace

std::string markdown_cell(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (ch == '|') out += '\\';
    out += ch;
  }
  return out;
}

namespace {

std::string joined(const std::vector<std::string>& words, const char* sep) {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : sep) + w;
  return out;
}

}  // namespace

bool Range::admits(double v) const {
  if (!std::isfinite(v)) return false;
  if (kind == Kind::boolean || kind == Kind::choice || kind == Kind::text || kind == Kind::section) return false;
  if (kind == Kind::integer && v != std::floor(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

bool Range::admits(const std::string& word) const {
  for (const std::string& c : choices)
    if (c == word) return true;
  return false;
}

std::string Range::table() const {
  switch (kind) {
    case Kind::boolean: return "true|false";
    case Kind::choice: return choices.empty() ? "a registered controller" : joined(choices, "|");
    case Kind::text: return "text";
    case Kind::section: return shape;
    default: break;
  }
  const bool has_lo = lo > -kBig, has_hi = hi < kBig;
  std::string interval;
  if (has_lo && has_hi) {
    interval = std::string(lo_open ? "(" : "[") + g(lo) + ", " + g(hi) + (hi_open ? ")" : "]");
  } else if (has_lo) {
    interval = std::string(lo_open ? "> " : ">= ") + g(lo);
  } else if (has_hi) {
    interval = std::string(hi_open ? "< " : "<= ") + g(hi);
  } else {
    interval = "finite";
  }
  if (kind == Kind::integer) interval = "integer in " + interval;
  if (count > 0) interval = g(count) + " × " + interval;
  return interval;
}

std::string Range::expected(const std::string& unit) const {
  const std::string u = unit.empty() ? "" : " [" + unit + "]";
  switch (kind) {
    case Kind::boolean: return "true or false";
    case Kind::choice: return "one of " + joined(choices, "|");
    case Kind::text: return "a string";
    case Kind::section: return shape;
    default: break;
  }
  const bool has_lo = lo > -kBig, has_hi = hi < kBig;
  std::string what = kind == Kind::integer ? "an integer" : "a finite number";
  if (count > 0) what = "a list of " + g(count) + (kind == Kind::integer ? " integers" : " finite numbers");
  if (count > 0 && (has_lo || has_hi)) what += ", each";
  if (has_lo && has_hi) {
    what += std::string(" in ") + (lo_open ? "(" : "[") + g(lo) + ", " + g(hi) + (hi_open ? ")" : "]");
  } else if (has_lo) {
    what += std::string(lo_open ? " > " : " >= ") + g(lo);
  } else if (has_hi) {
    what += std::string(hi_open ? " < " : " <= ") + g(hi);
  }
  return what + u;
}

Range number_any() { return Range{}; }
Range number_gt(double lo, double hi) {
  Range r;
  r.lo = lo;
  r.lo_open = true;
  r.hi = hi;
  return r;
}
Range number_ge(double lo, double hi) {
  Range r;
  r.lo = lo;
  r.hi = hi;
  return r;
}
Range number_open(double lo, double hi) {
  Range r = number_gt(lo, hi);
  r.hi_open = true;
  return r;
}
Range number_in(double lo, double hi) { return number_ge(lo, hi); }
Range integer_in(double lo, double hi) {
  Range r = number_ge(lo, hi);
  r.kind = Range::Kind::integer;
  return r;
}
Range boolean_range() {
  Range r;
  r.kind = Range::Kind::boolean;
  return r;
}
Range choice_of(std::vector<std::string> words) {
  Range r;
  r.kind = Range::Kind::choice;
  r.choices = std::move(words);
  return r;
}
Range text_range() {
  Range r;
  r.kind = Range::Kind::text;
  return r;
}
Range section(std::string shape) {
  Range r;
  r.kind = Range::Kind::section;
  r.shape = std::move(shape);
  return r;
}
Range list_of(int count, Range each) {
  each.count = count;
  return each;
}

Binding Binding::only_if(Rule r) const {
  Binding b = *this;
  b.applies = std::move(r);
  return b;
}
Binding Binding::written_if(Rule r) const {
  Binding b = *this;
  b.written = std::move(r);
  return b;
}
Binding Binding::after(std::string sibling) const {
  Binding b = *this;
  b.written_after = std::move(sibling);
  return b;
}

namespace {

// ---- Bindings: a pointer-to-member chain from Scenario to the field (s.*a).*b..., or an accessor pair.

template <class T>
T& at(T& x) {
  return x;
}
template <class T, class M, class... Rest>
auto& at(T& x, M m, Rest... rest) {
  return at(x.*m, rest...);
}

template <class T>
Binding::Value to_value(const T& x) {
  if constexpr (std::is_same_v<T, bool>) return x;
  else if constexpr (std::is_arithmetic_v<T>) return static_cast<double>(x);
  else if constexpr (std::is_same_v<T, std::string>) return x;
  else return std::vector<double>(x.data(), x.data() + x.size());  // a fixed-size Eigen vector
}

template <class T>
void from_value(T& x, const Binding::Value& v) {
  if constexpr (std::is_same_v<T, bool>) x = std::get<bool>(v);
  else if constexpr (std::is_arithmetic_v<T>) x = static_cast<T>(std::get<double>(v));
  else if constexpr (std::is_same_v<T, std::string>) x = std::get<std::string>(v);
  else {
    const std::vector<double>& l = std::get<std::vector<double>>(v);
    for (int i = 0; i < x.size(); ++i) x[i] = l[static_cast<std::size_t>(i)];
  }
}

/// A field of Scenario (a number, integer, flag, string or fixed-size vector), by its member chain.
template <class... M>
Binding member(M... m) {
  Binding b;
  b.get = [=](const Scenario& s) { return to_value(at(s, m...)); };
  b.set = [=](Scenario& s, const Binding::Value& v) { from_value(at(s, m...), v); };
  return b;
}

/// Entry i of a vector field, as a key of its own (plant.cross_inertia_kgm2.xy).
template <class... M>
Binding entry(int i, M... m) {
  Binding b;
  b.get = [=](const Scenario& s) -> Binding::Value { return at(s, m...)[i]; };
  b.set = [=](Scenario& s, const Binding::Value& v) { at(s, m...)[i] = std::get<double>(v); };
  return b;
}

/// An enum (or a flag) written as one of the key's words.
template <class E, class... M>
Binding word(std::vector<std::pair<E, std::string>> words, M... m) {
  Binding b;
  b.get = [=](const Scenario& s) -> Binding::Value {
    for (const auto& [value, w] : words)
      if (value == at(s, m...)) return w;
    throw std::logic_error("a value with no word in its declaration");
  };
  b.set = [=](Scenario& s, const Binding::Value& v) {
    for (const auto& [value, w] : words)
      if (w == std::get<std::string>(v)) at(s, m...) = value;
  };
  return b;
}

/// A field of the per-channel weights (set only while controller.inner.channel_weights is).
template <class T>
Binding channel(T HinfChannelWeights::*m) {
  Binding b;
  b.get = [=](const Scenario& s) { return to_value((*s.inner.channels).*m); };
  b.set = [=](Scenario& s, const Binding::Value& v) { from_value((*s.inner.channels).*m, v); };
  return b;
}

Binding accessors(std::function<Binding::Value(const Scenario&)> get, std::function<void(Scenario&, const Binding::Value&)> set) {
  Binding b;
  b.get = std::move(get);
  b.set = std::move(set);
  return b;
}

/// A section whose keys the walks visit.
Binding nested() {
  Binding b;
  b.nested = true;
  return b;
}

Binding on_one_line(Binding b) {
  b.flow = true;
  return b;
}

// ---- Cross-field rules: when a key applies, or is written.

bool wrench(const Scenario& s) { return s.plant.actuator.mode == ActuatorMode::wrench; }
bool rotors(const Scenario& s) { return s.plant.actuator.mode == ActuatorMode::rotors; }
bool rotor_table(const Scenario& s) { return rotors(s) && s.plant.actuator.layout == RotorLayout::table; }
bool speed_model(const Scenario& s) { return s.plant.actuator.speed_model(); }
bool thrust_level(const Scenario& s) { return rotors(s) && !s.plant.actuator.speed_model(); }
Binding::Rule reference_is(std::vector<ReferenceType> types) {
  return [=](const Scenario& s) { return std::find(types.begin(), types.end(), s.reference.type) != types.end(); };
}
bool baseline(const Scenario& s) { return s.controller == "fully_actuated_hinf_mpcxyz"; }
bool eq28_weights(const Scenario& s) { return !s.inner.channels && !s.inner.general; }
bool settle_set(const Scenario& s) {
  const Scenario d;
  return s.settle_window_fraction != d.settle_window_fraction || s.settle_tolerance_m != d.settle_tolerance_m ||
         s.settle_after_disturbance_s != d.settle_after_disturbance_s;
}
bool unfiltered(const Scenario& s) { return s.metrics_attitude_reference == AttitudeReference::unfiltered; }
bool window_set(const Scenario& s) { return s.metrics_window_end_s > 0; }

std::vector<Field> declarations() {
  // Local, not namespace-scope: a controller registered from another file's static initialiser declares
  // its fields before this file's globals would be constructed.
  const std::vector<std::string> kHinf{"underactuated_hinf", "underactuated_hinf_f32", "fully_actuated_hinf_mpcxyz"};
  const std::vector<std::string> kBaseline{"fully_actuated_hinf_mpcxyz"};
  const std::vector<std::string> kPid{"cascade_pid"};
  const std::vector<std::string> kSe3{"geometric_se3"};
  const double pi = std::numbers::pi;
  std::vector<std::string> presets;
  for (const VehiclePreset& p : vehicle_presets()) presets.push_back(p.name);
  const Range seed = integer_in(0, 2147483647);
  const Range position = list_of(3, number_in(-kMaxPositionM, kMaxPositionM));
  using S = Scenario;
  const auto constrained = [](const S& s) { return s.outer.tilt_handling == TiltHandling::constrained; };
  std::vector<Field> f = {
      {"name", "", "unnamed", text_range(),
       "a plain name: 1 to 100 letters, digits, '.', '_' or '-', starting with a letter or digit (it names output directories)",
       {}, "", "renamed",
       member(&S::name)},
      {"description", "", "\"\"", text_range(), "free text", {}, "", "'a described scenario'",
       member(&S::description).written_if([](const S& s) { return !s.description.empty(); })},
      {"duration_s", "s", "40", number_gt(0, 1e9), "run length (at least one simulation step, at most 1e8 of them)",
       {}, "", "3",
       member(&S::duration_s)},

      {"vehicle", "", "", section("{mass_kg, ...}"), "the nominal model the controllers use", {}, "", "",
       nested()},
      {"vehicle.preset", "", "—", choice_of(presets),
       "sets the vehicle and its rotors (`quadtrack presets` lists them with their sources); any other key overrides a field of it",
       {}, "", ""},
      {"vehicle.mass_kg", "kg", "0.74", number_in(1e-4, 1e5), "nominal mass the controllers use (paper Table 1)", {}, "", "0.8",
       member(&S::vehicle, &VehicleParams::mass_kg)},
      {"vehicle.arm_length_m", "m", "0.21", number_in(1e-3, 1e2),
       "rotor arm length: places the rotors of the layout shorthand (rotors mode); with a rotor table (a preset's, or "
       "plant.actuator.rotors) it is the table's hub distance (derived when not written); in wrench mode it only describes "
       "the vehicle (`animate` draws it)",
       {}, "", "0.25",
       member(&S::vehicle, &VehicleParams::arm_length_m).written_if([](const S& s) { return !rotor_table(s); })},
      {"vehicle.gravity_mps2", "m/s^2", "9.81", number_gt(0, 1e3), "gravity", {}, "", "9.80665",
       member(&S::vehicle, &VehicleParams::gravity_mps2)},
      {"vehicle.inertia_kgm2", "kg m^2", "[0.004, 0.004, 0.0084]", list_of(3, number_in(1e-12, 1e5)),
       "nominal principal moments [Ixx, Iyy, Izz]; each at most the sum of the other two (a rigid body's)",
       {}, "", "[0.005, 0.005, 0.009]",
       member(&S::vehicle, &VehicleParams::inertia_kgm2)},

      {"vehicle.inertia_check", "", "rigid_body (positive_definite for an inertia taken unchanged from a source that is not a rigid body's)",
       choice_of({"rigid_body", "positive_definite"}),
       "rigid_body: the nominal and the plant's inertia must be a rigid body's (each principal moment at most the sum of the "
       "other two); positive_definite: only positive definite, for a source's inertia that is not a rigid body's: the paper's "
       "Table 1 (Izz = 0.0084 > Ixx + Iyy = 0.008; the default, and what the paper's scenarios say) and RotorPy's Crazyflie "
       "(the crazyflie2 preset, Izz = 2.89e-5 > 2 × 1.43e-5)", {}, "", "positive_definite",
       word<bool>({{true, "rigid_body"}, {false, "positive_definite"}}, &S::rigid_body_inertia)},
      {"vehicle.aero", "", "", section("{enabled, ...}"),
       "the plant's aerodynamics as RotorPy models them (docs/ROTOR_FLIGHT.md); a preset carries its source's coefficients",
       {}, "", "",
       nested().written_if([](const S& s) { return !(s.vehicle.aero == AeroParams{}); })},
      {"vehicle.aero.enabled", "", "false", boolean_range(),
       "fly the aerodynamics below (the paper's experiments do not); the rotor terms need the speed model", {}, "", "true",
       member(&S::vehicle, &VehicleParams::aero, &AeroParams::enabled)},
      {"vehicle.aero.parasitic_drag_n_s2_per_m2", "N/(m/s)^2", "[0, 0, 0]", list_of(3, number_in(0, 1e3)),
       "parasitic drag D = −|v_a| diag(c_D) v_a on the body-frame airspeed v_a", {}, "", "[0.005, 0.005, 0.01]",
       member(&S::vehicle, &VehicleParams::aero, &AeroParams::parasitic_drag)},
      {"vehicle.aero.rotor_drag_n_s2_per_m", "N/((rad/s)(m/s))", "0", number_in(0, 1),
       "rotor drag (H force) −k_d ω_i v_i,xy at each hub", {}, "", "0.0001",
       member(&S::vehicle, &VehicleParams::aero, &AeroParams::rotor_drag)},
      {"vehicle.aero.induced_inflow_n_s2_per_m", "N/((rad/s)(m/s))", "0", number_in(0, 1),
       "induced inflow: thrust change −k_z ω_i v_i,z at each hub", {}, "", "0.0002",
       member(&S::vehicle, &VehicleParams::aero, &AeroParams::induced_inflow)},
      {"vehicle.aero.translational_lift_n_s2_per_m2", "N/(m/s)^2", "0", number_in(0, 1e3),
       "translational lift k_h (v_i,x² + v_i,y²) along z_B at each hub", {}, "", "0.003",
       member(&S::vehicle, &VehicleParams::aero, &AeroParams::translational_lift)},
      {"vehicle.aero.flapping_moment_n_s2", "N m/((rad/s)(m/s))", "0", number_in(0, 1),
       "blade flapping moment −k_flap ω_i (v_i × e3) at each hub", {}, "", "0.0001",
       member(&S::vehicle, &VehicleParams::aero, &AeroParams::flapping_moment)},
      {"plant", "", "", section("{mass_scale, ...}"), "the simulated \"more accurate\" plant", {}, "", "",
       nested()},
      {"plant.mass_scale", "", "1", number_in(1e-3, 1e3), "simulated mass = mass_scale × vehicle.mass_kg", {}, "", "1.2",
       member(&S::plant, &PlantSpec::mass_scale)},
      {"plant.inertia_scale", "", "1", number_in(1e-3, 1e3),
       "simulated principal moments = inertia_scale × vehicle.inertia_kgm2: one factor or a list [sx, sy, sz]", {}, "", "1.2"},
      {"plant.cross_inertia_kgm2", "", "0", section("{xy, xz, yz}"),
       "off-diagonal entries of the simulated inertia tensor (absolute); the tensor must be a rigid body's", {}, "", "",
       on_one_line(nested()).after("linear_drag_nspm")},
      {"plant.cross_inertia_kgm2.xy", "kg m^2", "0", number_in(-1e5, 1e5), "J_xy of the plant", {}, "", "0.0001",
       entry(0, &S::plant, &PlantSpec::cross_inertia_kgm2)},
      {"plant.cross_inertia_kgm2.xz", "kg m^2", "0", number_in(-1e5, 1e5), "J_xz of the plant", {}, "", "0.0001",
       entry(1, &S::plant, &PlantSpec::cross_inertia_kgm2)},
      {"plant.cross_inertia_kgm2.yz", "kg m^2", "0", number_in(-1e5, 1e5), "J_yz of the plant", {}, "", "0.0001",
       entry(2, &S::plant, &PlantSpec::cross_inertia_kgm2)},
      {"plant.linear_drag_nspm", "N s/m", "[0, 0, 0]", list_of(3, number_in(0, 1e6)),
       "linear drag F = D ⊙ (wind − ξ̇); Dryden turbulence acts through it", {}, "", "[0.1, 0.1, 0.1]",
       member(&S::plant, &PlantSpec::linear_drag_nspm)},
      {"plant.actuator", "", "", section("{mode, ...}"), "how the commands reach the plant", {}, "", "",
       nested()},
      {"plant.actuator.mode", "", "wrench (rotors with a preset)", choice_of({"wrench", "rotors"}),
       "wrench: U1 and each τ_η clamped (the paper's mode); rotors: four rotors with allocation, clipping and motor lag",
       {}, "", "rotors",
       word<ActuatorMode>({{ActuatorMode::wrench, "wrench"}, {ActuatorMode::rotors, "rotors"}}, &S::plant, &PlantSpec::actuator, &ActuatorParams::mode)},
      {"plant.actuator.thrust_min_n", "N", "0", number_in(0, 1e7), "wrench: lower bound on U1", {}, "", "0.5",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::thrust_min_n).only_if(wrench)},
      {"plant.actuator.thrust_max_n", "N", "20", number_gt(0, 1e7), "wrench: upper bound on U1 (> thrust_min_n and above the plant's weight)", {}, "", "25",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::thrust_max_n).only_if(wrench)},
      {"plant.actuator.torque_max_nm", "N m", "[2, 2, 2]", list_of(3, number_gt(0, 1e7)), "wrench: bound on each |τ_η|", {}, "", "[3, 3, 3]",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::torque_max_nm).only_if(wrench)},
      {"plant.actuator.layout", "", "plus (a preset's table)", choice_of({"plus", "x"}),
       "rotors: shorthand for a rotor table at vehicle.arm_length_m: plus, rotors 1-4 on +x, +y, −x, −y; x, at 45°, 135°, "
       "225°, 315°; directions −1, +1, −1, +1", {}, "", "x",
       word<RotorLayout>({{RotorLayout::plus, "plus"}, {RotorLayout::x, "x"}}, &S::plant, &PlantSpec::actuator, &ActuatorParams::layout).only_if(rotors).written_if([](const S& s) { return !rotor_table(s); })},
      {"plant.actuator.rotors", "", "— (the layout's)", section("a list of 4 {position_m, direction, ...}"),
       "rotors: the rotor table (PX4's allocation geometry), every rotor thrusting along +z_B", {}, "", "",
       Binding{}.only_if(rotors).written_if(rotor_table)},
      {"plant.actuator.rotors[].position_m", "m", "— (required)", list_of(3, number_in(-100, 100)),
       "hub position in the body frame (x forward, y left, z up) from the centre of mass", {}, "", ""},
      {"plant.actuator.rotors[].direction", "", "— (required)", choice_of({"+1", "-1"}),
       "+1: the rotor's drag torque on the body is along +z_B (it spins clockwise seen from above, RotorPy's convention); -1: "
       "counter-clockwise", {}, "", ""},
      {"plant.actuator.rotors[].thrust_coefficient_n_s2", "N/(rad/s)^2", "plant.actuator.thrust_coefficient_n_s2",
       number_in(1e-12, 1), "speed model: this rotor's k_F", {}, "", ""},
      {"plant.actuator.rotors[].moment_coefficient_nm_s2", "N m/(rad/s)^2", "plant.actuator.moment_coefficient_nm_s2",
       number_in(1e-15, 1), "speed model: this rotor's k_M", {}, "", ""},
      {"plant.actuator.rotor_thrust_min_n", "N", "0", number_in(0, 1e7), "rotors: lower bound on each rotor's thrust", {}, "", "0.1",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::rotor_thrust_min_n).only_if(thrust_level)},
      {"plant.actuator.rotor_thrust_max_n", "N", "5", number_gt(0, 1e7), "rotors: upper bound on each rotor's thrust", {}, "", "6",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::rotor_thrust_max_n).only_if(thrust_level)},
      {"plant.actuator.motor_time_constant_s", "s", "0.02", number_in(0, 10), "rotors: first-order motor lag (0: none)", {}, "", "0.03",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::motor_time_constant_s).only_if(rotors).after("rotor_speed_max_radps")},
      {"plant.actuator.drag_to_thrust_m", "m", "0.016", number_in(1e-6, 1), "rotors: yaw reaction torque per unit thrust", {}, "", "0.02",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::drag_to_thrust_m).only_if(thrust_level).after("motor_time_constant_s")},
      {"plant.actuator.thrust_coefficient_n_s2", "N/(rad/s)^2", "— (the thrust-level model)", number_in(1e-12, 1),
       "rotors, the datasheet model: thrust k_F ω² (then the rotor thrusts and the drag-to-thrust ratio are derived)", {}, "", "",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::thrust_coefficient).only_if(rotors).written_if(speed_model)},
      {"plant.actuator.moment_coefficient_nm_s2", "N m/(rad/s)^2", "—", number_in(1e-15, 1), "rotors, datasheet model: drag torque k_M ω²", {}, "", "",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::moment_coefficient).only_if(speed_model)},
      {"plant.actuator.rotor_speed_min_radps", "rad/s", "—", number_in(0, 1e5), "rotors, datasheet model: lowest rotor speed", {}, "", "",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::rotor_speed_min_radps).only_if(speed_model)},
      {"plant.actuator.rotor_speed_max_radps", "rad/s", "—", number_gt(0, 1e5), "rotors, datasheet model: highest rotor speed", {}, "", "",
       member(&S::plant, &PlantSpec::actuator, &ActuatorParams::rotor_speed_max_radps).only_if(speed_model)},

      {"initial_state", "", "", section("{position_m, ...}"), "the state at t = 0", {}, "", "",
       nested()},
      {"initial_state.position_m", "m", "[0, 0, 0]", position, "initial position", {}, "", "[0.1, 0, 0.5]",
       member(&S::initial_state, &VehicleState::position_m)},
      {"initial_state.euler_rad", "rad", "[0, 0, 0]", list_of(3, number_open(-pi / 2 - 2, pi / 2 + 2)),
       "initial [φ, θ, ψ]; roll and pitch inside (−π/2, π/2)", {}, "", "[0.1, 0, 0.5]",
       member(&S::initial_state, &VehicleState::euler_rad)},
      {"initial_state.velocity_mps", "m/s", "[0, 0, 0]", list_of(3, number_in(-kMaxSpeedMps, kMaxSpeedMps)), "initial velocity", {}, "", "[0.1, 0, 0]",
       member(&S::initial_state, &VehicleState::velocity_mps)},
      {"initial_state.euler_rate_radps", "rad/s", "[0, 0, 0]", list_of(3, number_in(-kMaxRateRadps, kMaxRateRadps)), "initial Euler rates", {}, "", "[0.1, 0, 0]",
       member(&S::initial_state, &VehicleState::euler_rate_radps).written_if([](const S& s) { return !s.initial_body_rate_given; })},
      {"initial_state.body_rate_radps", "rad/s", "— (from euler_rate_radps)", list_of(3, number_in(-kMaxRateRadps, kMaxRateRadps)),
       "initial body rates [p, q, r] (RotorPy's w), instead of euler_rate_radps: converted to Euler rates through the ZYX "
       "kinematics at the initial attitude, which must bring them inside ±1000 rad/s (scenario.yaml keeps body_rate_radps)", {}, "", "",
       accessors([](const S& s) -> Binding::Value { return to_value(s.initial_body_rate_radps); },
                 [](S& s, const Binding::Value& v) {
                   from_value(s.initial_body_rate_radps, v);
                   s.initial_body_rate_given = true;
                 }).written_if([](const S& s) { return s.initial_body_rate_given; })},

      {"reference", "", "— (required)", section("{type, ...}"), "the path to track", {}, "", "",
       nested().written_if([](const S& s) { return s.reference_given; })},
      {"reference.type", "", "— (required)", choice_of({"helix", "circle3d", "lemniscate", "hover", "waypoints"}), "the path", {}, "", "",
       word<ReferenceType>({{ReferenceType::helix, "helix"}, {ReferenceType::circle3d, "circle3d"}, {ReferenceType::lemniscate, "lemniscate"}, {ReferenceType::hover, "hover"}, {ReferenceType::waypoints, "waypoints"}}, &S::reference, &ReferenceParams::type)},
      {"reference.yaw_rad", "rad", "0", number_in(-kMaxAngleRad, kMaxAngleRad), "constant yaw, every type", {}, "", "0.5",
       member(&S::reference, &ReferenceParams::yaw_rad).after("points")},
      {"reference.yaw_swing_rad", "rad", "0", number_in(-kMaxAngleRad, kMaxAngleRad),
       "every type: yaw swing amplitude A, ψ_d = yaw_rad + A sin(ω_ψ t) with its analytic rate and acceleration (0: none, the paper's)", {}, "", "1.2566",
       member(&S::reference, &ReferenceParams::yaw_swing_rad).written_if([](const S& s) { return s.reference.yaw_swing_rad != 0.0; }).after("yaw_rad")},
      {"reference.yaw_swing_rate_radps", "rad/s", "0", number_in(-kMaxRateRadps, kMaxRateRadps),
       "every type: the yaw swing's angular rate ω_ψ", {}, "", "2.5",
       member(&S::reference, &ReferenceParams::yaw_swing_rate_radps).written_if([](const S& s) { return s.reference.yaw_swing_rate_radps != 0.0; }).after("yaw_swing_rad")},
      {"reference.center_m", "m", "[0, 0]", list_of(2, number_in(-kMaxPositionM, kMaxPositionM)),
       "helix, circle3d: centre [cx, cy]", {}, "", "[0.5, 0]",
       member(&S::reference, &ReferenceParams::center_m).only_if(reference_is({ReferenceType::helix, ReferenceType::circle3d}))},
      {"reference.center_m", "m", "[0, 0, 1]", position, "lemniscate: centre [cx, cy, cz]", {}, "reference.type=lemniscate", "[0.5, 0, 1]",
       member(&S::reference, &ReferenceParams::center3_m).only_if(reference_is({ReferenceType::lemniscate}))},
      {"reference.radius_m", "m", "0.5", number_in(0, 1e5), "helix, circle3d: radius r", {}, "", "0.75",
       member(&S::reference, &ReferenceParams::radius_m).only_if(reference_is({ReferenceType::helix, ReferenceType::circle3d}))},
      {"reference.angular_rate_radps", "rad/s", "0.5", number_in(-kMaxRateRadps, kMaxRateRadps),
       "helix, circle3d, lemniscate: ω (its 4th power times the radius or amplitude must stay finite)", {}, "", "0.6",
       member(&S::reference, &ReferenceParams::angular_rate_radps).only_if(reference_is({ReferenceType::helix, ReferenceType::circle3d, ReferenceType::lemniscate}))},
      {"reference.phase_rad", "rad", "0", number_in(-1e3, 1e3), "helix: φ0 in x = cx + r cos(ωt + φ0)", {}, "", "0.3",
       member(&S::reference, &ReferenceParams::phase_rad).only_if(reference_is({ReferenceType::helix})).after("z0_m")},
      {"reference.z0_m", "m", "1", number_in(-kMaxPositionM, kMaxPositionM), "helix, circle3d: base height", {}, "", "1.5",
       member(&S::reference, &ReferenceParams::z0_m).only_if(reference_is({ReferenceType::helix, ReferenceType::circle3d}))},
      {"reference.climb_rate_mps", "m/s", "0", number_in(-kMaxSpeedMps, kMaxSpeedMps), "helix: z = z0 + c t", {}, "", "0.1",
       member(&S::reference, &ReferenceParams::climb_rate_mps).only_if(reference_is({ReferenceType::helix}))},
      {"reference.z_amplitude_m", "m", "0", number_in(-1e5, 1e5), "circle3d: z = z0 − a cos ωt", {}, "", "0.2",
       member(&S::reference, &ReferenceParams::z_amplitude_m).only_if(reference_is({ReferenceType::circle3d}))},
      {"reference.amplitude_m", "m", "[1, 0.5]", list_of(2, number_in(-1e5, 1e5)), "lemniscate: x = cx + ax sin ωt, y = cy + ay sin 2ωt", {}, "", "[1.2, 0.5]",
       member(&S::reference, &ReferenceParams::amplitude_m).only_if(reference_is({ReferenceType::lemniscate})).after("radius_m")},
      {"reference.position_m", "m", "[0, 0, 1]", position, "hover: the point held", {}, "", "[0, 0, 1.5]",
       member(&S::reference, &ReferenceParams::position_m).only_if(reference_is({ReferenceType::hover}))},
      {"reference.points", "", "—", section("a list of {t_s, position_m, yaw_rad}"),
       "waypoints: a spline through timed points (reference.spline), at rest at the first and the last, held outside", {}, "", "",
       Binding{}.only_if(reference_is({ReferenceType::waypoints}))},
      {"reference.spline", "", "minimum_jerk", choice_of({"minimum_jerk", "minimum_snap"}),
       "waypoints: minimum_jerk, quintics C⁴ from the first point to the last with zero velocity and acceleration at both (the "
       "jerk steps to 0 where the hold begins); minimum_snap, septics C⁶ with zero jerk there too (the snap steps): RotorPy's "
       "MinSnap without its midpoint speed bound", {}, "", "minimum_snap",
       word<SplineOrder>({{SplineOrder::minimum_jerk, "minimum_jerk"}, {SplineOrder::minimum_snap, "minimum_snap"}}, &S::reference, &ReferenceParams::spline)
           .only_if(reference_is({ReferenceType::waypoints}))
           .written_if([](const S& s) { return s.reference.spline != SplineOrder::minimum_jerk; })},
      {"reference.points[].t_s", "s", "— (required)", number_in(-1e9, 1e9), "waypoint time, strictly increasing", {}, "", ""},
      {"reference.points[].position_m", "m", "— (required)", position, "waypoint position", {}, "", ""},
      {"reference.points[].yaw_rad", "rad", "— (none)", number_in(-kMaxAngleRad, kMaxAngleRad),
       "waypoint yaw, on every point or on none (RotorPy's MinSnap yaw_angles): the yaw is reference.yaw_rad plus the "
       "spline of reference.spline through them (zero rate at both ends, held outside)", {}, "", ""},

      {"controller", "", "", section("{type, ...}"), "the controller and its sections", {}, "", "",
       nested()},
      {"controller.type", "", "underactuated_hinf", choice_of({}), "one of the registered controllers (`quadtrack controllers`)", {}, "", "",
       member(&S::controller)},
      {"controller.defaults", "", "auto", choice_of({"auto", "paper", "design"}),
       "the H∞ weights when the file gives none (with the default design options), and underactuated_hinf's outer settings, each "
       "where the file gives none, on a vehicle that is not the paper's, whatever the weights (attitude_update inner_feedforward and, "
       "when it is inner_feedforward, reference_thrust tilted and drag_feedforward true): auto, the paper's on the paper's vehicle "
       "(Table 1's mass and inertia, to 1e-9) and `quadtrack design`'s on any other (what `design --write` would write); "
       "paper or design, that on any vehicle (docs/CONTROLLERS.md, \"The weights a scenario flies without any\")", kHinf, "", "paper",
       word<ControllerDefaults>({{ControllerDefaults::automatic, "auto"}, {ControllerDefaults::paper, "paper"}, {ControllerDefaults::design, "design"}},
                                &S::controller_defaults)},
      {"controller.inner", "", "", section("{omega1, ...}"), "the H∞ inner loop; its weights' defaults below are the paper's, which a vehicle "
       "that is not the paper's replaces by the design's (controller.defaults)", kHinf, "", "",
       nested()},
      {"controller.inner.omega1", "", "0.1", number_gt(0, 1e6), "eq. 28 weight on the error rate", kHinf, "", "0.2",
       member(&S::inner, &InnerParams::weights, &HinfWeights::omega1).only_if(eq28_weights)},
      {"controller.inner.omega2", "", "3", number_in(0, 1e6), "eq. 28 weight on the error", kHinf, "", "2.5",
       member(&S::inner, &InnerParams::weights, &HinfWeights::omega2).only_if(eq28_weights)},
      {"controller.inner.omega3", "", "9", number_in(0, 1e6), "eq. 28 weight on the error integral (0 removes integral action: the paper's ablation)", kHinf, "", "8",
       member(&S::inner, &InnerParams::weights, &HinfWeights::omega3).only_if(eq28_weights)},
      {"controller.inner.omega_u", "", "1.5", number_gt(0, 1e6), "eq. 28 weight on the additional control u", kHinf, "", "1.4",
       member(&S::inner, &InnerParams::weights, &HinfWeights::omega_u).only_if(eq28_weights)},
      {"controller.inner.gamma", "", "3", number_gt(0, 1e12), "attenuation level γ (> omega_u)", kHinf, "", "3.5",
       member(&S::inner, &InnerParams::weights, &HinfWeights::gamma).only_if(eq28_weights)},
      {"controller.inner.weights", "", "—", section("{Q: 12x12, S: 12x4, R: 4x4, gamma}"),
       "instead of the ω's: general W'W = [[Q, S], [Sᵀ, R]], eq. 25 solved numerically (docs/HINF.md)", kHinf, "", "",
       Binding{}.only_if([](const S& s) { return s.inner.general && !s.inner.channels; })},
      {"controller.inner.weights.Q", "", "—", section("12 rows of 12 finite numbers"), "general weights: Q", kHinf, "", ""},
      {"controller.inner.weights.S", "", "—", section("12 rows of 4 finite numbers"), "general weights: S", kHinf, "", ""},
      {"controller.inner.weights.R", "", "—", section("4 rows of 4 finite numbers"), "general weights: R", kHinf, "", ""},
      {"controller.inner.weights.gamma", "", "—", number_gt(0, 1e12), "general weights: γ (> sqrt(σ_max(R)))", kHinf, "", ""},
      {"controller.inner.channel_weights", "", "—", section("{omega1, omega2, omega3, omega_u: [z, phi, theta, psi], gamma}"),
       "instead of the ω's: eq. 28 weights per channel (what `quadtrack design --write` writes; docs/CONTROLLERS.md)", kHinf, "", "",
       nested().only_if([](const S& s) { return s.inner.channels.has_value(); })
           // Weights controller.defaults chose are not written: a reload (or a --set of the rule or the
           // vehicle on the written file) applies the rule again, as the baselines' bandwidth rules are.
           .written_if([](const S& s) { return !s.inner_weights_from_rule; })},
      {"controller.inner.channel_weights.omega1", "", "—", list_of(4, number_gt(0, 1e6)), "per channel [z, φ, θ, ψ]", kHinf, "", "",
       channel(&HinfChannelWeights::omega1)},
      {"controller.inner.channel_weights.omega2", "", "—", list_of(4, number_in(0, 1e6)), "per channel [z, φ, θ, ψ]", kHinf, "", "",
       channel(&HinfChannelWeights::omega2)},
      {"controller.inner.channel_weights.omega3", "", "—", list_of(4, number_in(0, 1e6)), "per channel [z, φ, θ, ψ]", kHinf, "", "",
       channel(&HinfChannelWeights::omega3)},
      {"controller.inner.channel_weights.omega_u", "", "—", list_of(4, number_gt(0, 1e6)), "per channel [z, φ, θ, ψ]", kHinf, "", "",
       channel(&HinfChannelWeights::omega_u)},
      {"controller.inner.channel_weights.gamma", "", "—", number_gt(0, 1e12), "γ (> every omega_u)", kHinf, "", "",
       channel(&HinfChannelWeights::gamma)},
      {"controller.inner.rate_hz", "Hz", "1000", number_gt(0, 1e6), "inner-loop rate", kHinf, "", "500",
       member(&S::inner, &InnerParams::rate_hz)},
      {"controller.outer", "", "", section("{dt_s, ...}"), "the MPC outer loop", kHinf, "", "",
       nested()},
      {"controller.outer.dt_s", "s", "0.1", number_gt(0, 1e3), "MPC sampling time Δt (a whole number of inner periods)", kHinf, "", "0.05",
       member(&S::outer, &OuterParams::dt_s)},
      {"controller.outer.horizon_N2", "", "6", integer_in(1, 200), "prediction horizon N2 (>= control_horizon_Nu)", kHinf, "", "8",
       member(&S::outer, &OuterParams::horizon_N2)},
      {"controller.outer.control_horizon_Nu", "", "3", integer_in(1, 200), "control horizon Nu", kHinf, "", "2",
       member(&S::outer, &OuterParams::control_horizon_Nu)},
      {"controller.outer.Q_diag", "", "[5, 5, 10, 5, 5, 10]", list_of(6, number_gt(0, 1e12)), "weights on [x̃ ũ0 ∫x̃ ỹ ṽ0 ∫ỹ]", kHinf, "", "[4, 5, 10, 4, 5, 10]",
       member(&S::outer, &OuterParams::Q_diag)},
      {"controller.outer.R_diag", "", "[65, 65]", list_of(2, number_gt(0, 1e12)), "weights on [ũx ũy]", kHinf, "", "[60, 60]",
       member(&S::outer, &OuterParams::R_diag)},
      {"controller.outer.terminal", "", "dare", choice_of({"dare", "dare_plus_q", "none", "Q"}),
       "terminal weight on the last predicted error, on top of Q: dare (total X, the DARE cost-to-go), dare_plus_q (total Q + X), none (total Q), Q (total 2Q)", kHinf, "", "none",
       word<TerminalWeight>({{TerminalWeight::dare, "dare"}, {TerminalWeight::dare_plus_q, "dare_plus_q"}, {TerminalWeight::none, "none"}, {TerminalWeight::Q, "Q"}}, &S::outer, &OuterParams::terminal)},
      {"controller.outer.max_tilt_rad", "rad", "0.6", number_open(0, pi / 2), "limit on the thrust-axis tilt of the attitude setpoints", kHinf, "", "0.5",
       member(&S::outer, &OuterParams::max_tilt_rad)},
      {"controller.outer.tilt_handling", "", "clamp", choice_of({"clamp", "constrained"}),
       "clamp: the unconstrained optimum scaled into the tilt limit afterwards (the paper's experiments); constrained: the MPC solved as a QP with the tilt (and rate) limits on every move", kHinf, "", "constrained",
       word<TiltHandling>({{TiltHandling::clamp, "clamp"}, {TiltHandling::constrained, "constrained"}}, &S::outer, &OuterParams::tilt_handling)},
      {"controller.outer.tilt_faces", "", "16", integer_in(3, 64), "constrained: faces of the polygon inscribed in the tilt disk", kHinf, "", "12",
       member(&S::outer, &OuterParams::tilt_faces).written_if(constrained)},
      {"controller.outer.max_accel_rate_mps3", "m/s^3", "0", number_in(0, 1e6),
       "constrained: limit on the change of the commanded horizontal acceleration per axis (0: none)", kHinf, "", "50",
       member(&S::outer, &OuterParams::max_accel_rate_mps3).written_if(constrained)},
      {"controller.outer.feedforward_lead_s", "s", "0", number_in(0, 1),
       "the feedforward u_d from the setpoint this long ahead: 2/prefilter_bandwidth + dt/2 (0.25 s) anticipates the prefilter and the hold, dt/2 with prefilter: false (0: the paper; docs/CONSTRAINED_MPC.md)", kHinf, "", "0.25",
       member(&S::outer, &OuterParams::feedforward_lead_s)},
      {"controller.outer.schedule", "", "immediate", choice_of({"immediate", "spread"}),
       "immediate: the MPC's step for instant k solved and applied at k (the paper); spread: the step for k + 1 solved from the error predicted at k + 1 and applied then, so that the firmware core spreads its work over the inner updates between",
       {"underactuated_hinf", "underactuated_hinf_f32"}, "", "spread",
       word<OuterSchedule>({{OuterSchedule::immediate, "immediate"}, {OuterSchedule::spread, "spread"}}, &S::outer, &OuterParams::schedule)
           .only_if([](const S& s) { return s.controller == "underactuated_hinf" || s.controller == "underactuated_hinf_f32"; })},
      {"controller.outer.prefilter_bandwidth_radps", "rad/s", "10", number_gt(0, 1e6), "second-order prefilter of φ_d, θ_d (reconstruction)", kHinf, "", "12",
       member(&S::outer, &OuterParams::prefilter_bandwidth_radps).written_if([](const S& s) { return s.outer.prefilter; }).after("max_tilt_rad")},
      {"controller.outer.prefilter", "", "true", boolean_range(),
       "false: no prefilter, the attitude loop gets the MPC's staircase φ_d, θ_d with zero rate and acceleration (a hypothesis switch, docs/SENSITIVITY.md)", kHinf, "", "false",
       member(&S::outer, &OuterParams::prefilter)},
      {"controller.outer.attitude_inversion", "", "exact", choice_of({"exact", "small_angle"}),
       "φ_d, θ_d from the thrust directions: eq. 34 inverted exactly, or its linearisation about hover (a hypothesis switch, docs/SENSITIVITY.md)", kHinf, "", "small_angle",
       word<AttitudeInversion>({{AttitudeInversion::exact, "exact"}, {AttitudeInversion::small_angle, "small_angle"}}, &S::outer, &OuterParams::attitude_inversion)},
      {"controller.outer.attitude_update", "", "mpc (underactuated_hinf: inner_feedforward on a vehicle that is not the paper's, controller.defaults)", choice_of({"mpc", "inner", "inner_feedforward"}),
       "when eq. 34 is inverted: mpc, once per MPC step with the yaw measured then, φ_d, θ_d held and prefiltered (the paper's); "
       "inner, at every inner step with the present yaw, from the prefiltered thrust directions (fast yaw); "
       "inner_feedforward, as inner with only the MPC's correction prefiltered and eq. 35's feedforward taken from the setpoint at every inner step "
       "(docs/CONTROLLERS.md, \"Fast yaw\"; neither is in the firmware core)",
       {"underactuated_hinf", "underactuated_hinf_f32"}, "", "inner",
       word<AttitudeUpdate>({{AttitudeUpdate::mpc, "mpc"}, {AttitudeUpdate::inner, "inner"}, {AttitudeUpdate::inner_feedforward, "inner_feedforward"}}, &S::outer, &OuterParams::attitude_update)
           .only_if([](const S& s) { return s.controller == "underactuated_hinf" || s.controller == "underactuated_hinf_f32"; })
           .written_if([](const S& s) { return !s.outer_from_rule.attitude_update; })},
      {"controller.outer.reference_thrust", "", "hover (underactuated_hinf: tilted with inner_feedforward on a vehicle that is not the paper's, controller.defaults)", choice_of({"hover", "tilted"}),
       "the virtual vehicle's thrust U1d behind eq. 35's feedforward u_d and the MPC's input gain: hover, m(g + z̈_d), the paper's "
       "(its attitude in steady state at hover); tilted, m‖ä_d + g e_z‖, the thrust the reference's acceleration needs at its own tilt, "
       "with which the feedforward asks for the acceleration the reference has (docs/CONTROLLERS.md, \"The reference's thrust\"; "
       "not in the firmware core)",
       {"underactuated_hinf", "underactuated_hinf_f32"}, "", "tilted",
       word<ReferenceThrust>({{ReferenceThrust::hover, "hover"}, {ReferenceThrust::tilted, "tilted"}}, &S::outer, &OuterParams::reference_thrust)
           .only_if([](const S& s) { return s.controller == "underactuated_hinf" || s.controller == "underactuated_hinf_f32"; })
           .written_if([](const S& s) { return !s.outer_from_rule.reference_thrust; })},
      {"controller.outer.drag_feedforward", "", "false (underactuated_hinf: true with inner_feedforward on a vehicle that is not the paper's, controller.defaults)", boolean_range(),
       "true: the setpoint and the MPC's preview are flown with the force of the nominal aerodynamics (vehicle.aero) along the reference "
       "fed forward, in the acceleration, jerk and snap the controller is given (nothing while vehicle.aero.enabled is false; "
       "docs/CONTROLLERS.md, \"Drag feedforward\"; not in the firmware core)",
       {"underactuated_hinf", "underactuated_hinf_f32"}, "", "true",
       member(&S::outer, &OuterParams::drag_feedforward)
           .only_if([](const S& s) { return s.controller == "underactuated_hinf" || s.controller == "underactuated_hinf_f32"; })
           .written_if([](const S& s) { return !s.outer_from_rule.drag_feedforward; })},
      {"controller.outer.anti_windup", "", "limits", choice_of({"limits", "allocator"}),
       "limits: the MPC's integral states integrate conditionally while its own tilt (or, constrained, rate or thrust) limit binds "
       "or the allocator reports saturation; allocator: only the latter (before 2026-12; in wrench mode, never). "
       "docs/CONSTRAINED_MPC.md, \"Long saturation\"", kHinf, "", "allocator",
       word<bool>({{true, "limits"}, {false, "allocator"}}, &S::outer, &OuterParams::anti_windup_on_limits)},
      {"controller.outer.Q_z_diag", "", "[5, 5, 10]", list_of(3, number_gt(0, 1e12)), "the z block's weights on [z̃ w̃0 ∫z̃]", kBaseline, "", "[4, 5, 10]",
       member(&S::outer_z, &ZWeights::Q_diag).only_if(baseline).after("R_diag")},
      {"controller.outer.R_z", "1/N^2", "1e-4 (tuned)", number_gt(0, 1e12), "the z block's weight on Ũ1 (the tune-baseline protocol's result)", kBaseline, "", "0.0002",
       member(&S::outer_z, &ZWeights::R).only_if(baseline).after("Q_z_diag")},
      {"controller.outer.thrust_min_n", "N", "the actuator's", number_in(-1e7, 1e7),
       "constrained: lower bound on U1 on every move (unset: plant.actuator's collective minimum)", kBaseline, "", "0.5",
       accessors([](const S& s) -> Binding::Value { return *resolved_z_block(s).thrust_min_n; }, [](S& s, const Binding::Value& v) { s.outer_z.thrust_min_n = std::get<double>(v); }).only_if(baseline).after("R_z")},
      {"controller.outer.thrust_max_n", "N", "the actuator's", number_in(-1e7, 1e7),
       "constrained: upper bound on U1 on every move, > thrust_min_n (unset: plant.actuator's collective maximum)", kBaseline, "", "19",
       accessors([](const S& s) -> Binding::Value { return *resolved_z_block(s).thrust_max_n; }, [](S& s, const Binding::Value& v) { s.outer_z.thrust_max_n = std::get<double>(v); }).only_if(baseline).after("thrust_min_n")},

      {"controller.cascade_pid", "", "", section("{bandwidth_radps, ...}"), "the PX4-style cascade", kPid, "", "",
       nested()},
      {"controller.cascade_pid.bandwidth_radps", "rad/s", "≈ 39.88 (tuned)", number_gt(0, 1e5), "ω_r: every gain from it by the triple-pole rule", kPid, "", "30",
       member(&S::cascade, &CascadePidParams::bandwidth_radps)},
      {"controller.cascade_pid.max_tilt_rad", "rad", "0.6", number_open(0, pi / 2), "tilt limit of the thrust vector", kPid, "", "0.5",
       member(&S::cascade, &CascadePidParams::max_tilt_rad)},
      {"controller.cascade_pid.velocity_integral_limit_mps2", "m/s^2", "8", number_in(0, 1e6), "cap of the velocity integral's contribution", kPid, "", "6",
       member(&S::cascade, &CascadePidParams::velocity_integral_limit_mps2)},
      {"controller.cascade_pid.rate_integral_limit_radps2", "rad/s^2", "500", number_in(0, 1e9), "cap of the rate integral's contribution", kPid, "", "400",
       member(&S::cascade, &CascadePidParams::rate_integral_limit_radps2)},
      {"controller.cascade_pid.rate_hz", "Hz", "1000", number_gt(0, 1e6), "body-rate loop rate", kPid, "", "500",
       member(&S::cascade, &CascadePidParams::rate_hz)},
      {"controller.cascade_pid.attitude_rate_hz", "Hz", "250", number_gt(0, 1e6), "attitude loop rate (divides rate_hz)", kPid, "", "200",
       member(&S::cascade, &CascadePidParams::attitude_rate_hz)},
      {"controller.cascade_pid.position_rate_hz", "Hz", "100", number_gt(0, 1e6), "position and velocity loop rate (divides rate_hz)", kPid, "", "50",
       member(&S::cascade, &CascadePidParams::position_rate_hz)},
      {"controller.cascade_pid.actuator_lag_s", "s", "the motor time constant in rotors mode, else 0", number_in(0, 10),
       "the lag the rate loop's D term is designed against", kPid, "", "0.01",
       member(&S::cascade, &CascadePidParams::actuator_lag_s)},
      {"controller.cascade_pid.derivative_filter_ratio", "", "10", number_gt(0, 1e6), "D terms low-passed at this multiple of the loop's bandwidth", kPid, "", "8",
       member(&S::cascade, &CascadePidParams::derivative_filter_ratio)},

      {"controller.geometric_se3", "", "", section("{attitude_bandwidth_radps, ...}"), "the geometric SE(3) law", kSe3, "", "",
       nested()},
      {"controller.geometric_se3.attitude_bandwidth_radps", "rad/s", "≈ 34.2 (tuned)", number_gt(0, 1e5), "ω_a: k_R = ω_a², k_Ω = 2ω_a (normalised by J)", kSe3, "", "30",
       member(&S::se3, &GeometricSe3Params::attitude_bandwidth_radps)},
      {"controller.geometric_se3.position_bandwidth_radps", "rad/s", "≈ 2.85", number_gt(0, 1e5), "ω_p: k_x = m ω_p², k_v = 2 m ω_p", kSe3, "", "2.5",
       member(&S::se3, &GeometricSe3Params::position_bandwidth_radps)},
      {"controller.geometric_se3.integral", "", "true", boolean_range(), "the position integral (false: the original law)", kSe3, "", "false",
       member(&S::se3, &GeometricSe3Params::integral)},
      {"controller.geometric_se3.integral_limit_n", "N", "5", number_in(0, 1e6), "cap of |k_i ∫e_x| per axis", kSe3, "", "4",
       member(&S::se3, &GeometricSe3Params::integral_limit_n)},
      {"controller.geometric_se3.drag_feedforward", "", "false", boolean_range(),
       "true: the setpoint is flown with the force of the nominal aerodynamics (vehicle.aero) along the reference fed forward "
       "(docs/CONTROLLERS.md, \"Drag feedforward\")", kSe3, "", "true",
       member(&S::se3, &GeometricSe3Params::drag_feedforward)},
      {"controller.geometric_se3.rate_hz", "Hz", "1000", number_gt(0, 1e6), "update rate", kSe3, "", "500",
       member(&S::se3, &GeometricSe3Params::rate_hz)},

      {"disturbances", "", "none", section("a list of disturbances"), "forces inertial, moments body", {}, "", ""},
      {"disturbances[].type", "", "step", choice_of({"step", "ramp", "pulse", "one_minus_cosine", "dryden"}), "the disturbance's shape", {}, "", ""},
      {"disturbances[].t_s", "s", "0", number_in(0, 1e9), "start time", {}, "", ""},
      {"disturbances[].duration_s", "s", "— (none for a step; 0 for dryden: to the end)", number_in(0, 1e9),
       "ramp, pulse, one_minus_cosine: > 0; dryden: >= 0 (0: to the end); a step has none", {}, "", ""},
      {"disturbances[].force_n", "N", "[0, 0, 0]", list_of(3, number_in(-kMaxForceN, kMaxForceN)), "force, inertial frame", {}, "", ""},
      {"disturbances[].moment_nm", "N m", "[0, 0, 0]", list_of(3, number_in(-kMaxForceN, kMaxForceN)), "moment, body frame", {}, "", ""},
      {"disturbances[].airspeed_mps", "m/s", "5", number_gt(0, 1e3), "dryden: mean airspeed V", {}, "", ""},
      {"disturbances[].altitude_m", "m", "3", number_gt(0, 304.8), "dryden: altitude h (low-altitude forms: at most 304.8 m = 1000 ft)", {}, "", ""},
      {"disturbances[].wind_speed_20ft_mps", "m/s", "5", number_in(0, 100), "dryden: wind speed at 6 m (20 ft), W20", {}, "", ""},
      {"disturbances[].seed", "", "1", seed, "dryden: the turbulence's seed", {}, "", ""},

      {"wind", "", "none", section("{steady_mps}"), "a steady wind under the Dryden gusts", {}, "", "",
       nested().written_if([](const S& s) { return !s.steady_wind_mps.isZero(0); })},
      {"wind.steady_mps", "m/s", "[0, 0, 0]", list_of(3, number_in(-kMaxSpeedMps, kMaxSpeedMps)),
       "steady wind velocity, inertial frame; the total wind is this plus the dryden disturbances' gusts, and the "
       "drag acts on the airspeed ξ̇ − wind (RotorPy's wind); needs drag to act on (vehicle.aero.enabled with a "
       "coefficient, or plant.linear_drag_nspm)", {}, "", "[2, -1, 0.5]",
       member(&S::steady_wind_mps)},

      {"sensors", "", "", section("{position_noise_m, ...}"), "what the controllers see: the state, delayed, plus seeded Gaussian noise", {}, "", "",
       nested()},
      {"sensors.position_noise_m", "m", "0", number_in(0, 1e3), "standard deviation of the position noise", {}, "", "0.01",
       member(&S::sensors, &SensorModel::position_noise_m)},
      {"sensors.velocity_noise_mps", "m/s", "0", number_in(0, 1e3), "standard deviation of the velocity noise", {}, "", "0.01",
       member(&S::sensors, &SensorModel::velocity_noise_mps)},
      {"sensors.euler_noise_rad", "rad", "0", number_in(0, 10), "standard deviation of the Euler-angle noise", {}, "", "0.01",
       member(&S::sensors, &SensorModel::euler_noise_rad)},
      {"sensors.euler_rate_noise_radps", "rad/s", "0", number_in(0, 1e3), "standard deviation of the Euler-rate noise", {}, "", "0.01",
       member(&S::sensors, &SensorModel::euler_rate_noise_radps)},
      {"sensors.delay_s", "s", "0", number_in(0, 1e3), "the state the controllers see is this late (a whole number of steps)", {}, "", "0.002",
       member(&S::sensors, &SensorModel::delay_s)},
      {"sensors.seed", "", "1", seed, "the noise's seed", {}, "", "7",
       member(&S::sensors, &SensorModel::seed)},

      {"simulation", "", "", section("{dt_s, ...}"), "the integration and the log", {}, "", "",
       nested()},
      {"simulation.dt_s", "s", "0.001", number_gt(0, 1), "RK4 step (divides the controller period)", {}, "", "0.0005",
       member(&S::sim_dt_s)},
      {"simulation.log_rate_hz", "Hz", "100", number_gt(0, 1e6), "trajectory.csv rate (its period a whole number of steps, at most the run's length)", {}, "", "50",
       member(&S::log_rate_hz)},
      {"simulation.max_position_error_m", "m", "10", number_gt(0, kMaxPositionM), "divergence bound on ‖ξ − ξ_d‖", {}, "", "5",
       member(&S::max_position_error_m)},
      {"simulation.mat", "", "false", boolean_range(), "`quadtrack run` also writes trajectory.mat", {}, "", "true",
       member(&S::write_mat).written_if([](const S& s) { return s.write_mat; })},

      {"uncertainty", "", "none", section("{parameters, sampling, samples, seed}"), "a campaign for `sweep`", {}, "", "",
       nested().written_if([](const S& s) { return !s.uncertainty.empty(); })},
      {"uncertainty.parameters", "", "—", section("a mapping of NAME: [lo, hi]"),
       "relative factors on the plant's parameters (multiplying the scenario's own values)", {}, "", ""},
      {"uncertainty.sampling", "", "lhs", choice_of({"vertices", "lhs", "monte_carlo"}), "how samples are drawn", {}, "", "monte_carlo",
       word<Sampling>({{Sampling::vertices, "vertices"}, {Sampling::lhs, "lhs"}, {Sampling::monte_carlo, "monte_carlo"}}, &S::uncertainty, &UncertaintySet::sampling)},
      {"uncertainty.samples", "", "100", integer_in(1, 10000000), "samples for lhs and monte_carlo (vertices: 2^k)", {}, "", "20",
       member(&S::uncertainty, &UncertaintySet::samples)},
      {"uncertainty.seed", "", "1", seed, "the sampler's seed", {}, "", "3",
       member(&S::uncertainty, &UncertaintySet::seed)},

      {"metrics", "", "", section("{window_s, attitude_reference}"), "how the metrics are taken", {}, "", "",
       nested().written_if([](const S& s) { return window_set(s) || unfiltered(s) || settle_set(s); })},
      {"metrics.window_s", "s", "whole run", list_of(2, number_in(0, 1e9)), "[t0, t1] window for the metrics (t0 < t1, t0 < duration_s)", {}, "", "[1, 2]",
       accessors([](const S& s) -> Binding::Value { return std::vector<double>{s.metrics_window_start_s, s.metrics_window_end_s}; }, [](S& s, const Binding::Value& v) { s.metrics_window_start_s = std::get<std::vector<double>>(v)[0]; s.metrics_window_end_s = std::get<std::vector<double>>(v)[1]; }).written_if(window_set)},
      {"metrics.settle_window_fraction", "", "0.25", number_gt(0, 1),
       "the final window of metrics.json's `settled`: the last fraction of the time flown", {}, "", "0.5",
       member(&S::settle_window_fraction).written_if(settle_set)},
      {"metrics.settle_tolerance_m", "m", "0.1", number_gt(0, kMaxPositionM),
       "a run is `settled` when it ended ok and its position error stayed within this over the final window", {}, "", "0.05",
       member(&S::settle_tolerance_m).written_if(settle_set)},
      {"metrics.settle_after_disturbance_s", "s", "5", number_in(0, 1e9),
       "the final window starts no earlier than this long after the last disturbance begins (0: the fraction alone)", {}, "", "2",
       member(&S::settle_after_disturbance_s).written_if(settle_set)},
      {"metrics.attitude_reference", "", "filtered", choice_of({"filtered", "unfiltered"}),
       "what φ, θ errors are taken against: the prefiltered setpoints the attitude loop tracks, or the outer loop's own staircase before the prefilter (a hypothesis switch, docs/SENSITIVITY.md)", {}, "", "unfiltered",
       word<AttitudeReference>({{AttitudeReference::filtered, "filtered"}, {AttitudeReference::unfiltered, "unfiltered"}}, &S::metrics_attitude_reference).written_if(unfiltered).after("window_s")},
  };
  const std::vector<std::pair<const char*, const char*>> uncertain = {
      {"mass", "plant mass"}, {"Ixx", "plant Ixx"}, {"Iyy", "plant Iyy"}, {"Izz", "plant Izz"},
      {"cross_inertia", "every cross term of the plant's inertia (needs one that is not zero)"},
      {"motor_time_constant", "motor lag (rotors mode with a lag)"},
      {"drag_to_thrust", "yaw reaction per unit thrust (rotors mode, the thrust-level model)"}};
  for (const auto& [name, what] : uncertain)
    f.push_back({std::string("uncertainty.parameters.") + name, "", "—", list_of(2, number_gt(0, 1e3)),
                 std::string("[lo, hi] factors, lo <= hi, on the ") + what, {}, "", ""});
  return f;
}

std::vector<Field>& table() {
  static std::vector<Field> fields = declarations();
  return fields;
}

std::mutex& table_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

const std::vector<Field>& scenario_fields() { return table(); }

/// key → the indices of its declarations in table(), rebuilt when a controller declares more.
const std::unordered_map<std::string, std::vector<std::size_t>>& index() {
  static std::unordered_map<std::string, std::vector<std::size_t>> by_key;
  static std::size_t indexed = 0;
  const std::lock_guard<std::mutex> lock(table_mutex());  // loaders on several threads
  if (indexed != table().size()) {
    by_key.clear();
    for (std::size_t i = 0; i < table().size(); ++i) by_key[table()[i].key].push_back(i);
    indexed = table().size();
  }
  return by_key;
}

const Field& field(const std::string& key, const std::string& when) {
  const auto it = index().find(key);
  if (it == index().end())
    throw std::logic_error("the scenario schema declares no key '" + key + "' (src/experiments/schema.cpp)");
  const Field* fallback = nullptr;
  for (std::size_t i : it->second) {
    const Field& f = table()[i];
    if (f.when == when) return f;
    if (f.when.empty()) fallback = &f;
  }
  if (fallback) return *fallback;
  throw std::logic_error("the scenario schema declares '" + key + "' only for " + table()[it->second.front()].when);
}

bool declared(const std::string& key) { return index().count(key) > 0; }

namespace {

/// Whether a `when` condition ("reference.type=lemniscate") holds for `s`: the bound key's word.
bool holds(const std::string& when, const Scenario& s) {
  const auto eq = when.find('=');
  const Field& on = field(when.substr(0, eq));
  if (!on.bind.bound()) return false;
  const Binding::Value v = on.bind.get(s);
  const std::string* word = std::get_if<std::string>(&v);
  return word && *word == when.substr(eq + 1);
}

}  // namespace

const Field& active_declaration(const Field& any, const Scenario& s) {
  const Field* fallback = &any;
  for (std::size_t i : index().at(any.key)) {
    const Field& f = table()[i];
    if (!f.when.empty() && holds(f.when, s)) return f;
    if (f.when.empty()) fallback = &f;
  }
  return *fallback;
}

std::vector<const Field*> section_fields(const std::string& section, bool written_order) {
  const auto leaf = [&](const Field& f) { return f.key.substr(section.empty() ? 0 : section.size() + 1); };
  std::vector<const Field*> out;
  std::set<std::string> seen;
  for (const Field& f : table()) {
    const auto dot = f.key.rfind('.');
    if ((dot == std::string::npos ? std::string() : f.key.substr(0, dot)) != section) continue;
    if (seen.insert(f.key).second) out.push_back(&f);
  }
  if (written_order) {
    const std::vector<const Field*> declared_order = out;
    for (const Field* f : declared_order) {
      if (f->bind.written_after.empty()) continue;
      out.erase(std::find(out.begin(), out.end(), f));
      auto sibling = std::find_if(out.begin(), out.end(), [&](const Field* g) { return leaf(*g) == f->bind.written_after; });
      if (sibling == out.end()) throw std::logic_error("'" + f->key + "' is written after '" + f->bind.written_after + "', which is not declared beside it");
      out.insert(sibling + 1, f);
    }
  }
  return out;
}

bool applies(const Field& f, const Scenario& s) { return !f.bind.applies || f.bind.applies(s); }

void declare_fields(const std::vector<Field>& fields) {
  const std::lock_guard<std::mutex> lock(table_mutex());
  for (const Field& f : fields) {
    for (const Field& e : table())
      if (e.key == f.key && e.when == f.when) throw std::invalid_argument("the scenario schema declares '" + f.key + "' twice");
    table().push_back(f);
  }
}

const std::vector<CrossFieldRule>& cross_field_rules() {
  static const std::vector<CrossFieldRule> rules = {
      {{"vehicle.inertia_kgm2"}, "each principal moment at most the sum of the other two (a rigid body's inertia)"},
      {{"plant.inertia_scale", "plant.cross_inertia_kgm2"},
       "the plant's tensor diag(inertia_scale ∘ vehicle.inertia_kgm2) + cross terms positive definite, its principal moments each at most the sum of the other two; a sweep's sample that breaks it is `invalid_config`"},
      {{"plant.actuator.thrust_min_n", "plant.actuator.thrust_max_n"}, "thrust_min_n < thrust_max_n, and thrust_max_n above the plant's weight"},
      {{"plant.actuator.rotor_thrust_min_n", "plant.actuator.rotor_thrust_max_n"}, "rotor_thrust_min_n < rotor_thrust_max_n, and four of them above the plant's weight"},
      {{"plant.actuator.rotor_speed_min_radps", "plant.actuator.rotor_speed_max_radps"}, "rotor_speed_min_radps < rotor_speed_max_radps"},
      {{"plant.actuator.thrust_coefficient_n_s2"}, "with k_F the rotor thrusts and the drag-to-thrust ratio are derived, so rotor_thrust_*_n and drag_to_thrust_m may not be given beside it; without it moment_coefficient_nm_s2 and rotor_speed_*_radps may not be given"},
      {{"plant.actuator.mode"}, "wrench keys in wrench mode, rotor keys in rotors mode, never the other mode's"},
      {{"controller.outer.tilt_handling", "controller.outer.tilt_faces", "controller.outer.max_accel_rate_mps3"},
       "tilt_faces and max_accel_rate_mps3 only with tilt_handling: constrained (clamp reads neither); a file's own may stay when --set switches the mode to clamp"},
      {{"controller.outer.prefilter", "controller.outer.prefilter_bandwidth_radps"},
       "prefilter_bandwidth_radps only with prefilter: true; a file's own may stay when --set switches the prefilter off"},
      {{"plant.actuator.layout", "plant.actuator.rotors"}, "one of the two: the layout is a shorthand for a rotor table"},
      {{"plant.actuator.rotors"}, "thrust, roll, pitch and yaw torque independent (the allocation matrix invertible) and "
                                  "every rotor's share of the zero-torque thrust > 0 (the centre of mass inside the rotors)"},
      {{"plant.actuator.rotors[].thrust_coefficient_n_s2", "plant.actuator.rotors[].moment_coefficient_nm_s2",
        "plant.actuator.thrust_coefficient_n_s2"}, "a rotor's own k_F and k_M only with the speed model"},
      {{"vehicle.aero.enabled", "vehicle.aero.rotor_drag_n_s2_per_m", "plant.actuator.thrust_coefficient_n_s2"},
       "the rotor terms (rotor drag, induced inflow, translational lift, flapping) fly only with the speed model"},
      {{"controller.inner.gamma", "controller.inner.omega_u"}, "gamma > omega_u (every channel's, with channel_weights)"},
      {{"controller.inner.weights", "controller.inner.channel_weights", "controller.inner.omega1"}, "one form of the weights: the four ω's, weights or channel_weights"},
      {{"controller.outer.horizon_N2", "controller.outer.control_horizon_Nu"}, "horizon_N2 >= control_horizon_Nu"},
      {{"controller.outer.dt_s", "controller.inner.rate_hz"}, "dt_s a whole number of inner periods 1/rate_hz"},
      {{"controller.outer.thrust_min_n", "controller.outer.thrust_max_n"}, "thrust_min_n < thrust_max_n"},
      {{"controller.cascade_pid.attitude_rate_hz", "controller.cascade_pid.position_rate_hz"}, "each divides rate_hz"},
      {{"controller.type"}, "a controller's section (controller.inner, controller.outer, controller.cascade_pid, …) only for a controller that reads it; `compare`, which flies every controller, takes every section"},
      {{"simulation.dt_s"}, "divides the controller's period"},
      {{"duration_s", "simulation.dt_s"}, "duration_s >= simulation.dt_s (at least one step) and at most 1e8 steps"},
      {{"simulation.log_rate_hz", "duration_s"}, "its period a whole number of simulation steps and at most duration_s (a row after the first)"},
      {{"sensors.delay_s"}, "a whole number of simulation steps, at most 1e6"},
      {{"initial_state.euler_rad"}, "roll and pitch within π/2 − 0.001 rad of level (the Euler angles' singularity)"},
      {{"controller.outer.attitude_update", "controller.outer.attitude_inversion"}, "inner and inner_feedforward need attitude_inversion: exact"},
      {{"controller.outer.schedule", "controller.outer.dt_s", "controller.inner.rate_hz", "controller.outer.horizon_N2"},
       "spread: at least 2·horizon_N2 + 33 inner periods in an MPC period, dt_s × rate_hz (45 at N2 = 6, 63 at N2 = 15)"},
      {{"reference.yaw_swing_rad", "reference.yaw_swing_rate_radps"}, "a non-zero yaw_swing_rad needs a non-zero yaw_swing_rate_radps (an amplitude of 0 is no swing, whatever the rate)"},
      {{"initial_state.body_rate_radps", "initial_state.euler_rate_radps"},
       "one of the two (a --set of one replaces the other given by the file; a file that gives both is refused); "
       "the body rates' Euler rates at the initial attitude finite and inside ±1000 rad/s"},
      {{"wind.steady_mps", "vehicle.aero.enabled", "plant.linear_drag_nspm"},
       "a steady wind that is not zero needs drag it reaches: plant.linear_drag_nspm (inertial axes) not 0 along an axis the "
       "wind has a component along, or vehicle.aero.enabled with a coefficient that is not 0 (body frame: any wind reaches "
       "it at some attitude)"},
      {{"reference.points[].t_s"}, "strictly increasing"},
      {{"reference"}, "its position and first four derivatives finite over the whole run (checked by sampling it), never scored as zeros"},
      {{"disturbances[].duration_s", "disturbances[].type"}, "> 0 for ramp, pulse and one_minus_cosine; none for a step; >= 0 for dryden; dryden has no force_n or moment_nm"},
      {{"metrics.window_s", "duration_s"}, "start < end and start < duration_s"},
      {{"uncertainty.parameters"}, "a parameter the chosen plant has: motor_time_constant in rotors mode with a lag, drag_to_thrust in rotors mode's thrust-level model, cross_inertia with a cross term that is not zero"},
  };
  return rules;
}

bool in_controller_table(const Field& f) {
  // controller.SECTION.KEY of a controller: its own table lists it (`quadtrack controllers`); the sections
  // themselves and the keys nested deeper (controller.inner.weights.Q) stay in the schema's table.
  return !f.owners.empty() && std::count(f.key.begin(), f.key.end(), '.') == 2;
}

std::string schema_markdown() {
  std::ostringstream os;
  os << "| key | unit | default | range | meaning |\n|---|---|---|---|---|\n";
  for (const Field& f : table()) {
    if (in_controller_table(f)) continue;  // under Controllers
    std::string meaning = f.description;
    if (!f.when.empty()) meaning = "(" + f.when + ") " + meaning;
    os << "| `" << f.key << "` | " << (f.unit.empty() ? "—" : markdown_cell(f.unit)) << " | " << markdown_cell(f.default_text)
       << " | " << markdown_cell(f.range.table()) << " | " << markdown_cell(meaning) << " |\n";
  }
  os << "\nCross-field rules, checked after every key is read:\n\n";
  for (const CrossFieldRule& r : cross_field_rules()) {
    std::string keys;
    for (const std::string& k : r.keys) keys += (keys.empty() ? "" : ", ") + ("`" + k + "`");
    os << "- " << keys << ": " << markdown_cell(r.rule) << "\n";
  }
  return os.str();
}

std::string schema_json_text() {
  nlohmann::json all = nlohmann::json::array();
  for (const Field& f : table()) {
    nlohmann::json j = {{"key", f.key}, {"unit", f.unit}, {"default", f.default_text}, {"range", f.range.table()},
                        {"description", f.description}, {"owners", f.owners}, {"when", f.when}};
    if (f.range.kind == Range::Kind::number || f.range.kind == Range::Kind::integer) {
      j["min"] = f.range.lo;
      j["max"] = f.range.hi;
      j["min_exclusive"] = f.range.lo_open;
      j["max_exclusive"] = f.range.hi_open;
      j["integer"] = f.range.kind == Range::Kind::integer;
      j["count"] = f.range.count;
    }
    all.push_back(j);
  }
  nlohmann::json rules = nlohmann::json::array();
  for (const CrossFieldRule& r : cross_field_rules()) rules.push_back({{"keys", r.keys}, {"rule", r.rule}});
  return nlohmann::json{{"fields", all}, {"rules", rules}}.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace quadtrack
