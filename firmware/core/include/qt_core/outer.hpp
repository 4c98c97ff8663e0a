#pragma once
// The firmware-grade outer loop: the integral MPC on the xy error model (paper section 5,
// eqs. 36–46), the attitude inversion of eq. 34 and the attitude-setpoint prefilter, templated on the scalar
// and sized at compile time (horizon N2, control horizon NU). What the host solves offline arrives as
// numbers (OuterGains): the free response Φ = [A; A²; …; A^N2], the input columns G_k = A^k E of a unit
// thrust term (B̄(k) = (Δt/m)·U1d(k)·E), the weights and the terminal weight Q + P from the DARE.
//
//   error      x̃ = [x − x_d, ẋ − ẋ_d, ∫x̃, y − y_d, ẏ − ẏ_d, ∫ỹ]                         (eq. 37)
//   prediction H block (i, j) = Σ_{l ≤ i, min(l, NU−1) = j} (Δt/m) U1d(l) G_{i−l}        (eq. 44)
//   moves      u* = −(Hᵀ Q̄ H + R̄)⁻¹ Hᵀ Q̄ Φ x̃                                               (eq. 45)
//   command    u^c = ũ(k|k) + u_d(k)                                                        (eq. 46)
//
// The double controller (src/control/xy_mpc.cpp) forms the same matrices from Ā and B̄ directly; the two
// agree to rounding (test CoreCascade.DoubleIsTheHostCascade).
#include <stdint.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <new>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <qt_core/config.h>
#include <qt_core/qp.hpp>

namespace qt_core {

template <class S> using Vec2 = Eigen::Matrix<S, 2, 1>;
template <class S> using Vec6 = Eigen::Matrix<S, 6, 1>;
template <class S> using Mat2 = Eigen::Matrix<S, 2, 2>;
template <class S> using Mat6 = Eigen::Matrix<S, 6, 6>;
template <class S> using Mat62 = Eigen::Matrix<S, 6, 2>;

/// The critically damped second-order prefilter ÿ = ω²(u − y) − 2ωẏ per channel, discretised exactly for
/// the input held over one inner period: [y − u; ẏ] ← Φ_f [y − u; ẏ] (control/prefilter.hpp).
template <class S>
struct PrefilterGains {
  S bandwidth_radps = S(10);
  Mat2<S> phi = Mat2<S>::Identity();
};

template <class S>
class Prefilter {
 public:
  Prefilter() = default;
  explicit Prefilter(const PrefilterGains<S>& g) : g_(g) {}
  void reset(const Vec2<S>& value) { y_ = value, y_dot_.setZero(); }
  void step(const Vec2<S>& u) {
    for (int c = 0; c < 2; ++c) {
      const Vec2<S> next = g_.phi * Vec2<S>(y_[c] - u[c], y_dot_[c]);
      y_[c] = u[c] + next[0];
      y_dot_[c] = next[1];
    }
  }
  const Vec2<S>& value() const { return y_; }
  const Vec2<S>& rate() const { return y_dot_; }
  Vec2<S> acceleration(const Vec2<S>& u) const {
    const S w = g_.bandwidth_radps;
    return w * w * (u - y_) - S(2) * w * y_dot_;
  }

