#include "control/baseline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "control/cascade.hpp"
#include "math/rotations.hpp"
#include "model/lagrangian.hpp"
#include "control/virtual_vehicle.hpp"

namespace quadtrack {

FullyActuatedHinf::FullyActuatedHinf(const VehicleParams& nominal, const InnerParams& params)
    : nominal_(nominal), design_(inner_design(params)) {}

Vector3d FullyActuatedHinf::update(const VehicleState& s, const Vector3d& eta_d, const Vector3d& eta_d_dot,
                                   const Vector3d& eta_d_ddot, double dt_s, const std::array<bool, 3>& saturated) {
  Vector3d e = s.euler_rad - eta_d;
  e.z() = wrap_angle(e.z());
  e = e.cwiseMax(-error_limit_).cwiseMin(error_limit_);
  const Vector3d e_dot = s.euler_rate_radps - eta_d_dot;
  const Matrix3d M = inertia_matrix(s.euler_rad, nominal_.inertia_kgm2);
  const Matrix3d C = coriolis_matrix(s.euler_rad, s.euler_rate_radps, nominal_.inertia_kgm2);
  // With the eq. 28 weights the eq. 27 formulas are block-diagonal in the blocks of I_aa and C_aa (the
  // T's are scalar multiples of the identity), so the 3×3 attitude gains are exactly the lower-right
  // blocks of the 4×4 gains built with a unit z block: the same formulas with I_aa → M, C_aa → C. (With
  // general weights that couple z to the angles this takes the angular block of the coupled design.)
  Matrix4d I4 = Matrix4d::Identity(), C4 = Matrix4d::Zero();
  I4.bottomRightCorner<3, 3>() = M;
  C4.bottomRightCorner<3, 3>() = C;
  const HinfGains k = hinf_gains(design_, I4, C4);
  const Vector3d eta_c = eta_d_ddot - k.K_D.bottomRightCorner<3, 3>() * e_dot -
                         k.K_P.bottomRightCorner<3, 3>() * e - k.K_I.bottomRightCorner<3, 3>() * error_integral_;
  const Vector3d tau = M * eta_c + C * s.euler_rate_radps;
  if (!tau.allFinite()) return tau;  // a result the arithmetic cannot hold leaves ∫e as it was
  for (int i = 0; i < 3; ++i)
    error_integral_[i] = integrate_conditionally(error_integral_[i], e[i], dt_s, saturated[i]);
  return tau;
}

Eigen::MatrixXd xyz_error_model_A(double dt) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(9, 9);
  for (int c = 0; c < 3; ++c) {
    a(3 * c, 3 * c + 1) = dt;
    a(3 * c + 2, 3 * c) = dt;
  }
  return a;
}

Eigen::MatrixXd xyz_error_model_B(double dt, double thrust_n, double tilt_cos, double mass_kg) {
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(9, 3);
  b(1, 0) = dt * thrust_n / mass_kg;
  b(4, 1) = dt * thrust_n / mass_kg;
  b(7, 2) = dt * tilt_cos / mass_kg;
  return b;
}

namespace {
MpcProblem make_xyz_problem(const VehicleParams& nominal, const OuterParams& p, const ZWeights& z) {
  p.validate();
  MpcProblem pr;
  pr.A = xyz_error_model_A(p.dt_s);
  pr.Q_diag.resize(9);
  pr.Q_diag << p.Q_diag, z.Q_diag;
  pr.R_diag = Eigen::Vector3d(p.R_diag[0], p.R_diag[1], z.R);
  pr.P = terminal_weight(p.terminal, pr.A,
                         xyz_error_model_B(p.dt_s, nominal.mass_kg * nominal.gravity_mps2, 1.0, nominal.mass_kg),
                         pr.Q_diag, pr.R_diag);
  pr.N2 = p.horizon_N2;
  pr.Nu = p.control_horizon_Nu;
  return pr;
}
}  // namespace

