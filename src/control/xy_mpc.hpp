#pragma once
// Outer loop: the integral MPC on the xy error model (paper section 5, eqs. 36–46), and the inversion
// of eq. 34 for the attitude setpoints.
//
// Error state x̃ = [x̃ ũ0 ∫x̃ ỹ ṽ0 ∫ỹ] (eq. 37), input ũ = [ũx ũy] (deviation of the thrust directions of
// eq. 32 from the reference ones). Ā and B̄(k) of eq. 39, with B̄(k+j) built from the known future
// reference thrust U1d(k+j) and the nominal mass. u^c = ũ(k|k) + u_d(k) (eq. 46).
#include <array>
#include <vector>

#include <Eigen/Dense>

#include "control/mpc.hpp"
#include "math/dense_qp.hpp"
#include "model/vehicle.hpp"
#include "control/setpoint.hpp"
#include "control/virtual_vehicle.hpp"

namespace quadtrack {

/// The extra weight P on the last predicted error, on top of the stage weight Q (total terminal weight Q + P):
/// dare: P = X − Q (total X, the DARE cost-to-go); dare_plus_q: P = X (total Q + X, a literal reading of
/// "P from the DARE, added to Q"); Q: P = Q (total 2Q); none: P = 0 (total Q).
enum class TerminalWeight { dare, none, Q, dare_plus_q };

/// How the tilt limit is kept (docs/CONSTRAINED_MPC.md): `clamp` scales the optimum of the unconstrained
/// MPC back into the tilt disk afterwards (the paper's experiments); `constrained` solves the MPC as a QP
/// with the limit (and the optional rate limit) as constraints on every move of the control horizon.
enum class TiltHandling { clamp, constrained };

/// How the attitude setpoint is taken from the thrust directions u_x, u_y (eq. 34): `exact` inverts eq. 34
/// (φ_d = asin(u_x sψ − u_y cψ), θ_d = asin((u_x cψ + u_y sψ)/cos φ_d)); `small_angle` is its linearisation
/// about hover, φ_d = u_x sψ − u_y cψ, θ_d = u_x cψ + u_y sψ (with u = m·a/U1 and U1 ≈ m g, the a/g inversion
/// of MPC position loops). `small_angle` exists to test a hypothesis about the paper's baseline
/// (docs/SENSITIVITY.md); the shipped scenarios use `exact`.
enum class AttitudeInversion { exact, small_angle };

/// When eq. 34 is inverted (controller.outer.attitude_update; control/yaw_tracking.hpp): `mpc` once per MPC
/// step with the yaw measured then, the angles held and prefiltered (the paper's cascade, reconstructed);
/// `inner` at every inner step with the present measured yaw, from the prefiltered thrust directions;
/// `inner_feedforward` as `inner`, with only the MPC's correction ũ prefiltered and the feedforward u_d of
/// eq. 35 taken from the present setpoint at every inner step (its rate and acceleration from the
/// setpoint's jerk and snap: reference_directions in control/yaw_tracking.hpp).
enum class AttitudeUpdate { mpc, inner, inner_feedforward };
/// The scenario's word for it.
inline const char* attitude_update_word(AttitudeUpdate u) {
  return u == AttitudeUpdate::mpc ? "mpc" : u == AttitudeUpdate::inner ? "inner" : "inner_feedforward";
}

/// When the MPC's step is solved (the firmware core's side: qt_core/outer.hpp, XyMpc::begin_spread): `immediate` solves the step for
/// instant k at k from the error sampled then and applies it at once (the paper); `spread` samples the error
/// at k, predicts the error at k + 1 with the MPC's own model under the move applied over [k, k + 1), solves
/// the step for k + 1 from that prediction, and applies it at k + 1, so that the firmware core can spread the
/// solve over the inner updates between (no update then carries the whole step). The double controller
/// solves it at k at once: the result does not depend on how the work is sliced.
enum class OuterSchedule { immediate, spread };

struct OuterParams {
  double dt_s = 0.1;  ///< MPC sampling time Δt [s] (reconstruction: not given by the paper)
  int horizon_N2 = 6;
  int control_horizon_Nu = 3;
  Eigen::Matrix<double, 6, 1> Q_diag = (Eigen::Matrix<double, 6, 1>() << 5, 5, 10, 5, 5, 10).finished();
  Eigen::Vector2d R_diag{65.0, 65.0};
  TerminalWeight terminal = TerminalWeight::dare;
  double max_tilt_rad = 0.6;                 ///< limit on the thrust-axis tilt acos(cφ cθ)
  TiltHandling tilt_handling = TiltHandling::clamp;
  /// `constrained`: faces of the polygon inscribed in the tilt disk ‖u^c‖ ≤ sin(max_tilt) that bounds each
  /// move (an inner approximation: the tilt stays within the limit; it loses at most 1 − cos(π/faces) of it).
  int tilt_faces = 16;
  /// `constrained`: limit on the change of the commanded horizontal acceleration between MPC steps,
  /// as |Δu^c| ≤ max_accel_rate·Δt/g per axis (u^c is the thrust direction, a ≈ g·u near hover); 0: none.
  double max_accel_rate_mps3 = 0.0;
  /// The feedforward u_d is taken from the setpoint this long ahead (its Taylor series to snap), which
  /// anticipates the prefilter's low-frequency delay 2/ω and the hold's Δt/2 (0.25 s with the paper's
  /// values; Δt/2 without the prefilter); 0: the paper's eq. 35 at t; at most 1 s. docs/CONSTRAINED_MPC.md,
  /// "The tracking lag".
  double feedforward_lead_s = 0.0;
  double prefilter_bandwidth_radps = 10.0;   ///< attitude-setpoint prefilter ω (reconstruction)
  /// false: no prefilter; the attitude loop gets the MPC's staircase φ_d, θ_d with zero rate and
  /// acceleration (a hypothesis switch, docs/SENSITIVITY.md; the shipped scenarios filter).
  bool prefilter = true;
  AttitudeInversion attitude_inversion = AttitudeInversion::exact;
  AttitudeUpdate attitude_update = AttitudeUpdate::mpc;  ///< `inner`, `inner_feedforward` need the exact inversion
  /// controller.outer.anti_windup: `limits` (true): ∫x̃, ∫ỹ (and the baseline's ∫z̃) integrate
  /// conditionally while the outer loop's own tilt or thrust limit binds, as well as when the allocator
  /// reports its request undelivered; `allocator` (false): only the latter (what quadtrack did before,
  /// and in the paper's wrench mode nothing at all).
  bool anti_windup_on_limits = true;
  OuterSchedule schedule = OuterSchedule::immediate;  ///< controller.outer.schedule
  ReferenceThrust reference_thrust = ReferenceThrust::hover;  ///< controller.outer.reference_thrust (virtual_vehicle.hpp)
  /// controller.outer.drag_feedforward: the cascade flies the setpoint with the nominal aerodynamics' force
  /// fed forward (control/drag_feedforward.hpp). The XyMpc itself does not read it.
  bool drag_feedforward = false;

