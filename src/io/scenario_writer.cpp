#include "io/scenario_writer.hpp"

#include "experiments/controllers.hpp"
#include "experiments/schema.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <type_traits>

#include <yaml-cpp/yaml.h>

namespace quadtrack {

namespace {

/// yaml-cpp's emitter with every double written as the shortest decimal that reads back to the same
/// double (std::to_chars: 0.74, not 0.73999999999999999 as a fixed 17 digits give), so scenario.yaml
/// shows the numbers as a person wrote them and still round-trips exactly. Everything else passes
/// through unchanged.
class ShortestEmitter {
 public:
  template <class T>
  ShortestEmitter& operator<<(const T& v) {
    if constexpr (std::is_floating_point_v<T>) {
      const double d = static_cast<double>(v);
      if (std::isfinite(d)) {
        char buf[32];
        const auto r = std::to_chars(buf, buf + sizeof buf, d);
        std::string text(buf, r.ptr);
        // YAML 1.1 readers (PyYAML's safe_load) take an exponent form as a float only with a dot in its
        // mantissa: 6e-05 would come back a string there, 6.0e-05 is a float in both 1.1 and 1.2.
        if (const auto e = text.find('e'); e != std::string::npos && text.find('.') == std::string::npos)
          text.insert(e, ".0");
        e_ << text;
        return *this;
      }
    }
    e_ << v;
    return *this;
  }
  const char* c_str() const { return e_.c_str(); }
  void SetDoublePrecision(int n) { e_.SetDoublePrecision(n); }

 private:
  YAML::Emitter e_;
};

template <class E, class V>
void seq(E& e, const V& v) {
  e << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < v.size(); ++i) e << v[i];
  e << YAML::EndSeq;
}

const char* name(DisturbanceType t) {
  switch (t) {
    case DisturbanceType::step: return "step";
    case DisturbanceType::ramp: return "ramp";
    case DisturbanceType::pulse: return "pulse";
    case DisturbanceType::one_minus_cosine: return "one_minus_cosine";
    case DisturbanceType::dryden: return "dryden";
  }
  return "?";
}

const char* name(TerminalWeight t) {
  switch (t) {
    case TerminalWeight::dare: return "dare";
    case TerminalWeight::none: return "none";
    case TerminalWeight::Q: return "Q";
    case TerminalWeight::dare_plus_q: return "dare_plus_q";
  }
  return "?";
}

}  // namespace

