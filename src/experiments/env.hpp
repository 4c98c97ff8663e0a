#pragma once
// A scenario's closed loop cut open at the actuator, for a learner or a batch of them: step() applies an
// action for one controller period (a whole number of integration steps, the action held), with the
// plant, disturbances, wind and sensors of quadtrack's own runs in the same order (sim/simulator.cpp),
// so stepping it with controller_action() reproduces a run. `quadtrack.Env` wraps one of these,
// `quadtrack.VectorEnv` a batch (experiments/env_batch.hpp). No Python, no files, no clock.
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "experiments/scenario.hpp"
#include "model/wind.hpp"
#include "sim/simulator.hpp"

namespace quadtrack {

/// How an episode went on after a step.
struct EnvStepResult {
  bool terminated = false;  ///< diverged, or the controller rejected past its budget
  bool truncated = false;   ///< the scenario's duration was reached
};

/// Why an action cannot be applied: which of its 4 entries, and what is wrong with it.
struct ActionProblem {
  int entry = 0;
  std::string what;  ///< e.g. "is nan, not a finite number"
};

class EnvCore {
 public:
  /// `s`: validated; with or without a reference (Scenario::reference_given). Without one the plant flies
  /// open loop: no setpoint, so no controller_action(), no distance-from-reference stop, and what needs a
  /// reference (reference_now(), position_reward()) is NaN, unavailable. `speeds`: actions are rotor speeds
  /// [rad/s] (needs the speed model; std::invalid_argument otherwise), else rotor thrusts [N] (rotors
  /// mode) or [U1, τ_B] [N, N·m] (wrench mode). In rotors mode an action outside its rotor's range
  /// (action_range()) is refused, or with `clip_actions` clipped to it (flagged saturated; RotorPy clips
  /// its rotor speed commands so). Starts reset, with the scenario's sensor seed.
  EnvCore(const Scenario& s, bool speeds, bool clip_actions = false);

  /// A new episode from the scenario's initial state; `sensor_seed` (if given) reseeds the sensor noise,
  /// and is kept for the episodes after.
  void reset(std::optional<unsigned long> sensor_seed);

  /// 12 (the state in trajectory.csv order), or 16 in rotors mode (then the 4 acting rotor thrusts [N]).
  int observation_size() const { return rotors_ ? 16 : 12; }
  /// Writes observation_size() numbers.
  void observation(double* out) const;

  /// What the scenario's controller does at this step: its update on the sensors' measurement, allocated
  /// (the allocation reported back to it). Wrench mode: [U1, τ_B] [N, N·m]; rotors mode: the 4 rotor
  /// thrust commands [N] (rotor speeds [rad/s] with `speeds`). Computed once per step (it advances the
  /// controller); asked again, the same. std::invalid_argument once the episode has ended.
  const std::array<double, 4>& controller_action();

  /// The first entry of `action` that step() would refuse (not finite; in rotors mode outside its rotor's
  /// range unless clipping), or nothing. Makes no allocation unless it finds one.
  std::optional<ActionProblem> action_problem(const std::array<double, 4>& action) const;

  /// Entry i's accepted interval in rotors mode: rotor i's thrust range [N], or its speed range [rad/s]
  /// (plant.actuator.rotor_speed_min_radps .. rotor_speed_max_radps). Wrench mode: (−∞, ∞), the action a
  /// request to the paper's clamping actuator (U1 and each τ_η clamped, as in a run).
  std::pair<double, double> action_range(int i) const { return {action_lo_[i], action_hi_[i]}; }
  bool clip_actions() const { return clip_; }
  bool has_reference() const { return reference_ != nullptr; }

  /// Applies `action` for one controller period. std::invalid_argument (nothing stepped) for an action
  /// action_problem() refuses, or once the episode has ended.
  EnvStepResult step(const std::array<double, 4>& action);

  /// -‖ξ − ξ_d(t)‖² · period: summed over an episode, minus the position ISE (rectangle rule). [m²·s]
  /// NaN (unavailable) without a reference.
  double position_reward() const;

  /// The plant's full state vector (position, velocity, quaternion, body rate, motor states).
  const PlantVector& plant_state() const { return x_; }
  const QuadrotorPlant& plant() const { return plant_; }
  const Scenario& scenario() const { return s_; }

  double time_s() const { return static_cast<double>(k_) * config_.dt_s; }
  double period_s() const { return control_every_ * config_.dt_s; }
  double duration_s() const { return static_cast<double>(steps_) * config_.dt_s; }
  bool rotors() const { return rotors_; }
  bool speeds() const { return speeds_; }
  bool saturated() const { return saturated_; }
  bool ended() const { return ended_; }
  /// Why the episode ended ("" while it runs, and when it reached its duration).
  const std::string& reason() const { return reason_; }
  /// The reference position and yaw at the current time [m, rad]; NaN (unavailable) without a reference.
  std::array<double, 4> reference_now() const;
  /// The disturbance [F inertial; M body] acting now [N, N·m].
  std::array<double, 6> disturbance_now() const;

 private:
  void observe_and_measure();
  EnvStepResult end(bool terminated, std::string reason);
  ActuatorCommand command_of(const std::array<double, 4>& action) const;

  Scenario s_;
  SimConfig config_;
  QuadrotorPlant plant_;
  std::shared_ptr<const Reference> reference_;
  std::unique_ptr<Controller> controller_;
  WindSeries wind_;
  int control_every_;
  long steps_;
  bool rotors_;
  bool speeds_;
  bool clip_;
  std::array<double, 4> action_lo_{}, action_hi_{};
  std::optional<SensorStage> sensors_;
  PlantVector x_;
  VehicleState state_, meas_;
  Matrix3d w_, w_inverse_;
  SetpointPreview preview_;
  long k_ = 0;
  bool ended_ = false, saturated_ = false;
  std::string reason_;
  const char* law_failure_ = nullptr;
  std::optional<RejectionBudget> budget_;
  std::string controller_failed_;  ///< the reason, once controller_action() has rejected past the budget
  long action_step_ = -1;
  std::array<double, 4> action_{};
};

}  // namespace quadtrack