XyzMpc::XyzMpc(const VehicleParams& nominal, const OuterParams& params, const ZWeights& z)
    : nominal_(nominal), params_(params), mpc_(make_xyz_problem(nominal, params, z)),
      B_(Eigen::Matrix<double, 9, 3>::Zero()) {
  if (params_.schedule != OuterSchedule::immediate)
    throw std::invalid_argument("controller.outer.schedule = spread: the fully_actuated_hinf_mpcxyz baseline solves its MPC at its instant only (immediate)");
  if (params_.tilt_handling != TiltHandling::constrained) return;
  const double inf = std::numeric_limits<double>::infinity();
  thrust_min_n_ = z.thrust_min_n.value_or(-inf);
  thrust_max_n_ = z.thrust_max_n.value_or(inf);
  if (std::isnan(thrust_min_n_) || std::isnan(thrust_max_n_) || !(thrust_min_n_ < thrust_max_n_))
    throw std::invalid_argument("controller.outer.thrust_min_n = " + std::to_string(thrust_min_n_) +
                                ", thrust_max_n = " + std::to_string(thrust_max_n_) + ": expected min < max");
  constraints_ = MoveConstraints(params_, nominal_, 3);
}

XyzMpc::Output XyzMpc::update(const VehicleState& s, const Setpoint& r, const SetpointPreview* preview,
                              bool xy_saturated, bool z_saturated) {
  error_ << s.position_m.x() - r.position_m.x(), s.velocity_mps.x() - r.velocity_mps.x(), integral_.x(),
      s.position_m.y() - r.position_m.y(), s.velocity_mps.y() - r.velocity_mps.y(), integral_.y(),
      s.position_m.z() - r.position_m.z(), s.velocity_mps.z() - r.velocity_mps.z(), integral_.z();
  const double gain = params_.dt_s / nominal_.mass_kg;
  const double tilt_cos = std::cos(s.euler_rad.x()) * std::cos(s.euler_rad.y());
  const VirtualReference vr = led_virtual_reference(r, nominal_, params_.feedforward_lead_s);
  const bool constrained = params_.tilt_handling == TiltHandling::constrained;
  for (int j = 0; j < params_.horizon_N2; ++j) {
    const double thrust = j == 0 ? vr.thrust_n : previewed_thrust(r, preview, j, params_.dt_s, nominal_);
    B_(1, 0) = gain * thrust;
    B_(4, 1) = gain * thrust;
    B_(7, 2) = gain * tilt_cos;
    mpc_.set_input_matrix(j, B_);
    if (constrained && j < params_.control_horizon_Nu) thrust_d_[static_cast<std::size_t>(j)] = thrust;
  }
  Output out;
  const MoveConstraints::Memory before = constraints_.memory();  // the seed below is undone on a rejection
  Eigen::Vector3d u;
  if (!constrained) {
    u = mpc_.solve(error_);
  } else {  // as XyMpc::update, with the z channel's thrust bounds on every move
    mpc_.form(error_);
    constraints_.seed(thrust_direction_xy(s.euler_rad));
    QpResult qr;
    u = constraints_.solve(mpc_, r, preview, vr, qr, &thrust_d_, thrust_min_n_, thrust_max_n_);
    out.xy.qp_status = qr.status;
    out.xy.qp_iterations = qr.iterations;
    if (qr.status != QpStatus::optimal)  // the fallback: the tilt is clamped below (and flagged), U1 here
      u[2] = std::clamp(vr.thrust_n + u[2], thrust_min_n_, thrust_max_n_) - vr.thrust_n;
  }
  out.xy.u_tilde = u.head<2>();
  out.xy.u_c = out.xy.u_tilde + Eigen::Vector2d(vr.u_x, vr.u_y);
  out.xy.attitude = attitude_from_directions(out.xy.u_c.x(), out.xy.u_c.y(), s.euler_rad.z(), params_.max_tilt_rad,
                                             params_.attitude_inversion);
  out.thrust_n = vr.thrust_n + u[2];
  if (!std::isfinite(out.xy.attitude.roll_rad) || !std::isfinite(out.xy.attitude.pitch_rad) || !std::isfinite(out.thrust_n)) {
    out.xy.valid = false;  // ∫x̃, ∫ỹ, ∫z̃ and the last command as they were
    constraints_.restore(before);
    return out;
  }
  if (constrained) {
    constraints_.commanded(out.xy.u_c);
    if (out.xy.qp_status != QpStatus::optimal) out.xy.attitude.clamped = true;
  }
  // Anti-windup on the MPC's own limits, as in XyMpc::update: the tilt (clamped or on the polygon) for
  // ∫x̃, ∫ỹ, and in constrained mode the thrust bound for ∫z̃.
  const bool tilt = params_.anti_windup_on_limits && (constrained ? constraints_.tilt_bound() : out.xy.attitude.clamped);
  const bool thrust = params_.anti_windup_on_limits && constrained && constraints_.thrust_bound();
  integral_.x() = integrate_conditionally(integral_.x(), error_[0], params_.dt_s, xy_saturated || tilt);
  integral_.y() = integrate_conditionally(integral_.y(), error_[3], params_.dt_s, xy_saturated || tilt);
  integral_.z() = integrate_conditionally(integral_.z(), error_[6], params_.dt_s, z_saturated || thrust);
  return out;
}

