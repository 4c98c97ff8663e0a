#pragma once
// A scenario: everything one run needs, in SI units, as loaded from YAML (io/scenario_loader.hpp) and
// written back resolved (io/scenario_writer.hpp). The schema is documented in docs/scenario.md.
#include <algorithm>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "control/baseline.hpp"
#include "control/cascade_pid.hpp"
#include "control/geometric_se3.hpp"
#include "control/underactuated_hinf.hpp"
#include "control/xy_mpc.hpp"
#include "metrics/metrics.hpp"
#include "model/actuator.hpp"
#include "model/disturbance.hpp"
#include "model/vehicle.hpp"
#include "sim/simulator.hpp"
#include "trajectory/reference.hpp"

namespace quadtrack {


/// Parameters a campaign can vary; each is a factor on the scenario's own value.
inline constexpr std::array<const char*, 7> kUncertainParameters{
    "mass", "Ixx", "Iyy", "Izz", "cross_inertia", "motor_time_constant", "drag_to_thrust"};

enum class Sampling { vertices, lhs, monte_carlo };
std::string to_string(Sampling s);

struct UncertaintySet {
  std::vector<std::string> names;               ///< subset of kUncertainParameters, in file order
  std::vector<std::pair<double, double>> ranges;  ///< [lo, hi] factors
  Sampling sampling = Sampling::lhs;
  int samples = 100;  ///< ignored for vertices
  unsigned long seed = 1;
  bool empty() const { return names.empty(); }
};

struct PlantSpec {
  double mass_scale = 1.0;     ///< plant mass = mass_scale · vehicle.mass_kg
  Vector3d inertia_scale = Vector3d::Ones();  ///< plant diag(J) = inertia_scale ∘ vehicle.inertia_kgm2
  Vector3d cross_inertia_kgm2 = Vector3d::Zero();  ///< [xy xz yz] off-diagonal entries of J_p
  Vector3d linear_drag_nspm = Vector3d::Zero();    ///< D in F = D ⊙ (wind − ξ̇)
  ActuatorParams actuator;
};

/// controller.defaults (Scenario::controller_defaults).
enum class ControllerDefaults { automatic, paper, design };

struct Scenario {
  std::string name = "unnamed";
  std::string description;
  double duration_s = 40.0;
  VehicleParams vehicle;
  PlantSpec plant;
  /// vehicle.inertia_check: the plant's (and the nominal) inertia must be a rigid body's (true), or only
  /// positive definite (false: the paper's Table 1 default, which is not a rigid body's; docs/RESULTS.md).
  bool rigid_body_inertia = false;
  VehicleState initial_state;
  /// initial_state.body_rate_radps [rad/s], when the file gives the body rates [p, q, r] instead of the
  /// Euler rates: kept in the form given, so scenario.yaml writes it back and a reload at another
  /// attitude converts it there. The loader sets initial_state.euler_rate_radps from it (η̇ = W(η)⁻¹ ω).
  bool initial_body_rate_given = false;
  Vector3d initial_body_rate_radps = Vector3d::Zero();
  ReferenceParams reference;
  std::string controller = "underactuated_hinf";  ///< controller.type: a name in the registry (experiments/controllers.hpp)
  /// controller.defaults: what the H∞ structures' weights (and the paper cascade's attitude_update) are when
  /// the file gives none. `automatic` (the word `auto`): the paper's for the paper's vehicle (Table 1's mass
  /// and inertia), `quadtrack design`'s rule for any other; `paper`, `design`: that one on any vehicle.
  ControllerDefaults controller_defaults = ControllerDefaults::automatic;
  /// Set by the loader when the rule chose the design: the weights in `inner.channels` came from it, not
  /// from the file (`design` then starts from the paper's weights again).
  bool inner_weights_from_rule = false;
  /// The outer loop's keys the rule recommends for a vehicle that is not the paper's (experiments/design.hpp,
  /// apply_controller_defaults), one flag each.
  struct OuterKeys {
    bool attitude_update = false;   ///< controller.outer.attitude_update
    bool reference_thrust = false;  ///< controller.outer.reference_thrust
    bool drag_feedforward = false;  ///< controller.outer.drag_feedforward
    bool any() const { return attitude_update || reference_thrust || drag_feedforward; }
  };
  /// Set by the loader: which of them the rule chose (not the file; scenario.yaml does not write them).
  OuterKeys outer_from_rule;
  /// Set by the loader when the file (after --set) gives the key: neither the rule nor `design --write`
  /// replaces it.
  OuterKeys outer_given;
  /// Set by the loader when the file (after --set) gives any H∞ weight key: the rule then sets no weight.
  bool inner_weights_given = false;
  /// Parameters of registered controllers outside the built-in sections: "controller.<name>.<key>" → value.
  std::map<std::string, double> extra_params;
  InnerParams inner;
  OuterParams outer;
  ZWeights outer_z;  ///< baseline only: controller.outer.Q_z_diag, R_z, thrust_min_n, thrust_max_n
  CascadePidParams cascade;  ///< controller.cascade_pid
  GeometricSe3Params se3;    ///< controller.geometric_se3
  std::vector<Disturbance> disturbances;
  /// wind.steady_mps: a steady wind [m/s], inertial frame, under any Dryden gusts (the total wind is the
  /// sum); it acts only through drag (vehicle.aero, plant.linear_drag_nspm), so the loader refuses it
  /// where there is none.
  Vector3d steady_wind_mps = Vector3d::Zero();
  SensorModel sensors;
  double sim_dt_s = 0.001;
  double log_rate_hz = 100.0;
  double max_position_error_m = 10.0;
  bool write_mat = false;  ///< simulation.mat: `quadtrack run` also writes trajectory.mat
  UncertaintySet uncertainty;  ///< optional campaign definition (quadtrack sweep, compare)
  double metrics_window_start_s = 0.0;
  double metrics_window_end_s = -1.0;  ///< < 0: the end of the run
  AttitudeReference metrics_attitude_reference = AttitudeReference::filtered;  ///< metrics.attitude_reference
  double settle_window_fraction = 0.25;  ///< metrics.settle_window_fraction: the final window's share of the run
  double settle_tolerance_m = 0.1;       ///< metrics.settle_tolerance_m: the largest error there of a settled run
  /// metrics.settle_after_disturbance_s: the final window starts no earlier than this long after the last
  /// disturbance begins (a recovery still under way is not a limit cycle); 0: the fraction alone.
  double settle_after_disturbance_s = 5.0;

