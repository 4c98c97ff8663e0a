#include "control/xy_mpc.hpp"

#include <qt_core/outer.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "control/controller.hpp"
#include "math/dare.hpp"
#include "control/virtual_vehicle.hpp"

namespace quadtrack {

void OuterParams::validate() const {
  std::ostringstream os;
  if (!std::isfinite(dt_s) || dt_s <= 0) {
    os << "dt_s = " << dt_s << ": expected a finite time > 0";
  } else if (control_horizon_Nu < 1) {
    os << "control_horizon_Nu = " << control_horizon_Nu << ": expected an integer >= 1";
  } else if (horizon_N2 < control_horizon_Nu) {
    os << "horizon_N2 = " << horizon_N2 << ": expected an integer >= control_horizon_Nu = "
       << control_horizon_Nu;
  } else if (horizon_N2 > 200) {
    os << "horizon_N2 = " << horizon_N2 << ": expected at most 200 steps";
  } else if (!Q_diag.allFinite() || Q_diag.minCoeff() <= 0) {
    os << "Q_diag = [" << Q_diag.transpose() << "]: expected six finite numbers > 0";
  } else if (!R_diag.allFinite() || R_diag.minCoeff() <= 0) {
    os << "R_diag = [" << R_diag.transpose() << "]: expected two finite numbers > 0";
  } else if (!std::isfinite(max_tilt_rad) || max_tilt_rad <= 0 || max_tilt_rad >= std::numbers::pi / 2) {
    os << "max_tilt_rad = " << max_tilt_rad << ": expected an angle in (0, pi/2)";
  } else if (tilt_faces < 3 || tilt_faces > 64) {
    os << "tilt_faces = " << tilt_faces << ": expected an integer in [3, 64]";
  } else if (!std::isfinite(max_accel_rate_mps3) || max_accel_rate_mps3 < 0) {
    os << "max_accel_rate_mps3 = " << max_accel_rate_mps3 << ": expected a finite number >= 0 (0: no limit)";
  } else if (attitude_inversion == AttitudeInversion::small_angle && tilt_handling == TiltHandling::constrained) {
    os << "attitude_inversion = small_angle: expected exact with tilt_handling = constrained (the constraints "
          "bound the exact inversion's tilt)";
  } else if (attitude_update != AttitudeUpdate::mpc && attitude_inversion == AttitudeInversion::small_angle) {
    os << "attitude_update = " << attitude_update_word(attitude_update)
       << ": expected attitude_inversion = exact (the inner-rate inversion is the exact one)";
  } else if (!std::isfinite(feedforward_lead_s) || feedforward_lead_s < 0 || feedforward_lead_s > 1) {
    // The lead is a Taylor series of the setpoint: meant for the attitude path's delay (0.25 s with the
    // paper's prefilter), not for seconds, over which the series leaves any curved reference.
    os << "feedforward_lead_s = " << feedforward_lead_s << ": expected a time in [0, 1] s (0: none, the paper)";
  } else if (!std::isfinite(prefilter_bandwidth_radps) || prefilter_bandwidth_radps <= 0) {
    os << "prefilter_bandwidth_radps = " << prefilter_bandwidth_radps << ": expected a finite number > 0";
  } else {
    return;
  }
  throw std::invalid_argument(os.str());
}

AttitudeSetpoint attitude_from_directions(double u_x, double u_y, double yaw, double max_tilt,
                                          AttitudeInversion inversion) {
  AttitudeSetpoint out;
  const double horizontal = std::hypot(u_x, u_y);
  const double limit = std::sin(max_tilt);
  if (horizontal > limit) {
    u_x *= limit / horizontal;
    u_y *= limit / horizontal;
    out.clamped = true;
  }
  const double cp = std::cos(yaw), sp = std::sin(yaw);
  const double a = u_x * sp - u_y * cp;
  if (inversion == AttitudeInversion::small_angle) {
    out.roll_rad = a;
    out.pitch_rad = u_x * cp + u_y * sp;
    return out;
  }
  out.roll_rad = std::asin(std::clamp(a, -1.0, 1.0));
  const double b = (u_x * cp + u_y * sp) / std::cos(out.roll_rad);
  out.clamped |= std::abs(b) > 1.0;
  out.pitch_rad = std::asin(std::clamp(b, -1.0, 1.0));
  return out;
}

VirtualReference led_virtual_reference(const Setpoint& r, const VehicleParams& nominal, double lead_s,
                                       ReferenceThrust thrust) {
  VirtualReference v = virtual_reference(r, nominal, thrust);
  if (lead_s > 0) {  // the direction of the acceleration lead_s ahead, at this instant's thrust
    const VirtualReference ahead = virtual_reference(r.extrapolated(lead_s), nominal, thrust);
    v.u_x = ahead.u_x;
    v.u_y = ahead.u_y;
  }
  return v;
}

Eigen::Vector2d thrust_direction_xy(const Eigen::Vector3d& e) {
  const double cf = std::cos(e.x()), sf = std::sin(e.x()), st = std::sin(e.y()), cp = std::cos(e.z()),
               sp = std::sin(e.z());
  return {cf * st * cp + sf * sp, cf * st * sp - sf * cp};
}

Eigen::MatrixXd xy_error_model_A(double dt) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(6, 6);
  for (int c = 0; c < 2; ++c) {
    a(3 * c, 3 * c + 1) = dt;  // x̃ += Δt ũ0
    a(3 * c + 2, 3 * c) = dt;  // ∫x̃ += Δt x̃
  }
  return a;
}

