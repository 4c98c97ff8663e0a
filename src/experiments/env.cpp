#include "experiments/env.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "control/cascade.hpp"
#include "experiments/runner.hpp"
#include "math/number_text.hpp"
#include "math/rotations.hpp"
#include "sim/sampler.hpp"

namespace quadtrack {

EnvCore::EnvCore(const Scenario& s, bool speeds, bool clip_actions)
    : s_(s), config_(s_.sim_config()), plant_(s_.plant_params()),
      reference_(s_.reference_given ? make_reference(s_.reference) : nullptr),
      controller_(make_controller(s_)), wind_(s_.disturbances, config_.dt_s, config_.duration_s, config_.steady_wind_mps),
      control_every_(whole_ratio(controller_->period_s(), config_.dt_s, "controller period")),
      steps_(std::lround(config_.duration_s / config_.dt_s)),
      rotors_(s_.plant.actuator.mode == ActuatorMode::rotors), speeds_(speeds), clip_(clip_actions) {
  if (speeds_ && !s_.plant.actuator.speed_model())
    throw std::invalid_argument("speeds: rotor speed actions need the speed model (plant.actuator.thrust_coefficient_n_s2); "
                                "this plant takes rotor thrusts");
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i) {
    const Rotor& r = plant_.actuator().rotors()[i];
    action_lo_[i] = !rotors_ ? -inf : speeds_ ? s_.plant.actuator.rotor_speed_min_radps : r.thrust_min_n;
    action_hi_[i] = !rotors_ ? inf : speeds_ ? s_.plant.actuator.rotor_speed_max_radps : r.thrust_max_n;
  }
  reset(std::nullopt);
}

void EnvCore::reset(std::optional<unsigned long> sensor_seed) {
  if (sensor_seed) config_.sensors.seed = *sensor_seed;
  x_ = QuadrotorPlant::from_state(s_.initial_state, Vector4d::Zero());
  sensors_.emplace(config_.sensors, config_.dt_s, QuadrotorPlant::observe(x_));
  controller_->reset(s_.initial_state, 0.0);
  k_ = 0;
  ended_ = false;
  saturated_ = false;
  reason_.clear();
  law_failure_ = nullptr;
  // The rule that ends a run controller_failed (simulate's), over the updates controller_action() makes.
  budget_.emplace(steps_ / control_every_ + 1, config_.max_rejected_share);
  controller_failed_.clear();
  action_step_ = -1;
  observe_and_measure();
}

void EnvCore::observation(double* out) const {
  for (int i = 0; i < 3; ++i) {
    out[i] = state_.position_m[i];
    out[3 + i] = state_.euler_rad[i];
    out[6 + i] = state_.velocity_mps[i];
    out[9 + i] = state_.euler_rate_radps[i];
  }
  if (rotors_) {
    const Vector4d f = plant_.rotor_thrust(x_);
    for (int i = 0; i < 4; ++i) out[12 + i] = f[i];
  }
}

const std::array<double, 4>& EnvCore::controller_action() {
  if (ended_) throw std::invalid_argument("the episode has ended; call reset()");
  if (!reference_)
    throw std::invalid_argument("controller_action: the scenario has no reference, so its controller "
                                "has no setpoint to track; give the scenario a reference, or drive the plant with your own actions");
  if (action_step_ != k_) {
    const double t = time_s();
    const Setpoint sp = setpoint_at(*reference_, t);
    const PreviewRequest wanted = controller_->preview_wanted(t);
    if (wanted.count > 0) fill_preview(*reference_, t, wanted, preview_);
    const ControlOutput out = controller_->update(meas_, sp, wanted.count > 0 ? &preview_ : nullptr, t);
    const ActuatorCommand act = plant_.actuator().command_given_w(out.command, w_, rotors_ ? w_ : w_inverse_);
    controller_->allocation_result(allocation_feedback(act));
    law_failure_ = out.law_failure;
    if (budget_->count(out.input_rejected) && controller_failed_.empty()) controller_failed_ = budget_->reason();
    if (speeds_) {
      // The allocated thrust is within the rotor's range; its speed may round a hair outside the speed
      // range, which step() would refuse: clamped back (a change of an ulp).
      for (int i = 0; i < 4; ++i)
        action_[i] = std::clamp(std::sqrt(act.rotor_thrust_cmd_n[i] / plant_.actuator().rotors()[i].thrust_coefficient),
                                action_lo_[i], action_hi_[i]);
    } else if (rotors_) {
      for (int i = 0; i < 4; ++i) action_[i] = act.rotor_thrust_cmd_n[i];
    } else {
      action_ = {out.command.thrust_n, out.command.torque_nm[0], out.command.torque_nm[1], out.command.torque_nm[2]};
    }
    action_step_ = k_;
  }
  return action_;
}