 private:
  PrefilterGains<S> g_;
  Vec2<S> y_ = Vec2<S>::Zero(), y_dot_ = Vec2<S>::Zero();
};

template <class S>
struct AttitudeSetpoint {
  S roll_rad = S(0), pitch_rad = S(0);
  bool clamped = false;  ///< the requested tilt exceeded the limit (or asin's domain)
};

/// Eq. 34 forward: the horizontal components (u_x, u_y) of the thrust direction at (φ, θ, ψ).
template <class S>
Vec2<S> thrust_direction_xy(const Eigen::Matrix<S, 3, 1>& e) {
  const S cf = std::cos(e.x()), sf = std::sin(e.x()), st = std::sin(e.y()), cp = std::cos(e.z()), sp = std::sin(e.z());
  return Vec2<S>(cf * st * cp + sf * sp, cf * st * sp - sf * cp);
}

/// Eq. 34 inverted for (φ_d, θ_d) at the measured yaw (its cosine and sine), after scaling (u_x, u_y) into
/// the tilt disk ‖u‖ ≤ sin(max_tilt); `small_angle`: its linearisation about hover.
template <class S>
AttitudeSetpoint<S> attitude_from_directions(S u_x, S u_y, S cos_yaw, S sin_yaw, S sin_max_tilt, bool small_angle) {
  AttitudeSetpoint<S> out;
  const S horizontal = std::sqrt(u_x * u_x + u_y * u_y);
  if (horizontal > sin_max_tilt) {
    u_x *= sin_max_tilt / horizontal;
    u_y *= sin_max_tilt / horizontal;
    out.clamped = true;
  }
  const S a = u_x * sin_yaw - u_y * cos_yaw;
  if (small_angle) {
    out.roll_rad = a;
    out.pitch_rad = u_x * cos_yaw + u_y * sin_yaw;
    return out;
  }
  out.roll_rad = std::asin(a < S(-1) ? S(-1) : a > S(1) ? S(1) : a);
  const S b = (u_x * cos_yaw + u_y * sin_yaw) / std::cos(out.roll_rad);
  out.clamped |= std::abs(b) > S(1);
  out.pitch_rad = std::asin(b < S(-1) ? S(-1) : b > S(1) ? S(1) : b);
  return out;
}

/// What the MPC needs, solved offline by the host.
template <class S, int N2>
struct OuterGains {
  Mat6<S> phi[N2];           ///< A^(i+1), i = 0..N2−1: the free response
  Mat62<S> columns[N2];      ///< G_k = A^k E, k = 0..N2−1 (E: the unit input columns of B̄)
  Vec6<S> Q_diag = Vec6<S>::Ones();
  Mat6<S> terminal = Mat6<S>::Identity();  ///< Q + P on the last predicted step
  Vec2<S> R_diag = Vec2<S>::Ones();
  S input_gain = S(0);       ///< Δt/m: B̄(k) = input_gain·U1d(k)·E
  S dt_s = S(0.1);
  S sin_max_tilt = S(0.5);
  /// feedforward_lead_s [s]: eq. 35's thrust direction of each move j taken from the reference acceleration
  /// lead_s after t + jΔt (the caller's Reference::lead_acceleration_mps2); 0: at t + jΔt, the paper.
  S lead_s = S(0);
  bool small_angle = false;  ///< attitude_inversion: small_angle
  bool anti_windup_on_limits = true;
  /// tilt_handling: constrained — the MPC solved as a QP with each move's u^c in the polygon of `faces`
  /// faces (outward unit normals, inradius face_distance) inscribed in the tilt disk, and |Δu^c| ≤ rate_step
  /// per axis between moves (0: no rate limit); docs/CONSTRAINED_MPC.md.
  bool constrained = false;
  /// schedule: spread — the step for instant k + 1 is solved from the state predicted at k and applied at
  /// k + 1, its work spread over the inner updates between (XyMpc::begin_spread, XyMpc::work); false:
  /// immediate, the paper's (the step for k solved and applied at k).
  bool spread = false;
  int faces = 16;
  Vec2<S> normals[QT_CORE_MAX_TILT_FACES];
  S face_distance = S(0);
  S rate_step = S(0);
};

template <class S>
struct OuterResult {
  Vec2<S> u_c = Vec2<S>::Zero(), u_tilde = Vec2<S>::Zero();
  AttitudeSetpoint<S> attitude;
  QpStatus qp_status = QpStatus::optimal;  ///< constrained: how the QP ended (else: the clamped optimum)
  int qp_iterations = 0;
  /// false: the step's result is not finite (e.g. a finite input beyond what the arithmetic holds); the
  /// MPC's state (∫x̃, ∫ỹ, the last command) was left as it was, for the caller to hold (the warm start, a
  /// hint to the QP only, may have moved).
  bool valid = true;
  /// spread: the step for this instant had not ended; the fallback was applied (XyMpc::begin_spread).
  bool late = false;
};

/// The polygon's inradius as the core uses it: in float32 a further 6e-5 (relative) inside the host's,
/// and at least 2.5e-5 (absolute; never more than half the inradius), so that a move the QP accepts within
/// its tolerance (1e-5·(1 + |b| + |z|), under 2.5e-5 for the tilts and moves of a flight) still lies
/// inside the tilt disk and is not clamped again. The absolute floor matters below a limit of about
/// 0.44 rad with 16 faces (inradius·6e-5 < 2.5e-5): at 0.01 rad the relative inset alone left corner
/// moves beyond the disk. It costs the constrained flight 6e-5 of its tilt limit at 0.45 rad:
/// aggressive_circle's position ISE moves by 7e-5.
template <class S> constexpr S polygon_inset() { return S(0); }
template <> constexpr float polygon_inset<float>() { return 6e-5f; }
template <class S> constexpr S polygon_inset_floor() { return S(0); }
template <> constexpr float polygon_inset_floor<float>() { return 2.5e-5f; }

/// schedule: spread. The work units of one step before its QP (XyMpc::work): clearing the Hessian and
/// gradient, one per block row i of H (N2), one per block row's terms of the Hessian and gradient (N2),
/// the weights R and this step's constraints, and the unconstrained solve or the QP's factorisation with
/// a fifth of H⁻¹'s columns, then (the QP) the rest of H⁻¹ in two halves; the fallback's unconstrained
/// solve adds one more. A unit is at most one block row's products or a part of H⁻¹'s columns, and a QP
/// advance at most one pick or one step (a drop's refactorisation split over two advances,
/// DenseQp::form_reduced), so that at N2 = 15, Nu = 5 one unit and the inner law stay within a 1 kHz
/// tick's budget (docs/EMBEDDED.md).
constexpr int spread_setup_units(int n2) { return 2 * n2 + 5; }

/// schedule: spread. The QP's iteration limit in a period of `ticks` inner updates, chosen so that the
/// step always ends before the next MPC instant when every update is called. The instant's own update does
/// no solver work and each later one does at most one unit, so ticks − 1 units are available; a step
/// uses at most spread_setup_units(n2) + 1 (the fallback's solve) plus 2·i + 2 QP advances for i
/// iterations (DenseQp::advance), so i ≤ (ticks − 4 − spread_setup_units(n2)) / 2 fits, capped at
/// immediate's 100. Below 12 (2 × the 2·NU variables of N2 = 6, Nu = 3) the period is too short: export
/// and the double controller refuse it (spread_ticks_ok).
constexpr int spread_qp_iteration_limit(int ticks, int n2) {
  const int fit = (ticks - 4 - spread_setup_units(n2)) / 2;
  return fit < 100 ? fit : 100;
}
constexpr int kSpreadMinQpIterations = 12;
constexpr bool spread_ticks_ok(int ticks, int n2) { return spread_qp_iteration_limit(ticks, n2) >= kSpreadMinQpIterations; }

/// The constrained MPC's constraint normals, the rows a_iᵀ of A in a_iᵀ z ≤ b_i over the moves
/// z = [ũ(0); …; ũ(NU−1)], without A's kRows × 2·NU entries: each row is zero but for one or two entries, and
/// the rows of one face (or one rate row's axis and sign) on the NU moves are the same numbers two columns
/// apart, so row(i) is a window of 2·NU entries onto a short pattern:
///   move j on face f     [0 … 0  n_f  0 … 0]       (2·NU − 2 zeros each side), read from entry 2·NU − 2 − 2j
///   rate, move j, axis c [0 … 0  −s 0 s  0 … 0]    (s = ±1 at entry 2·NU − 1), read from 2·NU − 1 − 2j − c
///                        (move 0: only its s, the −s before the window: the last command is in b)
///   no rate limit        [0 … 0]                   (0 ≤ 1: never violated)
/// The QP reads the same numbers, in the same order, as from the dense A: its results do not change.
template <class S, int NU, int M>
class ConstraintRows {
 public:
  using Row = Eigen::Map<const Eigen::Matrix<S, 1, 2 * NU>>;
  Row row(int i) const { return Row(pattern_ + start_[i]); }