  void validate() const;  ///< throws std::invalid_argument with the offending value
};

struct AttitudeSetpoint {
  double roll_rad = 0.0;   ///< φ_d
  double pitch_rad = 0.0;  ///< θ_d
  bool clamped = false;    ///< the requested tilt exceeded the limit (or asin's domain)
};

/// Eq. 34 inverted for (φ_d, θ_d) given the measured yaw ψ:
///   φ_d = asin(u_x sψ − u_y cψ),  θ_d = asin((u_x cψ + u_y sψ)/cφ_d),
/// after scaling (u_x, u_y) so that the tilt does not exceed `max_tilt_rad`.
AttitudeSetpoint attitude_from_directions(double u_x, double u_y, double yaw_rad, double max_tilt_rad,
                                          AttitudeInversion inversion = AttitudeInversion::exact);

/// The virtual vehicle of eq. 35 at r, with the thrust directions (u_xd, u_yd) of the setpoint lead_s
/// later (Setpoint::extrapolated): the feedforward that anticipates the attitude prefilter's and the
/// hold's delay (controller.outer.feedforward_lead_s; docs/CONSTRAINED_MPC.md). lead_s = 0: eq. 35.
VirtualReference led_virtual_reference(const Setpoint& r, const VehicleParams& nominal, double lead_s,
                                       ReferenceThrust thrust = ReferenceThrust::hover);

/// Eq. 34 forward: the horizontal components (u_x, u_y) of the thrust direction of a vehicle at
/// euler = (φ, θ, ψ): u_x = cφ sθ cψ + sφ sψ, u_y = cφ sθ sψ − sφ cψ (attitude_from_directions inverts it).
Eigen::Vector2d thrust_direction_xy(const Eigen::Vector3d& euler_rad);

/// Ā of eq. 39 (6×6) and B̄ for a thrust U1 [N] and mass m [kg] (6×2).
Eigen::MatrixXd xy_error_model_A(double dt_s);
Eigen::MatrixXd xy_error_model_B(double dt_s, double thrust_n, double mass_kg);

struct OuterOutput {
  Eigen::Vector2d u_c = Eigen::Vector2d::Zero();      ///< [u_x^c u_y^c] of eq. 46
  Eigen::Vector2d u_tilde = Eigen::Vector2d::Zero();  ///< MPC correction ũ(k|k)
  AttitudeSetpoint attitude;
  /// `constrained`: how the QP ended (anything but optimal falls back to the clamped unconstrained
  /// optimum, flagged as clamped) and its active-set iterations.
  QpStatus qp_status = QpStatus::optimal;
  int qp_iterations = 0;
  /// false: the step's result is not finite (a setpoint the arithmetic cannot serve, e.g. free fall:
  /// U1d = 0); nothing of the MPC's state was committed, and the caller holds its last command.
  bool valid = true;
  /// schedule: spread: no step had been solved for this instant (its result was not finite); the fallback
  /// flew (XyMpc::update).
  bool late = false;
};

/// `tilt_handling: constrained` for the xy MPC (variables [ũx ũy] per move) and the baseline's xyz MPC
/// ([ũx ũy Ũ1] per move): the constraints A z ≤ b on the stacked moves z of the control horizon, and the
/// warm-started QP under them (docs/CONSTRAINED_MPC.md). Rows, in order:
///  * per move j, the tilt polygon n_iᵀ u^c_j ≤ d (`tilt_faces` faces inscribed in ‖u^c‖ ≤ sin(max_tilt)),
///    with u^c_j = ũ_j + u_d,j;
///  * per move and axis, ±(u^c_j − u^c_{j−1}) ≤ max_accel_rate·Δt/g (u^c_{−1}: the last command);
///  * with the z channel, per move U1_min ≤ U1d,j + Ũ1_j ≤ U1_max.
/// A row that does not apply (no rate limit, no last command yet, an infinite thrust bound) is 0 ≤ 1.
/// The rows' normals and all storage are set by the constructor; per step only the right-hand sides move.
class MoveConstraints {
 public:
  MoveConstraints() = default;
  /// `inputs`: variables per move, 2 (xy) or 3 (xyz, with the thrust rows).
  MoveConstraints(const OuterParams& p, const VehicleParams& nominal, int inputs);