Eigen::MatrixXd xy_error_model_B(double dt, double thrust_n, double mass_kg) {
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(6, 2);
  b(1, 0) = dt * thrust_n / mass_kg;
  b(4, 1) = dt * thrust_n / mass_kg;
  return b;
}

Eigen::MatrixXd terminal_weight(TerminalWeight kind, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                const Eigen::VectorXd& Q_diag, const Eigen::VectorXd& R_diag) {
  switch (kind) {
    case TerminalWeight::none: return Eigen::MatrixXd::Zero(A.rows(), A.rows());
    case TerminalWeight::Q: return Q_diag.asDiagonal();
    case TerminalWeight::dare:
    case TerminalWeight::dare_plus_q: break;
  }
  // The stage cost already weights x(k+N2) by Q, so P = X − Q makes the total terminal weight the DARE
  // cost-to-go X: with Nu = N2 and a constant B̄ the MPC then equals the infinite-horizon LQR.
  const Eigen::MatrixXd X = solve_dare(A, B, Q_diag.asDiagonal(), R_diag.asDiagonal()).X;
  if (kind == TerminalWeight::dare_plus_q) return X;  // total Q + X
  return X - Eigen::MatrixXd(Q_diag.asDiagonal());
}

namespace {
MpcProblem make_problem(const VehicleParams& nominal, const OuterParams& p) {
  p.validate();
  MpcProblem pr;
  pr.A = xy_error_model_A(p.dt_s);
  pr.Q_diag = p.Q_diag;
  pr.R_diag = p.R_diag;
  pr.P = terminal_weight(p.terminal, pr.A,
                         xy_error_model_B(p.dt_s, nominal.mass_kg * nominal.gravity_mps2, nominal.mass_kg),
                         pr.Q_diag, pr.R_diag);
  pr.N2 = p.horizon_N2;
  pr.Nu = p.control_horizon_Nu;
  return pr;
}
}  // namespace

MoveConstraints::MoveConstraints(const OuterParams& p, const VehicleParams& nominal, int inputs)
    : nominal_(nominal), nu_(p.control_horizon_Nu), faces_(p.tilt_faces), inputs_(inputs), dt_s_(p.dt_s),
      lead_s_(p.feedforward_lead_s), thrust_(p.reference_thrust), rate_step_(p.max_accel_rate_mps3 * p.dt_s / nominal.gravity_mps2) {
  if (inputs != 2 && inputs != 3) throw std::invalid_argument("MoveConstraints: inputs must be 2 or 3");
  normals_.resize(faces_, 2);
  for (int i = 0; i < faces_; ++i) {
    const double a = 2.0 * std::numbers::pi * i / faces_;
    normals_(i, 0) = std::cos(a);
    normals_(i, 1) = std::sin(a);
  }
  // The polygon's corners lie on a circle a hair (1e-12 relative) inside the tilt disk, so that rounding in
  // a solution at a corner never reads as a tilt beyond the limit (and never trips the clamp).
  face_distance_ = std::sin(p.max_tilt_rad) * (1.0 - 1e-12) * std::cos(std::numbers::pi / faces_);
  const int rows = nu_ * faces_ + 4 * nu_ + (inputs == 3 ? 2 * nu_ : 0);
  A_.setZero(rows, inputs * nu_);
  b_.setConstant(rows, 1.0);  // rows that never apply (no rate limit) stay 0 ≤ 1
  int row = 0;
  for (int j = 0; j < nu_; ++j)
    for (int i = 0; i < faces_; ++i, ++row) A_.block<1, 2>(row, inputs * j) = normals_.row(i);
  for (int j = 0; j < nu_; ++j)
    for (int c = 0; c < 2; ++c)
      for (int sign = 1; sign >= -1; sign -= 2, ++row) {
        if (rate_step_ <= 0 || j == 0) continue;  // the first move's rows are set per step (once there is a last command)
        A_(row, inputs * j + c) = sign;
        A_(row, inputs * (j - 1) + c) = -sign;
      }
  qp_.reserve(static_cast<int>(A_.cols()), static_cast<int>(A_.rows()));
  warm_active_.reserve(static_cast<std::size_t>(A_.cols()));
}