  /// The first faces·NU rows: face f on move j at row j·faces + f; then 4·NU rate rows, for each move j and
  /// axis c the upper (s = +1) then the lower (s = −1) limit; `rate_limit` false: those rows are zeros.
  void set(const Vec2<S> (&normals)[QT_CORE_MAX_TILT_FACES], int faces, bool rate_limit) {
    for (S& v : pattern_) v = S(0);
    for (int f = 0; f < faces; ++f) {
      pattern_[f * kFace + 2 * NU - 2] = normals[f].x();
      pattern_[f * kFace + 2 * NU - 1] = normals[f].y();
    }
    for (int k = 0; k < 2; ++k) {
      const S s = k == 0 ? S(1) : S(-1);
      pattern_[kRate + k * kRateLength + 2 * NU - 1] = s;
      pattern_[kRate + k * kRateLength + 2 * NU - 3] = -s;
    }
    int row = 0;
    for (int j = 0; j < NU; ++j)
      for (int f = 0; f < faces; ++f, ++row) start_[row] = static_cast<uint16_t>(f * kFace + 2 * NU - 2 - 2 * j);
    for (int j = 0; j < NU; ++j)
      for (int c = 0; c < 2; ++c)
        for (int k = 0; k < 2; ++k, ++row)
          start_[row] = static_cast<uint16_t>(rate_limit ? kRate + k * kRateLength + 2 * NU - 1 - 2 * j - c : kZeros);
    for (; row < M; ++row) start_[row] = kZeros;
  }