  /// Solves the QP that `mpc` formed last under this step's constraints: the moves' references u_d,j
  /// (`vr` for j = 0, the preview's setpoints after it), with the z channel U1d,j = thrust_d[j] and the
  /// thrust bounds, and the last command. Returns the first move: the QP's when `result` is optimal, else
  /// the unconstrained optimum, which the caller clamps and flags.
  template <int N, int M>
  Eigen::Matrix<double, M, 1> solve(TimeVaryingMpc<N, M>& mpc, const Setpoint& r, const SetpointPreview* preview,
                                    const VirtualReference& vr, QpResult& result,
                                    const std::array<double, SetpointPreview::kCapacity>* thrust_d = nullptr,
                                    double thrust_min_n = 0.0, double thrust_max_n = 0.0) {
    update(r, preview, vr, thrust_d, thrust_min_n, thrust_max_n);
    return first_move<N, M>(mpc, result);
  }
  /// schedule: spread: the QP under this step's constraints with the moves' references u_d,j given (the
  /// xy MPC's, j < Nu); returns all the moves (the QP's when optimal, else the unconstrained optimum).
  template <int N, int M>
  const Eigen::VectorXd& solve_moves(TimeVaryingMpc<N, M>& mpc, const std::array<Eigen::Vector2d, SetpointPreview::kCapacity>& u_d,
                                     QpResult& result) {
    u_d_ = u_d;
    right_hand_sides(nullptr, 0.0, 0.0);
    first_move<N, M>(mpc, result);
    return result.status == QpStatus::optimal ? qp_.z() : mpc.moves();
  }
  /// schedule: spread: the QP's iteration limit (qt_core::spread_qp_iteration_limit), as the core's.
  void set_qp_iteration_limit(int n) { qp_.max_iterations = n; }