FullyActuatedHinfMpcXyz::FullyActuatedHinfMpcXyz(const VehicleParams& nominal, const InnerParams& inner,
                                                 const OuterParams& outer, const ZWeights& z,
                                                 std::optional<RotorAuthority> authority)
    : nominal_(nominal), inner_period_s_(1.0 / inner.rate_hz), outer_dt_s_(outer.dt_s), mpc_schedule_(outer.dt_s),
      attitude_(nominal, inner), outer_(nominal, outer, z),
      prefilter_(outer.prefilter_bandwidth_radps, 1.0 / inner.rate_hz), prefilter_on_(outer.prefilter),
      authority_(authority),
      inertia_(nominal.inertia_kgm2.asDiagonal()) {
  if (authority_) {  // the yaw error limit of UnderactuatedHinfCascade, from the same design at hover
    Vector3d limit = Vector3d::Constant(std::numeric_limits<double>::infinity());
    limit[2] = rotor_yaw_error_limit(attitude_.design(), nominal_, *authority_);
    attitude_.set_error_limit(limit);
  }
  whole_ratio(outer.dt_s, 1.0 / inner.rate_hz, "controller.outer.dt_s");
}

PreviewRequest FullyActuatedHinfMpcXyz::preview_wanted(double t) const {
  return mpc_schedule_.due(t) ? outer_.preview_request() : PreviewRequest{};
}

void FullyActuatedHinfMpcXyz::reset(const VehicleState& s, double) {
  mpc_schedule_.reset();
  attitude_.reset();
  outer_.reset();
  attitude_target_ = s.euler_rad.head<2>();
  prefilter_.reset(attitude_target_);
  thrust_held_n_ = nominal_.mass_kg * nominal_.gravity_mps2;
  tilt_clamped_ = false;
  hold_.reset(thrust_held_n_);
  attitude_saturated_.fill(false);
  outer_xy_saturated_ = outer_z_saturated_ = false;
}

void FullyActuatedHinfMpcXyz::allocation_result(const AllocationFeedback& fb) {
  if (!authority_) return;  // the paper's wrench mode: the paper's law, no anti-windup
  attitude_saturated_[0] |= fb.roll_pitch_limited;
  attitude_saturated_[1] |= fb.roll_pitch_limited;
  attitude_saturated_[2] |= fb.yaw_limited;
  outer_xy_saturated_ |= fb.roll_pitch_limited;
  outer_z_saturated_ |= fb.thrust_limited;
}