 private:
  static constexpr int kFace = 4 * NU - 2, kRateLength = 4 * NU - 1;
  static constexpr int kRate = QT_CORE_MAX_TILT_FACES * kFace, kZeros = kRate + 2 * kRateLength;
  static_assert(M <= NU * QT_CORE_MAX_TILT_FACES + 4 * NU, "rows beyond the faces' and the rate limits'");
  S pattern_[kZeros + 2 * NU] = {};
  uint16_t start_[M] = {};
};

/// The unconstrained integral MPC with the tilt clamp (the paper's experiments); its one state is ∫x̃, ∫ỹ.
/// update() allocates nothing and cannot throw.
template <class S, int N2, int NU>
class XyMpc {
  static_assert(NU >= 1 && NU <= N2, "need 1 <= NU <= N2");

 public:
  static constexpr int kRows = NU * QT_CORE_MAX_TILT_FACES + 4 * NU;

  XyMpc() = default;
  explicit XyMpc(const OuterGains<S, N2>& g) : g_(g) {
    const S inset = std::max(g_.face_distance * polygon_inset<S>(), polygon_inset_floor<S>());
    face_distance_ = g_.face_distance - std::min(inset, S(0.5) * g_.face_distance);
    rows_ = NU * g_.faces + 4 * NU;
    A_.set(g_.normals, g_.faces, g_.rate_step > S(0));
  }

  /// error: [x − x_d, ẋ − ẋ_d, y − y_d, ẏ − ẏ_d]; thrust[j] = U1d(t + jΔt); u_d[j] = (u_xd, u_yd) of the
  /// virtual vehicle at t + jΔt (the constrained QP reads j < NU, the clamp only j = 0); yaw's cosine and
  /// sine; `saturated`: the attitude it asked for was not delivered; `u_now`: the vehicle's present thrust
  /// direction (u_x, u_y), which stands for the last command at the first step after a reset, so that the
  /// rate limit holds from the first move on. schedule: immediate (the whole step at this call).
  QT_CORE_NOINLINE OuterResult<S> update(const Eigen::Matrix<S, 4, 1>& error, const S (&thrust)[N2],
                                         const Vec2<S> (&u_d)[NU], S cos_yaw, S sin_yaw, bool saturated,
                                         const Vec2<S>& u_now = Vec2<S>::Zero()) {
    x_ << error[0], error[1], integral_[0], error[2], error[3], integral_[1];
    for (int j = 0; j < N2; ++j) thrust_[j] = thrust[j];
    begin_prediction();
    build_prediction();
    hessian_.setZero();
    gradient_.setZero();
    for (int i = 0; i < N2; ++i) accumulate(i);
    add_weights();
    Solve& w = begin_solve();
    OuterResult<S> out;
    bool tilt_bound = false;
    if (g_.constrained) {
      // After a reset the present direction stands for the last command; committed only with this step.
      const Vec2<S> last = has_previous_ ? previous_ : into_polygon(u_now);
      constraints(u_d, last);
      out.qp_status = w.qp.solve(hessian_, gradient_, A_, w.b, rows_, warm_, n_warm_);
      out.qp_iterations = w.qp.iterations();
      if (out.qp_status == QpStatus::optimal) {
        tilt_bound = keep_warm_start();
        out.u_tilde = w.qp.z().template head<2>();
      } else {
        n_warm_ = 0;
        tilt_bound = true;  // the fallback clamps
      }
    }
    if (!g_.constrained || out.qp_status != QpStatus::optimal) {
      w.llt.compute(hessian_);
      out.u_tilde = (-w.llt.solve(gradient_)).template head<2>();
    }
    out.u_c = out.u_tilde + u_d[0];
    out.attitude = attitude_from_directions(out.u_c.x(), out.u_c.y(), cos_yaw, sin_yaw, g_.sin_max_tilt, g_.small_angle);
    if (!std::isfinite(out.attitude.roll_rad) || !std::isfinite(out.attitude.pitch_rad) || !std::isfinite(error[0]) ||
        !std::isfinite(error[2])) {
      out.valid = false;  // nothing committed
      return out;
    }
    if (g_.constrained) {
      previous_ = into_polygon(out.u_c);  // what was commanded, kept inside the polygon: the next QP is feasible
      has_previous_ = true;
      if (out.qp_status != QpStatus::optimal) out.attitude.clamped = true;
    }
    // Anti-windup: while the tilt limit binds (the clamp scaled the request, or the QP's first move is on
    // the polygon) or the attitude was not delivered, ∫x̃, ∫ỹ integrate conditionally: shrink, never grow.
    integrate(error, saturated || (g_.anti_windup_on_limits && (g_.constrained ? tilt_bound : out.attitude.clamped)));
    return out;
  }