  template <int N, int M>
  Eigen::Matrix<double, M, 1> first_move(TimeVaryingMpc<N, M>& mpc, QpResult& result) {
    result = qp_.solve(mpc.hessian(), mpc.gradient(), A_, b_, &warm_active_);
    if (result.status == QpStatus::optimal) {
      warm_active_ = qp_.active();  // capacity reserved: no allocation
      tilt_bound_ = thrust_bound_ = false;
      const int thrust_rows = nu_ * faces_ + 4 * nu_;  // move 0's two thrust rows start here
      const int rate_rows = nu_ * faces_;  // move 0's four rate rows start here
      for (int i : warm_active_) {
        // A face of move 0's tilt polygon, or one of its rate rows: either holds the first move back.
        tilt_bound_ |= i < faces_ || (rate_step_ > 0 && i >= rate_rows && i < rate_rows + 4);
        thrust_bound_ |= inputs_ == 3 && (i == thrust_rows || i == thrust_rows + 1);
      }
      return qp_.z().template head<M>();
    }
    warm_active_.clear();
    tilt_bound_ = thrust_bound_ = true;  // the fallback clamps
    return mpc.minimise();
  }
  /// Whether the last solve's first move sits on the tilt polygon or on a rate row (or fell back to the
  /// clamp), and on a thrust bound: the outer loop's own limits bind, so its integral states integrate
  /// conditionally.
  bool tilt_bound() const { return tilt_bound_; }
  bool thrust_bound() const { return thrust_bound_; }
  /// The command sent after this step, which the next step's rate rows start from; one beyond the polygon
  /// (a fallback's clamp) is kept scaled onto it, which keeps the next QP feasible (the rate limit then
  /// starts up to 1 − cos(π/faces) of the limit inside the command actually sent).
  void commanded(const Eigen::Vector2d& u_c);
  /// Before the first step after a reset: the vehicle's present thrust direction (thrust_direction_xy)
  /// stands for the last command, so that the rate limit holds from the first move on, as a slew-rate
  /// limiter starts from the present value. A no-op once there is a last command.
  void seed(const Eigen::Vector2d& u_now) {
    if (!has_previous_) commanded(u_now);
  }
  void reset() {
    has_previous_ = false;
    warm_active_.clear();
  }
  /// The last command it keeps between steps (the warm start aside: a hint only), to undo a step.
  struct Memory {
    Eigen::Vector2d previous;
    bool has_previous;
  };
  Memory memory() const { return {previous_u_c_, has_previous_}; }
  void restore(const Memory& m) { previous_u_c_ = m.previous, has_previous_ = m.has_previous; }

  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::VectorXd& b() const { return b_; }

 private:
  /// The right-hand sides for this step.
  void update(const Setpoint& r, const SetpointPreview* preview, const VirtualReference& vr,
              const std::array<double, SetpointPreview::kCapacity>* thrust_d, double thrust_min_n, double thrust_max_n);
  /// The rows' right-hand sides from u_d_ (and the thrust bounds).
  void right_hand_sides(const std::array<double, SetpointPreview::kCapacity>* thrust_d, double thrust_min_n, double thrust_max_n);

  VehicleParams nominal_;
  int nu_ = 0, faces_ = 0, inputs_ = 2;
  double dt_s_ = 0.0;
  double lead_s_ = 0.0;         ///< feedforward_lead_s
  ReferenceThrust thrust_ = ReferenceThrust::hover;  ///< reference_thrust
  double face_distance_ = 0.0;  ///< the polygon's inradius, sin(max_tilt)·(1 − 1e-12)·cos(π/faces)
  double rate_step_ = 0.0;      ///< max_accel_rate·Δt/g; 0: none
  Eigen::MatrixXd normals_;     ///< faces × 2, unit outward normals of the tilt polygon
  Eigen::MatrixXd A_;
  Eigen::VectorXd b_;
  std::array<Eigen::Vector2d, SetpointPreview::kCapacity> u_d_{};
  DenseQp qp_;
  std::vector<int> warm_active_;
  Eigen::Vector2d previous_u_c_ = Eigen::Vector2d::Zero();
  bool has_previous_ = false;
  bool tilt_bound_ = false, thrust_bound_ = false;
};

class XyMpc {
 public:
  XyMpc(const VehicleParams& nominal, const OuterParams& params);

