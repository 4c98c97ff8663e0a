#include "sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "control/cascade.hpp"
#include "sim/interrupt.hpp"
#include "sim/sampler.hpp"
#include "math/rotations.hpp"
#include "model/wind.hpp"


namespace quadtrack {

std::string to_string(ExitCode c) {
  switch (c) {
    case ExitCode::ok: return "ok";
    case ExitCode::diverged: return "diverged";
    case ExitCode::invalid_config: return "invalid_config";
    case ExitCode::controller_failed: return "controller_failed";
  }
  return "?";
}

namespace {
constexpr ExitCode kExitCodes[] = {ExitCode::ok, ExitCode::diverged, ExitCode::invalid_config, ExitCode::controller_failed};
}

std::optional<ExitCode> exit_code_from_string(std::string_view word) {
  for (ExitCode c : kExitCodes)
    if (to_string(c) == word) return c;
  return std::nullopt;
}

std::string exit_code_words() {
  std::string s;
  for (ExitCode c : kExitCodes) s += (s.empty() ? "" : ", ") + to_string(c);
  return s;
}

SensorStage::SensorStage(const SensorModel& model, double dt_s, const VehicleState& initial_observed)
    : model_(model),
      delay_steps_(std::lround(model.delay_s / dt_s)),
      initial_(initial_observed),
      delay_line_(static_cast<std::size_t>(delay_steps_) + 1),
      noise_(model.seed) {}

VehicleState SensorStage::measure(long k, const VehicleState& s) {
  const auto slots = delay_steps_ + 1;
  delay_line_[static_cast<std::size_t>(k % slots)] = s;
  VehicleState meas = k >= delay_steps_ ? delay_line_[static_cast<std::size_t>((k - delay_steps_) % slots)] : initial_;
  if (model_.ideal()) return meas;
  auto noisy = [&](double std_dev) { return std_dev > 0 ? std_dev * gauss_(noise_) : 0.0; };
  for (int i = 0; i < 3; ++i) {
    meas.position_m[i] += noisy(model_.position_noise_m);
    meas.velocity_mps[i] += noisy(model_.velocity_noise_mps);
    meas.euler_rad[i] += noisy(model_.euler_noise_rad);
    meas.euler_rate_radps[i] += noisy(model_.euler_rate_noise_radps);
  }
  return meas;
}

RejectionBudget::RejectionBudget(long planned_updates, double share)
    : planned_(planned_updates),
      allowed_(std::max(1L, static_cast<long>(std::floor(share * static_cast<double>(planned_updates))))),
      share_(share) {}

bool RejectionBudget::count(bool rejected) {
  ++updates_;
  rejected_ += rejected;
  return rejected_ > allowed_;
}

std::string RejectionBudget::reason() const {
  std::ostringstream os;
  os << "the controller rejected " << rejected_ << " of its " << updates_ << " updates (more than " << allowed_
     << ": " << 100.0 * share_ << " % of the run's " << planned_ << ", and at least one): an estimate or setpoint "
     << "it cannot serve, or a non-finite result";
  return os.str();
}

SimResult simulate(const QuadrotorPlant& plant, Controller& controller, const Reference& reference,
                   const std::vector<Disturbance>& disturbances, const VehicleState& initial,
                   const SimConfig& config, const std::vector<StepSink*>& sinks) {
  SimResult result;
  result.record_every = config.record_every;
  int control_every = 0;
  long steps = 0;
  try {
    if (!(config.dt_s > 0) || !(config.duration_s > 0) || !std::isfinite(config.duration_s))
      throw std::invalid_argument("simulation.dt_s and duration_s must be finite and > 0");
    control_every = whole_ratio(controller.period_s(), config.dt_s, "controller period");
    steps = std::lround(config.duration_s / config.dt_s);
  } catch (const std::invalid_argument& e) {
    result.status = {ExitCode::invalid_config, e.what(), 0.0};
    return result;
  }
  if (config.record_every > 0) result.record.reserve(static_cast<std::size_t>(steps / config.record_every) + 2);
  // Everything the loop needs is allocated here: the wind series, the sensors' delay line and noise.
  WindSeries wind(disturbances, config.dt_s, config.duration_s, config.steady_wind_mps);  // generated as the run goes
  PlantVector x = QuadrotorPlant::from_state(initial, Vector4d::Zero());
  // What the sensors report before their first delayed sample: the plant's own view of its initial state
  // (through the quaternion, so equal to the t = 0 row to the last bit).
  SensorStage sensors(config.sensors, config.dt_s, QuadrotorPlant::observe(x));
  controller.reset(initial, 0.0);
  controller.set_loop_timer(config.loop_timer);
  const int update_loop = static_cast<int>(config.loop_timer ? controller.loops().size() : 0);
  ControlOutput out;
  ActuatorCommand act;
  Setpoint setpoint;
  SetpointPreview preview;  // fixed capacity, filled only when the controller asks (its MPC steps)
  const bool rotors = plant.params().actuator.mode == ActuatorMode::rotors;
  RejectionBudget budget(steps / control_every + 1, config.max_rejected_share);  // controller_failed beyond it

  for (long k = 0; k <= steps; ++k) {
    const double t = k * config.dt_s;
    if ((k & 255) == 0) throw_if_interrupted();  // a Ctrl-C stops even a long run within milliseconds
    // A blown-up state ends the run at the previous row, the last finite one.
    if (!x.allFinite() || x.cwiseAbs().maxCoeff() > kBlowUpMagnitude) {
      result.status = {ExitCode::diverged, "non-finite state (a component beyond 1e150)", t};
      break;
    }
    EulerTrig trig;
    const VehicleState s = QuadrotorPlant::observe(x, trig);
    const Matrix3d w = euler_rate_to_body_rate(trig);
    const VehicleState meas = sensors.measure(k, s);
    const bool control_step = k % control_every == 0;
    if (control_step) {
      setpoint = setpoint_at(reference, t);
      const PreviewRequest wanted = controller.preview_wanted(t);
      if (wanted.count > 0) fill_preview(reference, t, wanted, preview);
      {
        const TimedLoop timed(config.loop_timer, update_loop);
        out = controller.update(meas, setpoint, wanted.count > 0 ? &preview : nullptr, t);
      }
      // Only the wrench-mode allocator uses W and W⁻¹ (its limits are on τ_η = Wᵀτ_B).
      act = plant.actuator().command_given_w(out.command, w, rotors ? w : body_rate_to_euler_rate(trig));
      controller.allocation_result(allocation_feedback(act));
      if (k == 0 && rotors) plant.set_rotor_thrust(x, act.rotor_thrust_cmd_n);  // motors spun up at t = 0
      const bool over = budget.count(out.input_rejected);
      result.controller_updates = budget.updates();
      result.rejected_updates = budget.rejected();
      if (over) {
        result.status = {ExitCode::controller_failed, budget.reason(), t};
        break;
      }
    }
    // A controller whose output is not finite (NaN from an overflow inside it) ends the run here, before
    // the row is recorded: nothing non-finite reaches the log or the metrics.
    if (!out.command.allFinite() || !out.position_ref.allFinite() || !out.euler_ref.allFinite() ||
        (out.has_unfiltered_ref && !out.euler_ref_unfiltered.allFinite()) || !out.generalized.allFinite()) {
      result.status = {ExitCode::diverged, "non-finite controller output (command or setpoint)", t};
      break;
    }
    Sample row;
    row.t = t;
    row.state = s;
    row.position_ref = out.position_ref;
    row.euler_ref = out.euler_ref;
    row.euler_ref_unfiltered = out.has_unfiltered_ref ? out.euler_ref_unfiltered : out.euler_ref;
    row.command = out.generalized;
    row.command_body_nm = out.command.torque_nm;
    const Vector4d body = plant.applied_body_wrench(x, act);
    row.applied[0] = body[0];
    row.applied.tail<3>() = w.transpose() * body.tail<3>();
    row.applied_body_nm = body.tail<3>();
    row.disturbance = disturbance_at(disturbances, t);
    row.rotor_thrust_n = rotors ? plant.acting_rotor_thrust(x, act) : Vector4d::Zero();
    row.saturated = act.saturated;
    row.tilt_clamped = out.tilt_clamped;
    row.input_rejected = out.input_rejected;
    result.saturated_steps += act.saturated;
    result.tilt_clamped_steps += out.tilt_clamped;
    if (config.record_every > 0 && k % config.record_every == 0) result.record.push_back(row);
    for (StepSink* sink : sinks) sink->on_step(k, row);
    result.last = row;
    result.steps = k + 1;
    for (StepSink* sink : sinks)
      if (const char* why = sink->stop_reason()) {
        result.status = {ExitCode::diverged, why, t};
        break;
      }
    if (result.status.code == ExitCode::diverged) break;

    // Divergence checks, in order of severity.
    std::string reason;
    if (out.law_failure) {
      reason = out.law_failure;  // the controller's own limit (the plant has none: it integrates a quaternion)
    } else if ((s.position_m - (control_step ? setpoint.position_m : reference.sample(t).position[0])).norm() >
               config.max_position_error_m) {
      std::ostringstream os;
      os << "position error exceeded " << config.max_position_error_m << " m";
      reason = os.str();
    }
    if (!reason.empty()) {
      result.status = {ExitCode::diverged, reason, t};
      break;
    }
    if (k == steps) {
      result.status = {ExitCode::ok, "", steps * config.dt_s};
      break;
    }
    auto f = [&](double tau, const PlantVector& xs) {
      return plant.derivative(xs, act, disturbance_at(disturbances, tau), wind.at(tau));
    };
    x = rk4_step(f, t, x, config.dt_s);
    QuadrotorPlant::normalize(x);
  }
  controller.set_loop_timer(nullptr);
  if (result.steps > 0) {
    const long last_step = result.steps - 1;
    if (config.record_every > 0 && last_step % config.record_every != 0) result.record.push_back(result.last);
    for (StepSink* sink : sinks) sink->on_finish(last_step, result.last);
  }
  return result;
}

}  // namespace quadtrack