  /// schedule: spread, at MPC instant k. Applies the step solved for k during the last period (its first
  /// move; after a reset, the vehicle's present direction `u_now`; if that step has not ended, the fallback
  /// below), advances ∫x̃, ∫ỹ by Δt·(x̃(k), ỹ(k)), then predicts the error at k + 1 with the MPC's own model
  /// under the move just applied,
  ///   x̂(k+1) = Ā x̃(k) + B̄(k) ũ_a(k),  ũ_a(k) = u^c(k) scaled into the tilt disk − u_d(k)   (eq. 39),
  /// with its integrals the ones just committed, and starts the step for k + 1 from it, which work() does
  /// over the next updates. error, thrust_now = U1d(k), u_d_now = u_d(k): at k; thrust[j] = U1d(k + 1 + j)
  /// and u_d[j] at k + 1 + j: the next step's. The fallback, when the step for k has not ended (an inner
  /// update was not called, or the step's result was not finite): the second move of the step applied at
  /// k − 1 (its plan shifted by one; after that the last command held), with `late` set and ∫x̃, ∫ỹ held
  /// conditionally. The returned result is the applied move's (its QP status and iterations those of the
  /// step that produced it).
  QT_CORE_NOINLINE OuterResult<S> begin_spread(const Eigen::Matrix<S, 4, 1>& error, S thrust_now, const Vec2<S>& u_d_now,
                              const S (&thrust)[N2], const Vec2<S> (&u_d)[NU], S cos_yaw, S sin_yaw, bool saturated,
                              const Vec2<S>& u_now) {
    OuterResult<S> out;
    bool tilt_bound = false;
    if (plan_.ready) {
      out.u_c = plan_.u_c;
      out.qp_status = plan_.qp_status;
      out.qp_iterations = plan_.qp_iterations;
      tilt_bound = plan_.tilt_bound;
    } else if (!has_applied_) {
      out.u_c = u_now;  // the first period after a reset: the vehicle's present direction, held
    } else {
      out.u_c = fallback_;
      out.late = true;
      tilt_bound = true;
    }
    out.u_tilde = out.u_c - u_d_now;
    out.attitude = attitude_from_directions(out.u_c.x(), out.u_c.y(), cos_yaw, sin_yaw, g_.sin_max_tilt, g_.small_angle);
    if (!std::isfinite(out.attitude.roll_rad) || !std::isfinite(out.attitude.pitch_rad) || !std::isfinite(error[0]) ||
        !std::isfinite(error[2]) || !std::isfinite(thrust_now)) {
      out.valid = false;  // nothing committed
      return out;
    }
    if (g_.constrained) {
      previous_ = into_polygon(out.u_c);
      has_previous_ = true;
      if (plan_.ready && plan_.qp_status != QpStatus::optimal) out.attitude.clamped = true;
    }
    if (out.late) out.attitude.clamped = true;
    const Vec6<S> x_now = (Vec6<S>() << error[0], error[1], integral_[0], error[2], error[3], integral_[1]).finished();
    integrate(error, saturated || (g_.anti_windup_on_limits && (g_.constrained ? tilt_bound : out.attitude.clamped)));
    fallback_ = plan_.ready ? plan_.u_c_next : out.u_c;
    has_applied_ = true;
    plan_.ready = false;
    // The move as it flies: scaled into the tilt disk, as attitude_from_directions does.
    Vec2<S> applied = out.u_c;
    const S horizontal = applied.norm();
    if (horizontal > g_.sin_max_tilt) applied *= g_.sin_max_tilt / horizontal;
    x_.noalias() = g_.phi[0] * x_now;
    x_.noalias() += (g_.input_gain * thrust_now) * (g_.columns[0] * (applied - u_d_now));
    x_[2] = integral_[0], x_[5] = integral_[1];
    for (int j = 0; j < N2; ++j) thrust_[j] = thrust[j];
    for (int j = 0; j < NU; ++j) u_d_[j] = u_d[j];
    unit_ = 1;
    return out;
  }