ControlOutput FullyActuatedHinfMpcXyz::update(const VehicleState& s, const Setpoint& r,
                                              const SetpointPreview* preview, double t) {
  if (!is_finite(s) || !is_finite(r) || !std::isfinite(t)) return hold_.rejected();
  ControlOutput out;
  // What an MPC step commits, kept so that a rejection by the attitude loop below undoes it.
  const XyzMpc::State outer_before = outer_.state();
  const Eigen::Vector2d target_before = attitude_target_;
  const bool clamped_before = tilt_clamped_, xy_before = outer_xy_saturated_, z_before = outer_z_saturated_;
  const double thrust_before = thrust_held_n_;
  const PeriodicSchedule schedule_before = mpc_schedule_;
  if (mpc_schedule_.due(t)) {
    const TimedLoop timed(loop_timer_, 0);
    const XyzMpc::Output o =
        outer_.update(s, r, preview, authority_ && (outer_xy_saturated_ || tilt_clamped_), authority_ && outer_z_saturated_);
    if (!o.xy.valid) return hold_.rejected();  // nothing committed: the MPC runs again at the next update
    outer_xy_saturated_ = outer_z_saturated_ = false;
    attitude_target_ << o.xy.attitude.roll_rad, o.xy.attitude.pitch_rad;
    if (!prefilter_on_) prefilter_.reset(attitude_target_);  // pass-through: the staircase, zero rate and acceleration
    tilt_clamped_ = o.xy.attitude.clamped;
    thrust_held_n_ = o.thrust_n;
    mpc_schedule_.served(t);
    out.outer_updated = true;
  }
  const Vector3d eta_d(prefilter_.value().x(), prefilter_.value().y(), r.yaw_rad);
  const Vector3d eta_d_dot(prefilter_.rate().x(), prefilter_.rate().y(), r.yaw_rate_radps);
  const Eigen::Vector2d acc = prefilter_.acceleration(attitude_target_);
  const Vector3d eta_d_ddot(acc.x(), acc.y(), r.yaw_acceleration_radps2);
  const TimedLoop timed(loop_timer_, 1);  // the attitude loop: to the end of the update
  const Vector3d tau = attitude_.update(s, eta_d, eta_d_dot, eta_d_ddot, inner_period_s_, attitude_saturated_);
  if (!tau.allFinite()) {  // the integrals and the prefilter as they were; the MPC's step undone
    outer_.restore(outer_before);
    attitude_target_ = target_before;
    if (!prefilter_on_) prefilter_.reset(attitude_target_);
    tilt_clamped_ = clamped_before, outer_xy_saturated_ = xy_before, outer_z_saturated_ = z_before;
    thrust_held_n_ = thrust_before, mpc_schedule_ = schedule_before;
    return hold_.rejected();
  }
  prefilter_.step(attitude_target_);

  out.generalized << thrust_held_n_, tau;
  if (authority_) {
    const LimitedRequest l = limit_to_rotor_authority(out.generalized, s.euler_rad, inertia_, *authority_);
    out.generalized = l.generalized;
    out.command = l.command;
    attitude_saturated_ = {false, false, l.yaw_limited};  // the allocator's flags are added to these
    outer_z_saturated_ |= l.thrust_limited;
  } else {
    out.command = body_command_from_generalized(out.generalized, s.euler_rad);
  }
  out.position_ref = r.position_m;
  out.euler_ref = eta_d;
  out.euler_ref_unfiltered << attitude_target_, r.yaw_rad;
  out.has_unfiltered_ref = true;
  out.tilt_clamped = tilt_clamped_;
  out.law_failure = euler_law_failure(s.euler_rad);
  return hold_.pass(out);  // a non-finite result (e.g. overflow on absurd input) is held and flagged
}

}  // namespace quadtrack
