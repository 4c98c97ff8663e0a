#pragma once
// Fixed-step closed-loop simulation, the pipeline of docs/ARCHITECTURE.md:
//   Reference ──sampler──▶ Setpoint (+ preview) ─┐
//   Plant ──sensors──▶ estimate ─────────────────┴─▶ Controller ──▶ BodyCommand ──▶ allocator ──▶ Plant
// The plant gives derivatives; this loop integrates them with classical RK4 at `dt_s`, calls the
// controller every `controller.period_s()` (a whole number of steps) with the sensors' estimate and the
// sampled setpoint, hands its body command to the plant's allocator (the only stage besides the plant
// that sees the true state), holds it in between (zero-order hold) and evaluates the disturbance at each
// RK4 stage time. Every step's row goes to the sinks (the streaming metrics, a log writer) as it is
// made, and every `record_every`-th row (and the last) into SimResult::record, reserved before the loop,
// so the loop does not allocate and memory does not grow with the run unless a caller asks for a record.
// It never throws once started: divergence ends the run with a status, at the last finite state (a row
// that is not finite is never emitted).
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "control/controller.hpp"
#include "model/disturbance.hpp"
#include "model/plant.hpp"
#include "trajectory/reference.hpp"

namespace quadtrack {

/// What the controllers see: the true state delayed by `delay_s` (a whole number of steps) plus seeded
/// Gaussian noise of the given standard deviations on each component.
struct SensorModel {
  double position_noise_m = 0.0, velocity_noise_mps = 0.0, euler_noise_rad = 0.0, euler_rate_noise_radps = 0.0;
  double delay_s = 0.0;
  unsigned long seed = 1;
  bool ideal() const {
    return position_noise_m == 0 && velocity_noise_mps == 0 && euler_noise_rad == 0 && euler_rate_noise_radps == 0 &&
           delay_s == 0;
  }
};

/// The sensor stage: each step's observed state goes in; what the controllers see comes out (the state
/// of `delay_s` ago, the initial one before that, plus noise). Call `measure` once per integration step,
/// in order: the noise stream and the delay line advance with it. Allocates only when constructed.
class SensorStage {
 public:
  SensorStage(const SensorModel& model, double dt_s, const VehicleState& initial_observed);
  VehicleState measure(long step, const VehicleState& observed);

 private:
  SensorModel model_;
  long delay_steps_;
  VehicleState initial_;
  std::vector<VehicleState> delay_line_;
  std::mt19937_64 noise_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
};

struct SimConfig {
  double dt_s = 0.001;                 ///< integration step [s]
  double duration_s = 40.0;            ///< [s]
  double max_position_error_m = 10.0;  ///< ‖ξ − ξ_d‖ beyond this ends the run as diverged
  SensorModel sensors;
  long record_every = 1;  ///< keep every n-th step (and the last) in SimResult::record; 0 keeps none
  /// `--timing`: attached to the controller's loops for the run, and given each whole update as loop
  /// index controller.loops().size(). Null (the default): nothing is timed.
  LoopTimer* loop_timer = nullptr;
  /// The share of the run's planned controller updates that the controller may reject (an estimate or
  /// setpoint it cannot serve, e.g. free fall, or a non-finite result: it holds its last command), but
  /// never fewer than one update, so that one bad setpoint in a short run is held, not fatal. One more
  /// rejection ends the run `controller_failed`: a controller that rejects from its first update on (a
  /// design whose arithmetic overflows) ends there instead of hovering on its held command with the
  /// reference logged as zeros, and a run is never `ok` unless its controller served all but that many.
  double max_rejected_share = 0.01;
  /// A steady wind [m/s], inertial frame, added to the Dryden gusts (WindSeries): the total wind the
  /// plant's drag sees through the airspeed ξ̇ − wind (scenario key wind.steady_mps).
  Vector3d steady_wind_mps = Vector3d::Zero();
};

/// SimConfig::max_rejected_share as one rule for every loop that calls a controller (simulate, and the
/// Python module's Env, whose controller_action() flies the same updates): the updates counted, those
/// rejected, and whether the rejections now exceed the budget, max(1, ⌊share × planned⌋).
class RejectionBudget {
 public:
  RejectionBudget(long planned_updates, double share);
  /// Counts one update; true when, with it, the rejections exceed the budget (the run ends there).
  bool count(bool rejected);
  long updates() const { return updates_; }
  long rejected() const { return rejected_; }
  /// Why the run ended, for ExitStatus::reason.
  std::string reason() const;