void MoveConstraints::update(const Setpoint& r, const SetpointPreview* preview, const VirtualReference& vr,
                             const std::array<double, SetpointPreview::kCapacity>* thrust_d, double thrust_min,
                             double thrust_max) {
  std::array<Eigen::Vector2d, SetpointPreview::kCapacity>& u_d = u_d_;
  u_d[0] = Eigen::Vector2d(vr.u_x, vr.u_y);
  for (int j = 1; j < nu_; ++j) {
    const VirtualReference v =
        virtual_reference(previewed_setpoint(r, preview, j, dt_s_).extrapolated(lead_s_), nominal_, thrust_);
    u_d[static_cast<std::size_t>(j)] = Eigen::Vector2d(v.u_x, v.u_y);
  }
  right_hand_sides(thrust_d, thrust_min, thrust_max);
}

void MoveConstraints::right_hand_sides(const std::array<double, SetpointPreview::kCapacity>* thrust_d, double thrust_min,
                                       double thrust_max) {
  const std::array<Eigen::Vector2d, SetpointPreview::kCapacity>& u_d = u_d_;
  int row = 0;
  // Each commanded u^c_j lies in the polygon n_iᵀ u^c ≤ face_distance (inside the disk ‖u^c‖ ≤ sin(max_tilt)).
  for (int j = 0; j < nu_; ++j)
    for (int i = 0; i < faces_; ++i, ++row)
      b_[row] = face_distance_ - normals_.row(i).dot(u_d[static_cast<std::size_t>(j)]);
  // ±(u^c_j − u^c_{j−1}) ≤ Δu per axis, with u^c_{−1} the last command; rows that do not apply are 0 ≤ 1.
  if (rate_step_ > 0) {
    for (int j = 0; j < nu_; ++j) {
      for (int c = 0; c < 2; ++c) {
        for (int sign = 1; sign >= -1; sign -= 2, ++row) {
          if (j == 0) {
            A_(row, c) = has_previous_ ? sign : 0.0;
            if (!has_previous_) {
              b_[row] = 1.0;
              continue;
            }
          }
          const double before = j > 0 ? u_d[static_cast<std::size_t>(j - 1)][c] : previous_u_c_[c];
          b_[row] = rate_step_ - sign * (u_d[static_cast<std::size_t>(j)][c] - before);
        }
      }
    }
  } else {
    row += 4 * nu_;
  }
  if (inputs_ != 3 || !thrust_d) return;
  // U1_min − U1d,j ≤ Ũ1_j ≤ U1_max − U1d,j.
  for (int j = 0; j < nu_; ++j) {
    const double u1d = (*thrust_d)[static_cast<std::size_t>(j)];
    const bool upper = std::isfinite(thrust_max), lower = std::isfinite(thrust_min);
    A_(row, 3 * j + 2) = upper ? 1.0 : 0.0;
    b_[row++] = upper ? thrust_max - u1d : 1.0;
    A_(row, 3 * j + 2) = lower ? -1.0 : 0.0;
    b_[row++] = lower ? u1d - thrust_min : 1.0;
  }
}

void MoveConstraints::commanded(const Eigen::Vector2d& u_c) {
  // Kept inside the polygon: a command beyond it (the clamp's on a fallback, or the seed of a vehicle
  // tilted past the limit) is scaled onto its boundary, so that the next step's QP is feasible (u^c_j
  // equal to it for every j meets every row). A QP solution lies inside already and is kept as it is.
  const double reach = (normals_ * u_c).maxCoeff();
  previous_u_c_ = reach > face_distance_ ? Eigen::Vector2d(u_c * (face_distance_ / reach)) : u_c;
  has_previous_ = true;
}

XyMpc::XyMpc(const VehicleParams& nominal, const OuterParams& params)
    : nominal_(nominal), params_(params), terminal_(make_problem(nominal, params).P),
      mpc_(make_problem(nominal, params)), B_(Eigen::Matrix<double, 6, 2>::Zero()) {
  if (params_.tilt_handling != TiltHandling::constrained) return;
  constraints_ = MoveConstraints(params_, nominal_, 2);
}

