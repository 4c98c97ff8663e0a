#include "io/scenario_checks.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "experiments/design.hpp"
#include "experiments/schema.hpp"
#include "math/rotations.hpp"

namespace quadtrack {

using namespace yaml_reading;

void check_initial_rates(const Context& c, MapReader& i, Scenario& s) {
  // Body rates [p, q, r] (RotorPy's w) are an alternative to the Euler rates: converted through the ZYX
  // kinematics at the initial attitude, η̇ = W(η)⁻¹ ω, so the plant starts with exactly these body rates.
  // The scenario keeps them as given (scenario.yaml writes body_rate_radps back), so a reload at another
  // attitude converts them there. Both in the file (whichever a --set replaces), or both by --set, are
  // refused; a --set of one over a file that gives only the other replaces it.
  if (!i.has("body_rate_radps")) return;
  const std::string body = i.key("body_rate_radps"), euler = i.key("euler_rate_radps");
  if (i.has("euler_rate_radps")) {
    const bool body_set = c.overridden.count(body) > 0, euler_set = c.overridden.count(euler) > 0;
    const bool body_in_file = !body_set || c.replaced.count(body) > 0, euler_in_file = !euler_set || c.replaced.count(euler) > 0;
    if ((body_in_file && euler_in_file) || (body_set && euler_set)) {
      // Named at the file's key when the file holds both: the conflict is the file's own.
      const bool at_euler = body_set && !euler_set;
      const std::string& k = at_euler ? euler : body;
      const YAML::Node n = i.node(at_euler ? "euler_rate_radps" : "body_rate_radps");
      fail(c, n, k, show(n),
           "either " + body + " or " + euler + ", not both (one initial rotation rate)" +
               (body_in_file && euler_in_file && (body_set || euler_set) ? "; the file gives both, whatever --set replaces" : ""));
    }
    if (euler_set) {  // the --set Euler rates win over the file's body rates
      s.initial_body_rate_given = false;
      return;
    }
  }
  const Vector3d eta_dot = body_rate_to_euler_rate(s.initial_state.euler_rad) * s.initial_body_rate_radps;
  // Near pitch ±π/2, W(η)⁻¹ grows as 1/cos θ: a modest body rate can need Euler rates no key may hold.
  if (!eta_dot.allFinite() || eta_dot.cwiseAbs().maxCoeff() > kMaxRateRadps)
    fail(c, i.node("body_rate_radps"), body, show(i.node("body_rate_radps")),
         "body rates whose Euler rates at " + i.key("euler_rad") + " are finite and inside ±" + num(kMaxRateRadps) + " (" + euler +
             "'s range); here they are [" + num(eta_dot.x()) + ", " + num(eta_dot.y()) + ", " + num(eta_dot.z()) + "] rad/s");
  s.initial_state.euler_rate_radps = eta_dot;
}

void check_steady_wind(const Context& c, MapReader& wind, const Scenario& s) {
  // A steady wind acts only through drag on the airspeed: refused where no drag it reaches, as it would
  // change nothing. plant.linear_drag_nspm acts along the inertial axes, D ⊙ (wind − ξ̇), so the wind
  // reaches it exactly when it has a component along an axis whose coefficient is not zero. vehicle.aero
  // acts in the body frame on Rᵀ(ξ̇ − wind), and its parasitic drag on the whole airspeed's norm: at some
  // attitude and velocity any wind reaches any coefficient there, so one that is not zero is enough.
  const AeroParams& a = s.vehicle.aero;
  const Vector3d& w = s.steady_wind_mps;
  const Vector3d& d = s.plant.linear_drag_nspm;
  const bool aero = a.enabled && (!a.parasitic_drag.isZero(0) || a.rotor_terms());
  const bool linear = ((w.array() != 0) && (d.array() != 0)).any();
  if (!wind.has("steady_mps") || w.isZero(0) || aero || linear) return;
  const std::string aero_state = "vehicle.aero.enabled is " + std::string(a.enabled ? "true with every coefficient 0" : "false");
  std::string drag = "[";
  for (int k = 0; k < 3; ++k) drag += num(d[k]) + (k < 2 ? ", " : "]");
  fail(c, wind.node("steady_mps"), wind.key("steady_mps"), show(wind.node("steady_mps")),
       d.isZero(0)
           ? "no wind here: it acts only through drag on the airspeed, and this plant has none (" + aero_state +
                 ", plant.linear_drag_nspm is [0, 0, 0]); enable vehicle.aero (a preset carries its coefficients) or set "
                 "plant.linear_drag_nspm, or remove the wind"
           : "no wind here: it acts only through drag on the airspeed, and plant.linear_drag_nspm " + drag +
                 " acts along the inertial axes whose coefficient is not 0, none of which the wind blows along (" +
                 aero_state + "); give the drag a coefficient along the wind, enable vehicle.aero, or remove the wind");
}

/// controller.defaults, once every key is read (the rule needs the vehicle, the actuator and the rates):
/// it fills in only what the file (after --set) leaves unset.
void apply_defaults(Scenario& s, const YAML::Node& root, const yaml_reading::Context& c) {
  const YAML::Node ctl = root.IsMap() ? root["controller"] : YAML::Node();
  const YAML::Node in = ctl.IsMap() ? ctl["inner"] : YAML::Node();
  const YAML::Node out = ctl.IsMap() ? ctl["outer"] : YAML::Node();
  bool weights_given = false;
  if (in.IsMap())
    for (const char* k : {"omega1", "omega2", "omega3", "omega_u", "gamma", "weights", "channel_weights"})
      weights_given = weights_given || in[k].IsDefined();
  const auto given = [&](const char* key) { return out.IsMap() && out[key].IsDefined(); };
  s.outer_given = {given("attitude_update"), given("reference_thrust"), given("drag_feedforward")};
  s.inner_weights_given = weights_given;
  try {
    apply_controller_defaults(s);
  } catch (const std::exception& e) {
    const YAML::Node n = ctl.IsMap() && ctl["defaults"].IsDefined() ? ctl["defaults"] : (ctl.IsDefined() ? ctl : root);
    throw ConfigError(c.where(n, "controller.defaults") + ": controller.defaults: the design rule found no weights for this vehicle: " +
                      e.what() + " (give the weights, or set controller.defaults: paper)");
  }
}

void check_reference_path(const Scenario& s, const Reference& reference, const YAML::Node& ref_node, const Context& c) {
  // The reference is flown and scored over the whole run: its position and first four derivatives must
  // be finite there, or a run would be scored against NaN (written as zeros). Sampled at up to 2000
  // evenly spaced times and both ends; a waypoint spline, which can ring between samples that far apart,
  // also at every simulation step inside its segments that the run flies (up to kFlownSamples in all,
  // then evenly within each segment) and the middle of every segment. Each sample is a few multiplications.
  constexpr double kFlownSamples = 2e5;
  const long n = std::clamp<long>(std::lround(s.duration_s / s.sim_dt_s), 1, 2000);
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(n) + 1 + s.reference.points.size());
  for (long k = 0; k <= n; ++k) times.push_back(s.duration_s * static_cast<double>(k) / static_cast<double>(n));
  if (s.reference.type == ReferenceType::waypoints) {
    const std::vector<Waypoint>& p = s.reference.points;
    const double flown = std::min(p.empty() ? 0.0 : p.back().t_s, s.duration_s) - std::max(p.empty() ? 0.0 : p.front().t_s, 0.0);
    const double step = std::max(s.sim_dt_s, flown / kFlownSamples);  // the run's own instants, or as close as the budget allows
    for (std::size_t i = 0; i + 1 < p.size(); ++i) {
      times.push_back(0.5 * (p[i].t_s + p[i + 1].t_s));
      const double a = std::max(p[i].t_s, 0.0), b = std::min(p[i + 1].t_s, s.duration_s);
      for (double k = std::ceil(a / step); k * step <= b; k += 1.0) times.push_back(k * step);
    }
  }
  static const char* kOrder[] = {"position", "velocity", "acceleration", "jerk", "snap"};
  for (const double t : times) {
    const ReferenceSample r = reference.sample(t);
    // A waypoint spline through badly spaced points stays finite but rings far outside any path
    // (10^23 m between points 1 m apart): its position must stay within the declared range.
    if (r.position[0].allFinite() && r.position[0].cwiseAbs().maxCoeff() > kMaxPositionM)
      throw ConfigError(c.where(ref_node, "reference") + ": reference: its position at t = " + num(t) + " s is " +
                        num(r.position[0].cwiseAbs().maxCoeff()) + " m from the origin; expected a path within " +
                        num(kMaxPositionM) + " m (waypoints this close in time to a distant point make the spline ring: "
                        "space them further apart)");
    // So can the spline through the waypoints' yaws (without the constant yaw_rad and the swing): it must
    // stay within the range the points' yaw_rad is declared in.
    if (s.reference.points_yaw_given && s.reference.built_spline) {
      const double own = s.reference.built_spline->sample(t).yaw[0] - s.reference.yaw_rad;
      if (std::isfinite(own) && std::abs(own) > kMaxAngleRad)
        throw ConfigError(c.where(ref_node, "reference.points") + ": reference.points: the spline through their yaw_rad is " +
                          num(own) + " rad at t = " + num(t) + " s; expected a yaw within " + num(kMaxAngleRad) +
                          " rad, the range of reference.points[].yaw_rad (the spline swings past its points, the further the "
                          "closer they are in time and the larger their yaws: space them further apart, or give smaller yaws)");
    }
    for (int d = 0; d < 5; ++d) {
      if (r.position[d].allFinite() && std::isfinite(r.yaw[d]) && r.position[d].cwiseAbs().maxCoeff() < 1e150 &&
          std::abs(r.yaw[d]) < 1e150)
        continue;
      throw ConfigError(c.where(ref_node, "reference") + ": reference: its " + kOrder[d] + " at t = " + num(t) +
                        " s is not finite (or beyond 1e150); expected a path whose position and first four "
                        "derivatives stay finite over the run: lower angular_rate_radps, radius_m or amplitude_m, "
                        "or space the waypoints further apart");
    }
  }
}

}  // namespace quadtrack