std::string scenario_to_yaml(const Scenario& s) {
  ShortestEmitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << s.name;
  if (!s.description.empty()) e << YAML::Key << "description" << YAML::Value << s.description;
  e << YAML::Key << "duration_s" << YAML::Value << s.duration_s;

  e << YAML::Key << "vehicle" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "mass_kg" << YAML::Value << s.vehicle.mass_kg;
  // With a rotor table the arm length is the table's hub distance, derived on loading: not written, so
  // the table can be replaced (--set, with_overrides) without an arm length of the old one standing by.
  if (!(s.plant.actuator.mode == ActuatorMode::rotors && s.plant.actuator.layout == RotorLayout::table))
    e << YAML::Key << "arm_length_m" << YAML::Value << s.vehicle.arm_length_m;
  e << YAML::Key << "gravity_mps2" << YAML::Value << s.vehicle.gravity_mps2;
  e << YAML::Key << "inertia_kgm2" << YAML::Value;
  seq(e, s.vehicle.inertia_kgm2);
  e << YAML::Key << "inertia_check" << YAML::Value << (s.rigid_body_inertia ? "rigid_body" : "positive_definite");
  if (!(s.vehicle.aero == AeroParams{})) {  // only when set, so scenarios without aerodynamics hash as before
    const AeroParams& a = s.vehicle.aero;
    e << YAML::Key << "aero" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "enabled" << YAML::Value << a.enabled;
    e << YAML::Key << "parasitic_drag_n_s2_per_m2" << YAML::Value;
    seq(e, a.parasitic_drag);
    e << YAML::Key << "rotor_drag_n_s2_per_m" << YAML::Value << a.rotor_drag;
    e << YAML::Key << "induced_inflow_n_s2_per_m" << YAML::Value << a.induced_inflow;
    e << YAML::Key << "translational_lift_n_s2_per_m2" << YAML::Value << a.translational_lift;
    e << YAML::Key << "flapping_moment_n_s2" << YAML::Value << a.flapping_moment;
    e << YAML::EndMap;
  }
  e << YAML::EndMap;

  e << YAML::Key << "plant" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "mass_scale" << YAML::Value << s.plant.mass_scale;
  e << YAML::Key << "inertia_scale" << YAML::Value;
  if ((s.plant.inertia_scale.array() == s.plant.inertia_scale[0]).all()) {
    e << s.plant.inertia_scale[0];
  } else {
    seq(e, s.plant.inertia_scale);
  }
  e << YAML::Key << "linear_drag_nspm" << YAML::Value;
  seq(e, s.plant.linear_drag_nspm);
  e << YAML::Key << "cross_inertia_kgm2" << YAML::Value << YAML::Flow << YAML::BeginMap;
  e << YAML::Key << "xy" << YAML::Value << s.plant.cross_inertia_kgm2[0];
  e << YAML::Key << "xz" << YAML::Value << s.plant.cross_inertia_kgm2[1];
  e << YAML::Key << "yz" << YAML::Value << s.plant.cross_inertia_kgm2[2];
  e << YAML::EndMap;
  const ActuatorParams& a = s.plant.actuator;
  e << YAML::Key << "actuator" << YAML::Value << YAML::BeginMap;
  if (a.mode == ActuatorMode::wrench) {
    e << YAML::Key << "mode" << YAML::Value << "wrench";
    e << YAML::Key << "thrust_min_n" << YAML::Value << a.thrust_min_n;
    e << YAML::Key << "thrust_max_n" << YAML::Value << a.thrust_max_n;
    e << YAML::Key << "torque_max_nm" << YAML::Value;
    seq(e, a.torque_max_nm);
  } else {
    e << YAML::Key << "mode" << YAML::Value << "rotors";
    if (a.layout == RotorLayout::table) {
      e << YAML::Key << "rotors" << YAML::Value << YAML::BeginSeq;
      for (const RotorSpec& r : a.rotors) {
        e << YAML::Flow << YAML::BeginMap << YAML::Key << "position_m" << YAML::Value;
        seq(e, r.position_m);
        e << YAML::Key << "direction" << YAML::Value << r.direction;
        if (r.thrust_coefficient > 0) e << YAML::Key << "thrust_coefficient_n_s2" << YAML::Value << r.thrust_coefficient;
        if (r.moment_coefficient > 0) e << YAML::Key << "moment_coefficient_nm_s2" << YAML::Value << r.moment_coefficient;
        e << YAML::EndMap;
      }
      e << YAML::EndSeq;
    } else {
      e << YAML::Key << "layout" << YAML::Value << (a.layout == RotorLayout::plus ? "plus" : "x");
    }
    if (a.speed_model()) {
      e << YAML::Key << "thrust_coefficient_n_s2" << YAML::Value << a.thrust_coefficient;
      e << YAML::Key << "moment_coefficient_nm_s2" << YAML::Value << a.moment_coefficient;
      e << YAML::Key << "rotor_speed_min_radps" << YAML::Value << a.rotor_speed_min_radps;
      e << YAML::Key << "rotor_speed_max_radps" << YAML::Value << a.rotor_speed_max_radps;
      e << YAML::Key << "motor_time_constant_s" << YAML::Value << a.motor_time_constant_s;
    } else {  // the key order of before the speed model, so existing scenarios hash as they did
      e << YAML::Key << "rotor_thrust_min_n" << YAML::Value << a.rotor_thrust_min_n;
      e << YAML::Key << "rotor_thrust_max_n" << YAML::Value << a.rotor_thrust_max_n;
      e << YAML::Key << "motor_time_constant_s" << YAML::Value << a.motor_time_constant_s;
      e << YAML::Key << "drag_to_thrust_m" << YAML::Value << a.drag_to_thrust_m;
    }
  }
  e << YAML::EndMap << YAML::EndMap;

  e << YAML::Key << "initial_state" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "position_m" << YAML::Value;
  seq(e, s.initial_state.position_m);
  e << YAML::Key << "euler_rad" << YAML::Value;
  seq(e, s.initial_state.euler_rad);
  e << YAML::Key << "velocity_mps" << YAML::Value;
  seq(e, s.initial_state.velocity_mps);
  e << YAML::Key << "euler_rate_radps" << YAML::Value;
  seq(e, s.initial_state.euler_rate_radps);
  e << YAML::EndMap;

  const ReferenceParams& r = s.reference;
  if (s.reference_given) {  // a scenario loaded without one (reference_optional) is written without one
  e << YAML::Key << "reference" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "type" << YAML::Value << to_string(r.type);
  switch (r.type) {
    case ReferenceType::helix:
    case ReferenceType::circle3d:
      e << YAML::Key << "center_m" << YAML::Value;
      seq(e, r.center_m);
      e << YAML::Key << "radius_m" << YAML::Value << r.radius_m;
      e << YAML::Key << "angular_rate_radps" << YAML::Value << r.angular_rate_radps;
      e << YAML::Key << "z0_m" << YAML::Value << r.z0_m;
      if (r.type == ReferenceType::helix) {
        e << YAML::Key << "phase_rad" << YAML::Value << r.phase_rad;
        e << YAML::Key << "climb_rate_mps" << YAML::Value << r.climb_rate_mps;
      } else {
        e << YAML::Key << "z_amplitude_m" << YAML::Value << r.z_amplitude_m;
      }
      break;
    case ReferenceType::lemniscate:
      e << YAML::Key << "center_m" << YAML::Value;
      seq(e, r.center3_m);
      e << YAML::Key << "amplitude_m" << YAML::Value;
      seq(e, r.amplitude_m);
      e << YAML::Key << "angular_rate_radps" << YAML::Value << r.angular_rate_radps;
      break;
    case ReferenceType::hover:
      e << YAML::Key << "position_m" << YAML::Value;
      seq(e, r.position_m);
      break;
    case ReferenceType::waypoints:
      e << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
      for (const Waypoint& w : r.points) {
        e << YAML::Flow << YAML::BeginMap << YAML::Key << "t_s" << YAML::Value << w.t_s;
        e << YAML::Key << "position_m" << YAML::Value;
        seq(e, w.position_m);
        e << YAML::EndMap;
      }
      e << YAML::EndSeq;
      break;
  }
  e << YAML::Key << "yaw_rad" << YAML::Value << r.yaw_rad;
  e << YAML::EndMap;
  }

  e << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "type" << YAML::Value << s.controller;
  // Only the sections the chosen controller reads: the loader refuses another controller's.
  const auto reads = [&](const std::string& section) {
    const std::vector<std::string>& o = field("controller." + section).owners;
    return o.empty() || std::find(o.begin(), o.end(), s.controller) != o.end();
  };
  if (reads("inner")) {
  e << YAML::Key << "inner" << YAML::Value << YAML::BeginMap;
  if (s.inner.channels) {
    const HinfChannelWeights& w = *s.inner.channels;
    e << YAML::Key << "channel_weights" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "omega1" << YAML::Value;
    seq(e, w.omega1);
    e << YAML::Key << "omega2" << YAML::Value;
    seq(e, w.omega2);
    e << YAML::Key << "omega3" << YAML::Value;
    seq(e, w.omega3);
    e << YAML::Key << "omega_u" << YAML::Value;
    seq(e, w.omega_u);
    e << YAML::Key << "gamma" << YAML::Value << w.gamma;
    e << YAML::EndMap;
  } else if (s.inner.general) {
    const HinfGeneralWeights& g = *s.inner.general;
    auto matrix = [&](const char* key, const auto& m) {
      e << YAML::Key << key << YAML::Value << YAML::BeginSeq;
      for (int i = 0; i < m.rows(); ++i) {
        e << YAML::Flow << YAML::BeginSeq;
        for (int j = 0; j < m.cols(); ++j) e << m(i, j);
        e << YAML::EndSeq;
      }
      e << YAML::EndSeq;
    };
    e << YAML::Key << "weights" << YAML::Value << YAML::BeginMap;
    matrix("Q", g.Q);
    matrix("S", g.S);
    matrix("R", g.R);
    e << YAML::Key << "gamma" << YAML::Value << g.gamma;
    e << YAML::EndMap;
  } else {
    e << YAML::Key << "omega1" << YAML::Value << s.inner.weights.omega1;
    e << YAML::Key << "omega2" << YAML::Value << s.inner.weights.omega2;
    e << YAML::Key << "omega3" << YAML::Value << s.inner.weights.omega3;
    e << YAML::Key << "omega_u" << YAML::Value << s.inner.weights.omega_u;
    e << YAML::Key << "gamma" << YAML::Value << s.inner.weights.gamma;
  }
  e << YAML::Key << "rate_hz" << YAML::Value << s.inner.rate_hz;
  e << YAML::EndMap;
  e << YAML::Key << "outer" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "dt_s" << YAML::Value << s.outer.dt_s;
  e << YAML::Key << "horizon_N2" << YAML::Value << s.outer.horizon_N2;
  e << YAML::Key << "control_horizon_Nu" << YAML::Value << s.outer.control_horizon_Nu;
  e << YAML::Key << "Q_diag" << YAML::Value;
  seq(e, s.outer.Q_diag);
  e << YAML::Key << "R_diag" << YAML::Value;
  seq(e, s.outer.R_diag);
  if (s.controller == "fully_actuated_hinf_mpcxyz") {
    e << YAML::Key << "Q_z_diag" << YAML::Value;
    seq(e, s.outer_z.Q_diag);
    e << YAML::Key << "R_z" << YAML::Value << s.outer_z.R;
    const ZWeights z = resolved_z_block(s);  // the bounds the controller uses
    e << YAML::Key << "thrust_min_n" << YAML::Value << *z.thrust_min_n;
    e << YAML::Key << "thrust_max_n" << YAML::Value << *z.thrust_max_n;
  }
  e << YAML::Key << "terminal" << YAML::Value << name(s.outer.terminal);
  e << YAML::Key << "max_tilt_rad" << YAML::Value << s.outer.max_tilt_rad;
  // Keys the loop does not read in this mode are left out (the loader refuses them there).
  if (s.outer.prefilter) e << YAML::Key << "prefilter_bandwidth_radps" << YAML::Value << s.outer.prefilter_bandwidth_radps;
  e << YAML::Key << "tilt_handling" << YAML::Value
    << (s.outer.tilt_handling == TiltHandling::constrained ? "constrained" : "clamp");
  if (s.outer.tilt_handling == TiltHandling::constrained) {
    e << YAML::Key << "tilt_faces" << YAML::Value << s.outer.tilt_faces;
    e << YAML::Key << "max_accel_rate_mps3" << YAML::Value << s.outer.max_accel_rate_mps3;
  }
  e << YAML::Key << "feedforward_lead_s" << YAML::Value << s.outer.feedforward_lead_s;
  e << YAML::Key << "prefilter" << YAML::Value << s.outer.prefilter;
  e << YAML::Key << "attitude_inversion" << YAML::Value
    << (s.outer.attitude_inversion == AttitudeInversion::small_angle ? "small_angle" : "exact");
  e << YAML::Key << "anti_windup" << YAML::Value << (s.outer.anti_windup_on_limits ? "limits" : "allocator");
  e << YAML::EndMap;
  }
  if (reads("cascade_pid")) {
  e << YAML::Key << "cascade_pid" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "bandwidth_radps" << YAML::Value << s.cascade.bandwidth_radps;
  e << YAML::Key << "max_tilt_rad" << YAML::Value << s.cascade.max_tilt_rad;
  e << YAML::Key << "velocity_integral_limit_mps2" << YAML::Value << s.cascade.velocity_integral_limit_mps2;
  e << YAML::Key << "rate_integral_limit_radps2" << YAML::Value << s.cascade.rate_integral_limit_radps2;
  e << YAML::Key << "rate_hz" << YAML::Value << s.cascade.rate_hz;
  e << YAML::Key << "attitude_rate_hz" << YAML::Value << s.cascade.attitude_rate_hz;
  e << YAML::Key << "position_rate_hz" << YAML::Value << s.cascade.position_rate_hz;
  e << YAML::Key << "actuator_lag_s" << YAML::Value << s.cascade.actuator_lag_s;
  e << YAML::Key << "derivative_filter_ratio" << YAML::Value << s.cascade.derivative_filter_ratio;
  e << YAML::EndMap;
  }
  if (reads("geometric_se3")) {
  e << YAML::Key << "geometric_se3" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "attitude_bandwidth_radps" << YAML::Value << s.se3.attitude_bandwidth_radps;
  e << YAML::Key << "position_bandwidth_radps" << YAML::Value << s.se3.position_bandwidth_radps;
  e << YAML::Key << "integral" << YAML::Value << s.se3.integral;
  e << YAML::Key << "integral_limit_n" << YAML::Value << s.se3.integral_limit_n;
  e << YAML::Key << "rate_hz" << YAML::Value << s.se3.rate_hz;
  e << YAML::EndMap;
  }
  for (const ControllerEntry& entry : registered_controllers()) {  // registered controllers' own sections
    if (entry.generic.empty() || entry.name != s.controller) continue;
    e << YAML::Key << entry.name << YAML::Value << YAML::BeginMap;
    for (const GenericParam& p : entry.generic) {
      const auto it = s.extra_params.find("controller." + entry.name + "." + p.key);
      e << YAML::Key << p.key << YAML::Value << (it != s.extra_params.end() ? it->second : p.default_value);
    }
    e << YAML::EndMap;
  }
  e << YAML::EndMap;

  e << YAML::Key << "disturbances" << YAML::Value << YAML::BeginSeq;
  for (const Disturbance& d : s.disturbances) {
    e << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "type" << YAML::Value << name(d.type);
    e << YAML::Key << "t_s" << YAML::Value << d.t_s;
    if (d.type != DisturbanceType::step) e << YAML::Key << "duration_s" << YAML::Value << d.duration_s;
    if (d.type == DisturbanceType::dryden) {
      e << YAML::Key << "airspeed_mps" << YAML::Value << d.airspeed_mps;
      e << YAML::Key << "altitude_m" << YAML::Value << d.altitude_m;
      e << YAML::Key << "wind_speed_20ft_mps" << YAML::Value << d.wind_speed_20ft_mps;
      e << YAML::Key << "seed" << YAML::Value << d.seed;
    } else {
      e << YAML::Key << "force_n" << YAML::Value;
      seq(e, d.force_n);
      e << YAML::Key << "moment_nm" << YAML::Value;
      seq(e, d.moment_nm);
    }
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;

  e << YAML::Key << "sensors" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "position_noise_m" << YAML::Value << s.sensors.position_noise_m;
  e << YAML::Key << "velocity_noise_mps" << YAML::Value << s.sensors.velocity_noise_mps;
  e << YAML::Key << "euler_noise_rad" << YAML::Value << s.sensors.euler_noise_rad;
  e << YAML::Key << "euler_rate_noise_radps" << YAML::Value << s.sensors.euler_rate_noise_radps;
  e << YAML::Key << "delay_s" << YAML::Value << s.sensors.delay_s;
  e << YAML::Key << "seed" << YAML::Value << s.sensors.seed;
  e << YAML::EndMap;

  e << YAML::Key << "simulation" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "dt_s" << YAML::Value << s.sim_dt_s;
  e << YAML::Key << "log_rate_hz" << YAML::Value << s.log_rate_hz;
  e << YAML::Key << "max_position_error_m" << YAML::Value << s.max_position_error_m;
  if (s.write_mat) e << YAML::Key << "mat" << YAML::Value << true;
  e << YAML::EndMap;
  if (!s.uncertainty.empty()) {
    const UncertaintySet& u = s.uncertainty;
    e << YAML::Key << "uncertainty" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
    for (std::size_t i = 0; i < u.names.size(); ++i)
      e << YAML::Key << u.names[i] << YAML::Value << YAML::Flow << YAML::BeginSeq << u.ranges[i].first << u.ranges[i].second
        << YAML::EndSeq;
    e << YAML::EndMap;
    e << YAML::Key << "sampling" << YAML::Value
      << (u.sampling == Sampling::vertices ? "vertices" : u.sampling == Sampling::lhs ? "lhs" : "monte_carlo");
    e << YAML::Key << "samples" << YAML::Value << u.samples;
    e << YAML::Key << "seed" << YAML::Value << u.seed;
    e << YAML::EndMap;
  }
  const bool unfiltered = s.metrics_attitude_reference == AttitudeReference::unfiltered;
  const Scenario defaults;
  const bool settle = s.settle_window_fraction != defaults.settle_window_fraction ||
                      s.settle_tolerance_m != defaults.settle_tolerance_m ||
                      s.settle_after_disturbance_s != defaults.settle_after_disturbance_s;  // written when not the default
  if (s.metrics_window_end_s > 0 || unfiltered || settle) {
    e << YAML::Key << "metrics" << YAML::Value << YAML::BeginMap;
    if (s.metrics_window_end_s > 0)
      e << YAML::Key << "window_s" << YAML::Value << YAML::Flow << YAML::BeginSeq << s.metrics_window_start_s
        << s.metrics_window_end_s << YAML::EndSeq;
    if (unfiltered) e << YAML::Key << "attitude_reference" << YAML::Value << "unfiltered";
    if (settle) {
      e << YAML::Key << "settle_window_fraction" << YAML::Value << s.settle_window_fraction;
      e << YAML::Key << "settle_tolerance_m" << YAML::Value << s.settle_tolerance_m;
      e << YAML::Key << "settle_after_disturbance_s" << YAML::Value << s.settle_after_disturbance_s;
    }
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace quadtrack