  /// schedule: spread: one unit of the pending step's work (none when it has ended). Returns whether a unit
  /// was done; `units_done()` counts them for a test.
  QT_CORE_NOINLINE bool work() {
    if (unit_ == 0) return false;
    ++units_done_;
    const int u = unit_;
    if (unit_ <= kSetupUnits) ++unit_;  // then the QP's advances, until the step ends
    if (u == 1) {
      begin_prediction();
      hessian_.setZero();
      gradient_.setZero();
    } else if (u <= N2 + 1) {
      // H's block row i: the rows are independent, and H whole is N2 (N2 + 1) / 2 blocks (120 at N2 = 15),
      // too many for one unit; the row's terms below, each at its own unit.
      prediction_row(u - 2);
    } else if (u <= 2 * N2 + 1) {
      accumulate(u - N2 - 2);
    } else if (u == 2 * N2 + 2) {
      add_weights();
      begin_solve();
      if (g_.constrained) constraints(u_d_, previous_);
    } else if (u == 2 * N2 + 3) {
      Solve& w = work_.solve;
      if (!g_.constrained) {
        w.llt.compute(hessian_);
        moves_ = -w.llt.solve(gradient_);
        end_step(QpStatus::optimal, false);
      } else {
        w.qp.max_iterations = qp_iteration_limit_;
        if (!w.qp.begin_factor(hessian_, gradient_)) unit_ = kSetupUnits + 1;  // not convex: the QP's advance ends it
        else w.qp.begin_inverse(0, kInverseFirst);
      }
    } else if (u == 2 * N2 + 4) {
      work_.solve.qp.begin_inverse(kInverseFirst, kInverseSecond);
    } else if (u == kSetupUnits) {
      work_.solve.qp.begin_inverse(kInverseSecond, 2 * NU);  // and the unconstrained minimiser from H⁻¹
    } else if (u == kFallbackUnit) {
      Solve& w = work_.solve;
      w.llt.compute(hessian_);
      moves_ = -w.llt.solve(gradient_);
      end_step(w.qp.status(), true);
    } else {
      Solve& w = work_.solve;
      if (!w.qp.finished()) ++qp_advances_;
      if (w.qp.advance(A_, w.b, rows_, warm_, n_warm_)) {
        if (w.qp.status() == QpStatus::optimal) {
          moves_ = w.qp.z();
          end_step(QpStatus::optimal, keep_warm_start());
        } else {
          n_warm_ = 0;
          unit_ = kFallbackUnit;  // the clamped unconstrained optimum, at the next unit
        }
      }
    }
    return true;
  }
  /// schedule: spread, the QP's iteration limit for `ticks` inner updates per MPC period.
  void set_spread_ticks(int ticks) { qp_iteration_limit_ = spread_qp_iteration_limit(ticks, N2); }
  /// schedule: spread: whether the pending step has ended (its result waits for the next instant).
  bool step_pending() const { return unit_ != 0; }
  long units_done() const { return units_done_; }
  /// schedule: spread: the QP advances that did work, over every step so far (a test's measure of the work per update).
  long qp_advances() const { return qp_advances_; }

  /// Whether the next update reads `u_now`: the constrained loop's first step after a reset, or, spread,
  /// the first instant after a reset.
  bool needs_present_direction() const { return g_.spread ? !has_applied_ : g_.constrained && !has_previous_; }
  bool spread() const { return g_.spread; }

  void reset() {
    integral_.setZero();
    has_previous_ = false;
    n_warm_ = 0;
    plan_ = Plan{};
    has_applied_ = false;
    unit_ = 0;
  }
  const Vec2<S>& integral() const { return integral_; }

  /// schedule: spread: the step solved for the next instant (its first move u^c and second), once ended.
  struct Plan {
    Vec2<S> u_c = Vec2<S>::Zero(), u_c_next = Vec2<S>::Zero();
    QpStatus qp_status = QpStatus::optimal;
    int qp_iterations = 0;
    bool tilt_bound = false, ready = false;
  };
  const Plan& plan() const { return plan_; }

  /// The state an update changes (the warm start aside, a hint only), for a caller that must undo a step;
  /// spread: an undone instant also discards the step it started (the next update starts it again).
  struct State {
    Vec2<S> integral, previous, fallback;
    bool has_previous, has_applied;
    Plan plan;
  };
  State state() const { return {integral_, previous_, fallback_, has_previous_, has_applied_, plan_}; }
  void restore(const State& s) {
    integral_ = s.integral, previous_ = s.previous, has_previous_ = s.has_previous;
    fallback_ = s.fallback, has_applied_ = s.has_applied, plan_ = s.plan;
    unit_ = 0;
  }