Setpoint previewed_setpoint(const Setpoint& now, const SetpointPreview* preview, int j, double dt_s) {
  if (preview && j < preview->count) return preview->at[static_cast<std::size_t>(j)];
  return now.extrapolated(j * dt_s);
}

double previewed_thrust(const Setpoint& now, const SetpointPreview* preview, int j, double dt_s,
                        const VehicleParams& nominal, ReferenceThrust thrust) {
  if (preview && j < preview->count)
    return virtual_reference(preview->at[static_cast<std::size_t>(j)], nominal, thrust).thrust_n;
  return virtual_reference(now.extrapolated(j * dt_s), nominal, thrust).thrust_n;
}

void XyMpc::set_spread_ticks(int ticks) {
  constraints_.set_qp_iteration_limit(qt_core::spread_qp_iteration_limit(ticks, params_.horizon_N2));
}

OuterOutput XyMpc::update_spread(const VehicleState& s, const Setpoint& r, const SetpointPreview* preview, bool saturated) {
  error_ << s.position_m.x() - r.position_m.x(), s.velocity_mps.x() - r.velocity_mps.x(), integral_.x(),
      s.position_m.y() - r.position_m.y(), s.velocity_mps.y() - r.velocity_mps.y(), integral_.y();
  const VirtualReference vr = led_virtual_reference(r, nominal_, params_.feedforward_lead_s, params_.reference_thrust);
  const Eigen::Vector2d u_d_now(vr.u_x, vr.u_y);
  const bool constrained = params_.tilt_handling == TiltHandling::constrained;
  OuterOutput out;
  bool tilt_bound = false;
  if (plan_.ready) {
    out.u_c = plan_.u_c;
    out.qp_status = plan_.qp_status;
    out.qp_iterations = plan_.qp_iterations;
    tilt_bound = plan_.tilt_bound;
  } else if (!has_applied_) {
    out.u_c = thrust_direction_xy(s.euler_rad);  // the first instant after a reset: the present direction held
  } else {
    out.u_c = fallback_;
    out.late = true;
    tilt_bound = true;
  }
  out.u_tilde = out.u_c - u_d_now;
  out.attitude = attitude_from_directions(out.u_c.x(), out.u_c.y(), s.euler_rad.z(), params_.max_tilt_rad,
                                          params_.attitude_inversion);
  if (!std::isfinite(out.attitude.roll_rad) || !std::isfinite(out.attitude.pitch_rad) || !error_.allFinite() ||
      !std::isfinite(vr.thrust_n)) {
    out.valid = false;  // nothing committed
    return out;
  }
  if (constrained) {
    constraints_.commanded(out.u_c);
    if (plan_.ready && plan_.qp_status != QpStatus::optimal) out.attitude.clamped = true;
  }
  if (out.late) out.attitude.clamped = true;
  const bool bound = params_.anti_windup_on_limits && (constrained ? tilt_bound : out.attitude.clamped);
  const Eigen::Matrix<double, 6, 1> x_now = error_;
  integral_.x() = integrate_conditionally(integral_.x(), x_now[0], params_.dt_s, saturated || bound);
  integral_.y() = integrate_conditionally(integral_.y(), x_now[3], params_.dt_s, saturated || bound);
  fallback_ = plan_.ready ? plan_.u_c_next : out.u_c;
  has_applied_ = true;
  plan_.ready = false;

  // The error at k + 1 under the move as it flies (scaled into the tilt disk), by the MPC's own model.
  const double gain = params_.dt_s / nominal_.mass_kg;
  Eigen::Vector2d applied = out.u_c;
  const double sin_max = std::sin(params_.max_tilt_rad), horizontal = applied.norm();
  if (horizontal > sin_max) applied *= sin_max / horizontal;
  B_.setZero();
  B_(1, 0) = B_(4, 1) = gain * vr.thrust_n;
  error_ = mpc_.state_matrix() * x_now + B_ * (applied - u_d_now);
  error_[2] = integral_.x(), error_[5] = integral_.y();

  const int n2 = params_.horizon_N2, nu = params_.control_horizon_Nu;
  const double lead = params_.feedforward_lead_s;
  for (int j = 0; j < n2; ++j) {
    const double thrust = previewed_thrust(r, preview, std::min(j + 1, n2 - 1), params_.dt_s, nominal_, params_.reference_thrust);
    B_(1, 0) = gain * thrust;
    B_(4, 1) = gain * thrust;
    mpc_.set_input_matrix(j, B_);
  }
  for (int j = 0; j < nu; ++j) {
    const Setpoint at = previewed_setpoint(r, preview, std::min(j + 1, lead > 0 ? nu - 1 : n2 - 1), params_.dt_s);
    const VirtualReference v = virtual_reference(lead > 0 ? at.extrapolated(lead) : at, nominal_, params_.reference_thrust);
    next_u_d_[static_cast<std::size_t>(j)] = Eigen::Vector2d(v.u_x, v.u_y);
  }
  QpStatus status = QpStatus::optimal;
  int iterations = 0;
  const Eigen::VectorXd* moves = nullptr;
  if (!constrained) {
    mpc_.solve(error_);
    moves = &mpc_.moves();
  } else {
    mpc_.form(error_);
    QpResult qr;
    moves = &constraints_.solve_moves(mpc_, next_u_d_, qr);
    status = qr.status, iterations = qr.iterations;
  }
  plan_.u_c = moves->head<2>() + next_u_d_[0];
  plan_.u_c_next = nu > 1 ? Eigen::Vector2d(moves->segment<2>(2) + next_u_d_[1]) : plan_.u_c;
  plan_.qp_status = status;
  plan_.qp_iterations = iterations;
  plan_.tilt_bound = constrained && constraints_.tilt_bound();
  plan_.ready = plan_.u_c.allFinite() && plan_.u_c_next.allFinite();
  return out;
}