 private:
  long planned_, allowed_;
  double share_;
  long updates_ = 0, rejected_ = 0;
};

/// What the allocator did with a command, as the controller's anti-windup reads it.
inline AllocationFeedback allocation_feedback(const ActuatorCommand& act) {
  AllocationFeedback fb;
  fb.thrust_limited = act.thrust_limited;
  fb.roll_pitch_limited = act.roll_pitch_limited;
  fb.yaw_limited = act.yaw_limited;
  fb.achieved = {act.thrust_n, act.torque_body_nm};
  return fb;
}

/// A state component beyond this magnitude counts as blown up: the run ends `diverged` before the row
/// is emitted, so squared errors (≤ 1e300) and their integrals stay finite in every metric.
inline constexpr double kBlowUpMagnitude = 1e150;

enum class ExitCode { ok, diverged, invalid_config, controller_failed };
std::string to_string(ExitCode c);
/// The status a word names (to_string's inverse); nullopt for any other word.
std::optional<ExitCode> exit_code_from_string(std::string_view word);
/// The words exit_code_from_string accepts, for messages: "ok, diverged, invalid_config, controller_failed".
std::string exit_code_words();

struct ExitStatus {
  ExitCode code = ExitCode::ok;
  std::string reason;   ///< empty when ok
  double time_s = 0.0;  ///< when the run ended
};

/// One full-rate record row. Forces in N, torques in N·m (generalised τ_η), angles in rad.
struct Sample {
  double t = 0.0;
  VehicleState state;
  Vector3d position_ref = Vector3d::Zero();
  Vector3d euler_ref = Vector3d::Zero();
  Vector3d euler_ref_unfiltered = Vector3d::Zero();  ///< ControlOutput::euler_ref_unfiltered (metrics only; not logged)
  GeneralizedForce command = GeneralizedForce::Zero();  ///< controller output as [U1 τ_η] (its own W(η̂))
  GeneralizedForce applied = GeneralizedForce::Zero();  ///< after the actuator stage, as τ_η (true W(η))
  Vector3d command_body_nm = Vector3d::Zero();          ///< the controller's body torque request τ_B
  Vector3d applied_body_nm = Vector3d::Zero();          ///< the body torque the plant received
  Vector6d disturbance = Vector6d::Zero();              ///< [F inertial; M body] acting at t
  Vector4d rotor_thrust_n = Vector4d::Zero();           ///< rotors mode: actual rotor thrusts
  bool saturated = false;
  bool tilt_clamped = false;
  bool input_rejected = false;
};

/// Receives every row of a run, in order, at the full rate (step k at t = k·dt), as it is made.
class StepSink {
 public:
  virtual ~StepSink() = default;
  virtual void on_step(long step, const Sample& row) = 0;
  /// Why the run must end now (nullptr: it may go on), asked after every step; the run then ends
  /// `diverged` with this reason. The metrics use it when an integral would overflow.
  virtual const char* stop_reason() const { return nullptr; }
  /// After the last row (the run ended ok or diverged); `last` is that row. Not called if no row was made.
  virtual void on_finish(long /*last_step*/, const Sample& /*last*/) {}
};

/// A sink of the rows trajectory.csv holds: every `every`-th step and the last (the log rate's
/// decimation, in one place for every log writer). Subclasses receive them through `keep`.
class LogRateSink : public StepSink {
 public:
  explicit LogRateSink(long every) : every_(every < 1 ? 1 : every) {}
  void on_step(long step, const Sample& row) final {
    if (step % every_ != 0) return;
    keep(row);
    last_kept_ = step;
  }
  void on_finish(long last_step, const Sample& last) final {
    if (last_step != last_kept_) keep(last);
    last_kept_ = last_step;
  }

 protected:
  virtual void keep(const Sample& row) = 0;

 private:
  long every_;
  long last_kept_ = -1;
};

struct SimResult {
  std::vector<Sample> record;  ///< every SimConfig::record_every-th row and the last (empty for 0)
  long record_every = 1;       ///< the stride `record` was kept at
  ExitStatus status;
  long steps = 0;              ///< rows emitted (t = 0 .. last finite state)
  Sample last;                 ///< the last row emitted
  long saturated_steps = 0;
  long tilt_clamped_steps = 0;
  long controller_updates = 0;  ///< updates the controller was called for
  long rejected_updates = 0;    ///< of them, those whose result it rejected (ControlOutput::input_rejected)
  double duration_s() const { return steps > 0 ? last.t : 0.0; }
};

/// Runs the closed loop from `initial`. The controller is reset at t = 0. Each row goes to every sink.
SimResult simulate(const QuadrotorPlant& plant, Controller& controller, const Reference& reference,
                   const std::vector<Disturbance>& disturbances, const VehicleState& initial,
                   const SimConfig& config, const std::vector<StepSink*>& sinks = {});

/// One classical RK4 step of ẋ = f(t, x).
template <class Vec, class F>
Vec rk4_step(const F& f, double t, const Vec& x, double h) {
  const Vec k1 = f(t, x);
  const Vec k2 = f(t + 0.5 * h, Vec(x + 0.5 * h * k1));
  const Vec k3 = f(t + 0.5 * h, Vec(x + 0.5 * h * k2));
  const Vec k4 = f(t + h, Vec(x + h * k3));
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace quadtrack
