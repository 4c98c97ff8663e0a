#include "control/cascade.hpp"

#include <qt_core/outer.hpp>

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "control/yaw_tracking.hpp"

namespace quadtrack {

int whole_ratio(double outer, double inner, const char* what) {
  const double r = outer / inner;
  const double n = std::round(r);
  if (!(n >= 1.0) || std::abs(r - n) > 1e-9 * n) {
    std::ostringstream os;
    os << what << ": " << outer << " s is not a whole multiple of " << inner << " s";
    throw std::invalid_argument(os.str());
  }
  // A ratio no int holds (a rate of 1e-300 Hz) would make the cast undefined: refuse it by name.
  if (n > static_cast<double>(std::numeric_limits<int>::max())) {
    std::ostringstream os;
    os << what << ": " << outer << " s is " << r << " times " << inner << " s; expected at most "
       << std::numeric_limits<int>::max() << " times";
    throw std::invalid_argument(os.str());
  }
  return static_cast<int>(n);
}

UnderactuatedHinfCascade::UnderactuatedHinfCascade(const VehicleParams& nominal, const InnerParams& inner,
                                                   const OuterParams& outer, std::optional<RotorAuthority> authority)
    : nominal_(nominal), inner_period_s_(1.0 / inner.rate_hz), outer_dt_s_(outer.dt_s), mpc_schedule_(outer.dt_s),
      inner_(nominal, inner), outer_(nominal, outer),
      prefilter_(outer.prefilter_bandwidth_radps, 1.0 / inner.rate_hz), prefilter_on_(outer.prefilter),
      authority_(authority),
      inertia_(nominal.inertia_kgm2.asDiagonal()), attitude_update_(outer.attitude_update), reference_thrust_(outer.reference_thrust),
      max_tilt_rad_(outer.max_tilt_rad), direction_filter_(outer.prefilter_bandwidth_radps, 1.0 / inner.rate_hz) {
  if (authority_) {
    Vector4d limit = Vector4d::Constant(std::numeric_limits<double>::infinity());
    limit[3] = rotor_yaw_error_limit(inner_.design(), nominal_, *authority_);
    inner_.set_error_limit(limit);
  }
  const int ticks = whole_ratio(outer.dt_s, 1.0 / inner.rate_hz, "controller.outer.dt_s");
  if (outer.schedule == OuterSchedule::spread) {
    if (!qt_core::spread_ticks_ok(ticks, outer.horizon_N2)) {
      std::ostringstream os;
      os << "controller.outer.schedule = spread: the MPC's period holds " << ticks << " inner periods; spreading its step needs at least "
         << 2 * qt_core::kSpreadMinQpIterations + 4 + qt_core::spread_setup_units(outer.horizon_N2)
         << " (controller.outer.dt_s × controller.inner.rate_hz)";
      throw std::invalid_argument(os.str());
    }
    outer_.set_spread_ticks(ticks);
  }
}

PreviewRequest UnderactuatedHinfCascade::preview_wanted(double t) const {
  return mpc_schedule_.due(t) ? outer_.preview_request() : PreviewRequest{};
}

void UnderactuatedHinfCascade::reset(const VehicleState& s, double) {
  mpc_schedule_.reset();
  inner_.reset();
  outer_.reset();
  attitude_target_ = s.euler_rad.head<2>();
  prefilter_.reset(attitude_target_);
  // attitude_update: inner prefilters u from the present tilt; inner_feedforward only the correction ũ, from 0.
  direction_target_ = attitude_update_ == AttitudeUpdate::inner_feedforward ? Eigen::Vector2d::Zero()
                                                                             : thrust_direction_xy(s.euler_rad);
  direction_filter_.reset(direction_target_);
  tilt_clamped_ = false;
  hold_.reset(nominal_.mass_kg * nominal_.gravity_mps2);
  saturated_.fill(false);
  outer_saturated_ = false;
}

void UnderactuatedHinfCascade::allocation_result(const AllocationFeedback& fb) {
  if (!authority_) return;  // the paper's wrench mode: the paper's law, no anti-windup
  saturated_[0] |= fb.thrust_limited;
  saturated_[1] |= fb.roll_pitch_limited;
  saturated_[2] |= fb.roll_pitch_limited;
  saturated_[3] |= fb.yaw_limited;
  outer_saturated_ |= fb.roll_pitch_limited;
}

ControlOutput UnderactuatedHinfCascade::update(const VehicleState& s, const Setpoint& given,
                                               const SetpointPreview* given_preview, double t) {
  if (!is_finite(s) || !is_finite(given) || !std::isfinite(t)) return hold_.rejected();
  // controller.outer.drag_feedforward: the setpoint and the MPC's preview with the drag fed forward.
  const Setpoint r = drag_ ? drag_->compensated(given) : given;
  const SetpointPreview* preview = given_preview;
  if (drag_ && given_preview && mpc_schedule_.due(t)) {
    drag_preview_->dt_s = given_preview->dt_s;
    drag_preview_->count = given_preview->count;
    for (int k = 0; k < given_preview->count; ++k) drag_preview_->at[k] = drag_->compensated(given_preview->at[k]);
    preview = drag_preview_.get();
  }
  ControlOutput out;
  // What an MPC step commits, kept so that a rejection by the inner law below undoes it (a rejected update
  // leaves the controller as it was; the MPC runs again at the next one).
  const XyMpc::State outer_before = outer_.state();
  const Eigen::Vector2d target_before = attitude_target_, direction_before = direction_target_;
  const bool clamped_before = tilt_clamped_, saturated_before = outer_saturated_;
  const PeriodicSchedule schedule_before = mpc_schedule_;
  if (mpc_schedule_.due(t)) {
    const TimedLoop timed(loop_timer_, 0);
    const OuterOutput o = outer_.update(s, r, preview, authority_ && (outer_saturated_ || tilt_clamped_));
    if (!o.valid) return hold_.rejected();  // nothing committed: the MPC runs again at the next update
    attitude_target_ << o.attitude.roll_rad, o.attitude.pitch_rad;
    if (!prefilter_on_) prefilter_.reset(attitude_target_);  // pass-through: the staircase, zero rate and acceleration
    if (attitude_update_ == AttitudeUpdate::inner) {  // ---- attitude_update: inner: u, scaled into the tilt disk
      const double limit = std::sin(max_tilt_rad_), horizontal = o.u_c.norm();
      direction_target_ = horizontal > limit ? Eigen::Vector2d(o.u_c * (limit / horizontal)) : o.u_c;
      if (!prefilter_on_) direction_filter_.reset(direction_target_);
    } else if (attitude_update_ == AttitudeUpdate::inner_feedforward) {  // ---- only the correction ũ
      direction_target_ = o.u_tilde;  // the sum with u_d(t) is scaled into the tilt disk at each inner step
      if (!prefilter_on_) direction_filter_.reset(direction_target_);
    }
    tilt_clamped_ = o.attitude.clamped;
    outer_saturated_ = false;
    mpc_schedule_.served(t);
    out.outer_updated = true;
  }

  const TimedLoop timed(loop_timer_, 1);  // the inner loop: to the end of the update
  ActiveReference ar;
  ar.q << r.position_m.z(), prefilter_.value(), r.yaw_rad;
  ar.q_dot << r.velocity_mps.z(), prefilter_.rate(), r.yaw_rate_radps;
  ar.q_ddot << r.acceleration_mps2.z(), prefilter_.acceleration(attitude_target_), r.yaw_acceleration_radps2;
  Eigen::Vector2d feedforward = Eigen::Vector2d::Zero();  // u_d(t) of inner_feedforward, else 0
  if (attitude_update_ != AttitudeUpdate::mpc) {  // ---- attitude_update: inner(_feedforward): eq. 34 with the present yaw
    DirectionTrajectory u{direction_filter_.value(), direction_filter_.rate(), direction_filter_.acceleration(direction_target_)};
    if (attitude_update_ == AttitudeUpdate::inner_feedforward) {
      const DirectionTrajectory d = reference_directions(r, nominal_.gravity_mps2, reference_thrust_);
      feedforward = d.u;
      u.u += d.u, u.u_dot += d.u_dot, u.u_ddot += d.u_ddot;
    }
    const AttitudeTrajectory at = attitude_trajectory_from_directions(
        u.u, u.u_dot, u.u_ddot, s.euler_rad.z(), s.euler_rate_radps.z(), r.yaw_acceleration_radps2, max_tilt_rad_);
    ar.q.segment<2>(1) = at.angle;
    ar.q_dot.segment<2>(1) = at.rate;
    ar.q_ddot.segment<2>(1) = at.acceleration;
  }
  const InnerOutput in = inner_.update(s, ar, inner_period_s_, saturated_);
  if (!in.gamma_a.allFinite()) {  // ∫q̃_a and the prefilter as they were; the MPC's step undone
    outer_.restore(outer_before);
    attitude_target_ = target_before, direction_target_ = direction_before;
    if (!prefilter_on_) {
      prefilter_.reset(attitude_target_);
      direction_filter_.reset(direction_target_);
    }
    tilt_clamped_ = clamped_before, outer_saturated_ = saturated_before, mpc_schedule_ = schedule_before;
    return hold_.rejected();
  }
  prefilter_.step(attitude_target_);
  if (attitude_update_ != AttitudeUpdate::mpc) direction_filter_.step(direction_target_);

  if (authority_) {
    const LimitedRequest l = limit_to_rotor_authority(in.gamma_a, in.trig, inertia_, *authority_);
    out.generalized = l.generalized;
    out.command = l.command;
    saturated_ = {l.thrust_limited, false, false, l.yaw_limited};  // the allocator's flags are added to these
  } else {
    out.generalized = in.gamma_a;
    out.command = body_command_from_generalized(in.gamma_a, in.trig);  // the estimate's W, not the truth's
  }
  out.position_ref = given.position_m;
  out.euler_ref << ar.q[1], ar.q[2], ar.q[3];
  out.euler_ref_unfiltered << attitude_target_, r.yaw_rad;
  if (attitude_update_ != AttitudeUpdate::mpc) {  // the unfiltered u inverted with the present yaw
    const Eigen::Vector2d u = direction_target_ + feedforward;
    const AttitudeSetpoint a = attitude_from_directions(u.x(), u.y(), s.euler_rad.z(), max_tilt_rad_);
    out.euler_ref_unfiltered.head<2>() << a.roll_rad, a.pitch_rad;
  }
  out.has_unfiltered_ref = true;
  out.tilt_clamped = tilt_clamped_;
  out.law_failure = euler_law_failure(s.euler_rad);
  return hold_.pass(out);  // a non-finite result (e.g. overflow on absurd input) is held and flagged
}

}  // namespace quadtrack