OuterOutput XyMpc::update(const VehicleState& s, const Setpoint& r, const SetpointPreview* preview, bool saturated) {
  if (params_.schedule == OuterSchedule::spread) return update_spread(s, r, preview, saturated);
  error_ << s.position_m.x() - r.position_m.x(), s.velocity_mps.x() - r.velocity_mps.x(), integral_.x(),
      s.position_m.y() - r.position_m.y(), s.velocity_mps.y() - r.velocity_mps.y(), integral_.y();
  const double gain = params_.dt_s / nominal_.mass_kg;
  const VirtualReference vr = led_virtual_reference(r, nominal_, params_.feedforward_lead_s, params_.reference_thrust);
  for (int j = 0; j < params_.horizon_N2; ++j) {
    const double thrust = j == 0 ? vr.thrust_n : previewed_thrust(r, preview, j, params_.dt_s, nominal_, params_.reference_thrust);
    B_(1, 0) = gain * thrust;
    B_(4, 1) = gain * thrust;
    mpc_.set_input_matrix(j, B_);
  }
  OuterOutput out;
  const MoveConstraints::Memory before = constraints_.memory();  // the seed below is undone on a rejection
  if (params_.tilt_handling == TiltHandling::clamp) {
    out.u_tilde = mpc_.solve(error_);
  } else {
    mpc_.form(error_);
    constraints_.seed(thrust_direction_xy(s.euler_rad));
    QpResult qr;
    out.u_tilde = constraints_.solve(mpc_, r, preview, vr, qr);  // on a fallback: clamped below, and flagged
    out.qp_status = qr.status;
    out.qp_iterations = qr.iterations;
  }
  out.u_c = out.u_tilde + Eigen::Vector2d(vr.u_x, vr.u_y);
  out.attitude = attitude_from_directions(out.u_c.x(), out.u_c.y(), s.euler_rad.z(), params_.max_tilt_rad,
                                          params_.attitude_inversion);
  if (!std::isfinite(out.attitude.roll_rad) || !std::isfinite(out.attitude.pitch_rad)) {
    out.valid = false;  // ∫x̃, ∫ỹ and the last command as they were
    constraints_.restore(before);
    return out;
  }
  if (params_.tilt_handling == TiltHandling::constrained) {
    constraints_.commanded(out.u_c);
    if (out.qp_status != QpStatus::optimal) out.attitude.clamped = true;
  }
  // Anti-windup: while the outer loop's own tilt limit binds (the clamp scaled the request, or the QP's
  // first move is on the polygon), ∫x̃, ∫ỹ integrate conditionally, as they do when the allocator reports
  // the attitude undelivered (docs/CONSTRAINED_MPC.md, "Long saturation").
  const bool bound = params_.anti_windup_on_limits &&
                     (params_.tilt_handling == TiltHandling::clamp ? out.attitude.clamped : constraints_.tilt_bound());
  integral_.x() = integrate_conditionally(integral_.x(), error_[0], params_.dt_s, saturated || bound);
  integral_.y() = integrate_conditionally(integral_.y(), error_[3], params_.dt_s, saturated || bound);
  return out;
}

}  // namespace quadtrack