  std::string source_file;  ///< where it was loaded from (for messages), not part of the schema
  /// False for a scenario loaded without a reference (reference_optional): only a controller whose every
  /// update brings its setpoint may use it; a run, a sweep or an Env refuse it.
  bool reference_given = true;

  PlantParams plant_params() const {
    PlantParams p = PlantParams::from_nominal(vehicle, plant.mass_scale, plant.inertia_scale, plant.cross_inertia_kgm2,
                                              plant.actuator);
    p.linear_drag_nspm = plant.linear_drag_nspm;
    // A rigid body's triangle inequality; for a source's inertia that is not one (inertia_check:
    // positive_definite), no worse than that source's own ratio, with 1 % for the cross terms.
    const Vector3d& J = vehicle.inertia_kgm2;
    double ratio = 0.0;
    for (int i = 0; i < 3; ++i) ratio = std::max(ratio, J[i] / (J[(i + 1) % 3] + J[(i + 2) % 3]));
    p.max_principal_ratio = rigid_body_inertia ? 1.0 : 1.01 * std::max(1.0, ratio);
    return p;
  }
  SimConfig sim_config() const {
    SimConfig c{sim_dt_s, duration_s, max_position_error_m, sensors};
    c.steady_wind_mps = steady_wind_mps;
    return c;
  }
};

/// The baseline's z block with unset thrust bounds filled in from the actuator's collective range
/// (wrench: thrust_min_n..thrust_max_n; rotors: 4·rotor_thrust_min_n..4·rotor_thrust_max_n).
inline ZWeights resolved_z_block(const Scenario& s) {
  ZWeights z = s.outer_z;
  const ActuatorParams& a = s.plant.actuator;
  const bool rotors = a.mode == ActuatorMode::rotors;
  if (!z.thrust_min_n) z.thrust_min_n = rotors ? 4.0 * a.rotor_thrust_min_n : a.thrust_min_n;
  if (!z.thrust_max_n) z.thrust_max_n = rotors ? 4.0 * a.rotor_thrust_max_n : a.thrust_max_n;
  return z;
}

}  // namespace quadtrack