 private:
  static constexpr int kFallbackUnit = 1000;
  static constexpr int kSetupUnits = spread_setup_units(N2);  ///< the last, H⁻¹'s last columns
  /// H⁻¹'s 2·NU columns over three units: a fifth with the factorisation, then the rest in halves, the
  /// second with the unconstrained minimiser H⁻¹g (at N2 = 15, Nu = 5: 2, 4 and 4 columns; measured, the
  /// factorisation costs about two columns and H⁻¹g about a half).
  static constexpr int kInverseFirst = 2 * NU / 5;
  static constexpr int kInverseSecond = kInverseFirst + (2 * NU - kInverseFirst) / 2;
  /// H of eq. 44 for the thrusts thrust_[j] = U1d(l).
  void build_prediction() {
    for (int i = 0; i < N2; ++i) prediction_row(i);
  }
  /// Block row i of H (rows 6i … 6i + 5): the moves l ≤ i, the last one held from Nu − 1 on.
  void prediction_row(int i) {
    Eigen::Matrix<S, 6 * N2, 2 * NU>& H = work_.prediction.H;
    H.template middleRows<6>(6 * i).setZero();
    for (int l = 0; l <= i; ++l) {
      const int j = l < NU - 1 ? l : NU - 1;
      H.template block<6, 2>(6 * i, 2 * j) += (g_.input_gain * thrust_[l]) * g_.columns[i - l];
    }
  }
  /// Block row i of Hᵀ Q̄ H and Hᵀ Q̄ Φ x̃ (eq. 45), added into hessian_ and gradient_ (instance storage:
  /// the products' temporaries stay off the stack).
  /// The products are written as loops: Eigen's product of a block of the (6·N2 × 2·NU) H takes a blocked
  /// path whose buffers sit on the stack (664 B at N2 = 15, Nu = 5, more than the rest of the step).
  void accumulate(int i) {
    Prediction& w = work_.prediction;
    if (i < N2 - 1) w.qh.noalias() = g_.Q_diag.asDiagonal() * w.H.template middleRows<6>(6 * i);
    else w.qh.noalias() = g_.terminal * w.H.template middleRows<6>(6 * i);
    // Hᵢᵀ Q Hᵢ is symmetric: its upper triangle, mirrored (half the products of the whole).
    for (int c = 0; c < 2 * NU; ++c)
      for (int r = 0; r <= c; ++r) {
        S sum = S(0);
        for (int k = 0; k < 6; ++k) sum += w.H(6 * i + k, r) * w.qh(k, c);
        hessian_(r, c) += sum;
        if (r != c) hessian_(c, r) += sum;
      }
    w.px.noalias() = g_.phi[i] * x_;
    for (int r = 0; r < 2 * NU; ++r) {
      S sum = S(0);
      for (int k = 0; k < 6; ++k) sum += w.qh(k, r) * w.px[k];
      gradient_[r] += sum;
    }
  }
  void add_weights() {
    for (int j = 0; j < NU; ++j)
      for (int c = 0; c < 2; ++c) hessian_(2 * j + c, 2 * j + c) += g_.R_diag[c];
  }
  /// Keeps the QP's active set as the next warm start; returns whether the first move is held back (a face
  /// of move 0's polygon, or one of its four rate rows).
  bool keep_warm_start() {
    bool tilt_bound = false;
    const DenseQp<S, 2 * NU, kRows>& qp = work_.solve.qp;
    n_warm_ = qp.active_count();
    for (int k = 0; k < n_warm_; ++k) {
      warm_[k] = qp.active()[k];
      tilt_bound |= warm_[k] < g_.faces ||
                    (g_.rate_step > S(0) && warm_[k] >= NU * g_.faces && warm_[k] < NU * g_.faces + 4);
    }
    return tilt_bound;
  }
  /// spread: the step's moves_ become the plan for the next instant (a result that is not finite leaves
  /// no plan: the instant falls back).
  void end_step(QpStatus status, bool tilt_bound) {
    unit_ = 0;
    plan_.u_c = moves_.template head<2>() + u_d_[0];
    plan_.u_c_next = NU > 1 ? Vec2<S>(moves_.template segment<2>(NU > 1 ? 2 : 0) + u_d_[NU > 1 ? 1 : 0]) : plan_.u_c;
    plan_.qp_status = status;
    plan_.qp_iterations = g_.constrained ? work_.solve.qp.iterations() : 0;
    plan_.tilt_bound = status != QpStatus::optimal || tilt_bound;
    plan_.ready = std::isfinite(plan_.u_c.x()) && std::isfinite(plan_.u_c.y()) && std::isfinite(plan_.u_c_next.x()) &&
                  std::isfinite(plan_.u_c_next.y());
  }
  void integrate(const Eigen::Matrix<S, 4, 1>& error, bool hold) {
    for (int c = 0; c < 2; ++c) {
      const S next = integral_[c] + g_.dt_s * error[2 * c];
      if (!hold || std::abs(next) <= std::abs(integral_[c])) integral_[c] = next;
    }
  }