  /// One MPC step: error state from the estimate and the setpoint, prediction with U1d(t + jΔt) from
  /// the preview (setpoints at t + jΔt; without one, the setpoint's Taylor series), eq. 45, eq. 46,
  /// eq. 34 inverted. Then advances ∫x̃, ∫ỹ by Δt·(x̃, ỹ).
  /// With `saturated` (the attitude it asked for was not delivered) ∫x̃, ∫ỹ integrate conditionally.
  /// schedule: spread: at instant k the step solved at k − 1 for k is applied (after a reset, the vehicle's
  /// present thrust direction; without a finite one, the fallback: that step's second move, then the last
  /// command held, flagged `late`), ∫x̃, ∫ỹ advance, and the step for k + 1 is solved from the error
  /// predicted at k + 1 (x̂ = Ā x̃(k) + B̄(k)(u^c(k) in the tilt disk − u_d(k)), its integrals the ones just
  /// committed), with U1d and u_d of k + 1 + j from the preview's entry j + 1 (the entry beyond N2 − 1, and
  /// with a lead beyond Nu − 1, held at the last: what the firmware core is given), for the next instant.
  OuterOutput update(const VehicleState& s, const Setpoint& setpoint, const SetpointPreview* preview,
                     bool saturated = false);
  /// schedule: spread: the inner updates per MPC period, which set the QP's iteration limit as the
  /// firmware core's (qt_core::spread_qp_iteration_limit).
  void set_spread_ticks(int ticks);
  const Eigen::Vector2d& integral() const { return integral_; }
  /// What update wants as its preview: N2 setpoints Δt apart.
  PreviewRequest preview_request() const { return {params_.horizon_N2, params_.dt_s}; }

  void reset() {
    integral_.setZero();
    constraints_.reset();
    plan_ = Plan{};
    fallback_.setZero();
    has_applied_ = false;
  }
  /// schedule: spread: the step solved for the next instant.
  struct Plan {
    Eigen::Vector2d u_c = Eigen::Vector2d::Zero(), u_c_next = Eigen::Vector2d::Zero();
    QpStatus qp_status = QpStatus::optimal;
    int qp_iterations = 0;
    bool tilt_bound = false, ready = false;
  };
  const Plan& plan() const { return plan_; }
  /// What a step commits, for a caller that must undo one (its inner loop rejected the update).
  struct State {
    Eigen::Vector2d integral;
    MoveConstraints::Memory constraints;
    Plan plan;
    Eigen::Vector2d fallback;
    bool has_applied;
  };
  State state() const { return {integral_, constraints_.memory(), plan_, fallback_, has_applied_}; }
  void restore(const State& s) {
    integral_ = s.integral, constraints_.restore(s.constraints);
    plan_ = s.plan, fallback_ = s.fallback, has_applied_ = s.has_applied;
  }
  const Eigen::MatrixXd& terminal_weight() const { return terminal_; }

 private:
  VehicleParams nominal_;
  OuterParams params_;
  Eigen::MatrixXd terminal_;
  TimeVaryingMpc<6, 2> mpc_;
  Eigen::Matrix<double, 6, 2> B_;
  Eigen::Matrix<double, 6, 1> error_;
  Eigen::Vector2d integral_ = Eigen::Vector2d::Zero();
  // constrained mode (sized by the constructor; update does not allocate)
  MoveConstraints constraints_;
  // schedule: spread
  OuterOutput update_spread(const VehicleState& s, const Setpoint& r, const SetpointPreview* preview, bool saturated);
  Plan plan_;
  Eigen::Vector2d fallback_ = Eigen::Vector2d::Zero();
  bool has_applied_ = false;
  std::array<Eigen::Vector2d, SetpointPreview::kCapacity> next_u_d_{};
};

/// The setpoint of the j-th step of the horizon: preview->at[j] when given, else the setpoint extrapolated.
Setpoint previewed_setpoint(const Setpoint& now, const SetpointPreview* preview, int j, double dt_s);

/// U1d at the j-th step of the horizon: from preview->at[j] when given, else the setpoint extrapolated.
double previewed_thrust(const Setpoint& now, const SetpointPreview* preview, int j, double dt_s,
                        const VehicleParams& nominal, ReferenceThrust thrust = ReferenceThrust::hover);

/// Terminal weight P for the MPC: `dare` gives P = X − Q with X the DARE solution of (Ā, B̄(hover), Q, R),
/// so that Q + P = X on the last predicted step (the exact infinite-horizon cost-to-go); `none` gives 0;
/// `Q` gives Q.
Eigen::MatrixXd terminal_weight(TerminalWeight kind, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                const Eigen::VectorXd& Q_diag, const Eigen::VectorXd& R_diag);

}  // namespace quadtrack