std::optional<ActionProblem> EnvCore::action_problem(const std::array<double, 4>& action) const {
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(action[i])) {
      std::ostringstream os;
      os << "is " << action[i] << ", not a finite number";
      return ActionProblem{i, os.str()};
    }
    if (!clip_ && (action[i] < action_lo_[i] || action[i] > action_hi_[i])) {
      // Each number exactly (math/number_text.hpp): an action an ulp past the limit must not print as it.
      std::ostringstream os;
      const char* unit = speeds_ ? " rad/s" : " N";
      os << "is " << exact_number(action[i]) << unit << ", outside rotor " << i + 1 << "'s " << (speeds_ ? "speed" : "thrust")
         << " range [" << exact_number(action_lo_[i]) << ", " << exact_number(action_hi_[i]) << "]" << unit
         << (speeds_ && action[i] < 0 ? " (a speed is >= 0: the spin direction is the rotor table's)" : "")
         << "; pass clip_actions=True to clip it to the range (as RotorPy clips its rotor speeds)";
      return ActionProblem{i, os.str()};
    }
  }
  return std::nullopt;
}

ActuatorCommand EnvCore::command_of(const std::array<double, 4>& action) const {
  if (!rotors_) {
    for (double a : action)
      if (!std::isfinite(a)) throw std::invalid_argument("action: every entry of [U1, tau_x, tau_y, tau_z] must be finite");
    return plant_.actuator().command_given_w(BodyCommand{action[0], Vector3d(action[1], action[2], action[3])}, w_,
                                             w_inverse_);
  }
  // Rotor commands in the rotor table's order: thrusts [N], or with `speeds` rotor speeds [rad/s] (the speed
  // model: f = k_F,i ω²), within the rotor's range (step() refused any outside it) or, with clip_actions,
  // clipped to it (flagged saturated). The thrust is clamped to its range as well: a speed at the edge of
  // its range can square to a thrust an ulp outside the thrust range (not flagged).
  ActuatorCommand c;
  for (int i = 0; i < 4; ++i) {
    const Rotor& r = plant_.actuator().rotors()[i];
    const double a = std::clamp(action[i], action_lo_[i], action_hi_[i]);
    c.saturated = c.saturated || a != action[i];
    const double f = speeds_ ? r.thrust_coefficient * a * a : a;
    c.rotor_thrust_cmd_n[i] = std::clamp(f, r.thrust_min_n, r.thrust_max_n);
  }
  const Vector4d w = plant_.actuator().wrench_from_rotors(c.rotor_thrust_cmd_n);
  c.thrust_n = w[0];
  c.torque_body_nm = w.tail<3>();
  return c;
}

EnvStepResult EnvCore::step(const std::array<double, 4>& action) {
  if (ended_) throw std::invalid_argument("the episode has ended; call reset()");
  if (law_failure_ && action_step_ == k_) return end(true, law_failure_);
  if (!controller_failed_.empty() && action_step_ == k_) return end(true, controller_failed_);
  if (const auto problem = action_problem(action)) {
    std::ostringstream os;
    os << "action[" << problem->entry << "] " << problem->what;
    throw std::invalid_argument(os.str());
  }
  const ActuatorCommand act = command_of(action);
  if (k_ == 0 && rotors_) plant_.set_rotor_thrust(x_, act.rotor_thrust_cmd_n);  // motors spun up at t = 0
  saturated_ = act.saturated;
  for (int j = 0; j < control_every_; ++j) {
    const double t = time_s();
    auto f = [&](double tau, const PlantVector& xs) {
      return plant_.derivative(xs, act, disturbance_at(s_.disturbances, tau), wind_.at(tau));
    };
    x_ = rk4_step(f, t, x_, config_.dt_s);
    QuadrotorPlant::normalize(x_);
    ++k_;
    if (!x_.allFinite() || x_.cwiseAbs().maxCoeff() > kBlowUpMagnitude)
      return end(true, "non-finite state (a component beyond 1e150)");
    observe_and_measure();
    // Without a reference there is no distance to keep: only the blow-up check above ends an episode early.
    if (reference_ && (state_.position_m - reference_->sample(time_s()).position[0]).norm() > config_.max_position_error_m) {
      std::ostringstream os;
      os << "position error exceeded " << config_.max_position_error_m << " m";
      return end(true, os.str());
    }
    if (k_ == steps_) return end(false, "");
  }
  return {};
}

double EnvCore::position_reward() const {
  if (!reference_) return std::numeric_limits<double>::quiet_NaN();
  const std::array<double, 4> ref = reference_now();
  const double ex = state_.position_m[0] - ref[0], ey = state_.position_m[1] - ref[1], ez = state_.position_m[2] - ref[2];
  return -(ex * ex + ey * ey + ez * ez) * period_s();
}

std::array<double, 4> EnvCore::reference_now() const {
  if (!reference_) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan, nan};
  }
  const ReferenceSample r = reference_->sample(time_s());
  return {r.position[0][0], r.position[0][1], r.position[0][2], r.yaw[0]};
}

std::array<double, 6> EnvCore::disturbance_now() const {
  const Vector6d d = disturbance_at(s_.disturbances, time_s());
  return {d[0], d[1], d[2], d[3], d[4], d[5]};
}

void EnvCore::observe_and_measure() {
  EulerTrig trig;
  state_ = QuadrotorPlant::observe(x_, trig);
  w_ = euler_rate_to_body_rate(trig);
  w_inverse_ = body_rate_to_euler_rate(trig);
  meas_ = sensors_->measure(k_, state_);
}

EnvStepResult EnvCore::end(bool terminated, std::string reason) {
  ended_ = true;
  reason_ = std::move(reason);
  return {terminated, !terminated};
}

}  // namespace quadtrack