  /// u scaled onto the tilt polygon if it lies beyond it (MoveConstraints::commanded on the host).
  Vec2<S> into_polygon(const Vec2<S>& u) const {
    S reach = -std::numeric_limits<S>::infinity();
    for (int i = 0; i < g_.faces; ++i) reach = std::max(reach, g_.normals[i].dot(u));
    return reach > face_distance_ ? Vec2<S>(u * (face_distance_ / reach)) : u;
  }

  /// This step's right-hand sides, with `last` the last command (or the present direction after a reset).
  void constraints(const Vec2<S> (&u_d)[NU], const Vec2<S>& last) {
    Eigen::Matrix<S, kRows, 1>& b = work_.solve.b;
    int row = 0;
    for (int j = 0; j < NU; ++j)
      for (int i = 0; i < g_.faces; ++i, ++row) b[row] = face_distance_ - g_.normals[i].dot(u_d[j]);
    if (!(g_.rate_step > S(0))) {
      for (; row < rows_; ++row) b[row] = S(1);  // the rate rows' zeros: 0 ≤ 1, never violated
      return;
    }
    for (int j = 0; j < NU; ++j)
      for (int c = 0; c < 2; ++c)
        for (int sign = 1; sign >= -1; sign -= 2, ++row) {
          const S before = j > 0 ? u_d[j - 1][c] : last[c];
          b[row] = g_.rate_step - S(sign) * (u_d[j][c] - before);
        }
  }

  /// The step's working memory, in the instance (a flight stack's task has little stack), in two phases
  /// that are never live at once and so share their bytes: the prediction (H of eq. 44 and the products of
  /// its block rows) until the Hessian and gradient are summed, then the solve (the QP, its right-hand sides
  /// and the unconstrained minimiser's Cholesky factor) until the step ends. Each phase starts by
  /// constructing its member (the other's bytes are dead from then on; nothing in either outlives its step).
  struct Prediction {
    Eigen::Matrix<S, 6 * N2, 2 * NU> H;
    Eigen::Matrix<S, 6, 2 * NU> qh;
    Vec6<S> px;
  };
  struct Solve {
    DenseQp<S, 2 * NU, kRows> qp;
    Eigen::Matrix<S, kRows, 1> b;
    Eigen::LLT<Eigen::Matrix<S, 2 * NU, 2 * NU>> llt;
  };
  union Work {
    Work() : prediction() {}
    ~Work() {}
    Prediction prediction;
    Solve solve;
  };
  void begin_prediction() { new (&work_.prediction) Prediction; }
  Solve& begin_solve() { return *new (&work_.solve) Solve; }

  OuterGains<S, N2> g_;
  // The step's working memory, in the instance (a flight stack's task has little stack).
  Work work_;
  Eigen::Matrix<S, 2 * NU, 2 * NU> hessian_;
  Eigen::Matrix<S, 2 * NU, 1> gradient_, moves_;
  Vec6<S> x_ = Vec6<S>::Zero();
  S thrust_[N2] = {};
  Vec2<S> integral_ = Vec2<S>::Zero();
  // schedule: spread
  Vec2<S> u_d_[NU];
  Plan plan_;
  Vec2<S> fallback_ = Vec2<S>::Zero();
  bool has_applied_ = false;
  int unit_ = 0;  ///< the next unit of the pending step's work (0: none pending)
  int qp_iteration_limit_ = 100;
  long units_done_ = 0, qp_advances_ = 0;
  // constrained mode
  S face_distance_ = S(0);
  int rows_ = 0;
  ConstraintRows<S, NU, kRows> A_;
  int warm_[2 * NU] = {};
  int n_warm_ = 0;
  Vec2<S> previous_ = Vec2<S>::Zero();
  bool has_previous_ = false;
};

}  // namespace qt_core
