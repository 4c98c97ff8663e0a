#pragma once
// The dense strictly convex QP of the constrained outer loop, sized at compile time:
//
//   minimise ½ zᵀ H z + gᵀ z   subject to   a_iᵀ z ≤ b_i, i < m ≤ M,   H symmetric positive definite, z ∈ R^N.
//
// Goldfarb & Idnani's dual active-set method (Mathematical Programming 27:1–33, 1983), as the host's
// src/math/dense_qp.cpp implements it, in fixed-size storage: it starts at the unconstrained minimiser,
// adds the most violated constraint (warm-start candidates first), drops an active one whose multiplier
// would turn negative, and keeps the Cholesky factor of NᵀH⁻¹N of the active normals, appending a row per
// addition and refactoring after a drop. No heap, no exceptions; the iteration count is bounded.
// The constraints' A is any type whose row(i) is an Eigen row vector of N entries (a dense row-major matrix,
// or the outer loop's windows onto its few patterns, qt_core::ConstraintRows): the solver reads A a row at a
// time and holds no copy of it.
#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace qt_core {

enum class QpStatus : int { optimal = 0, infeasible = 1, iteration_limit = 2, not_convex = 3 };

/// A constraint counts as violated beyond tol·(1 + |b_i| + ‖a_i‖∞‖z‖∞): the host's 1e-10 in double; in
/// float32 1e-5 (84 units of its roundoff: a residual at a degenerate vertex is rounding amplified by the
/// conditioning of NᵀH⁻¹N, as in double), which the outer loop's polygon inset (qt_core/outer.hpp) absorbs.
template <class S> constexpr S qp_feasibility_tolerance() { return S(1e-10); }
template <> constexpr float qp_feasibility_tolerance<float>() { return 1e-5f; }


template <class S, int N, int M>
class DenseQp {
 public:
  using MatN = Eigen::Matrix<S, N, N>;
  using VecN = Eigen::Matrix<S, N, 1>;
  using VecM = Eigen::Matrix<S, M, 1>;

  int max_iterations = 100;
  S feasibility_tol = qp_feasibility_tolerance<S>();

  /// Solves with the first m rows of A, b. `warm`: up to `n_warm` constraint indices to try first.
  template <class Rows>
  QpStatus solve(const MatN& H, const VecN& g, const Rows& A, const VecM& b, int m, const int* warm, int n_warm) {
    begin(H, g);
    while (!advance(A, b, m, warm, n_warm)) {
    }
    return status_;
  }

  /// The resumable form of solve(), for a caller that spreads a solve over several calls: begin() factors H
  /// and starts at the unconstrained minimiser; each advance() then does one unit of work, either a pick
  /// (the warm candidates and one scan of the m rows for the most violated constraint) or one step towards
  /// adding the picked constraint (a partial step that drops an active one, or the full step that adds
  /// it), and returns true once the solve has ended (status()). A solve of i iterations (steps that moved)
  /// ends within 2·i + 2 advances: picks ≤ additions + 1 ≤ i + 1, and steps ≤ i + 1 (the last may stop at
  /// the iteration limit or find the problem infeasible without moving). A, b and warm must be the same
  /// at every advance of one solve.
  void begin(const MatN& H, const VecN& g) {
    if (!begin_factor(H, g)) return;
    begin_inverse(0, N);
  }
  /// begin() in parts, for a caller that spreads it: begin_factor() factors H (false: not convex, the solve
  /// has ended), then begin_inverse(c0, c1) computes H⁻¹'s columns c0 … c1 − 1; the call that reaches
  /// column N also starts at the unconstrained minimiser. Called in order over 0 … N, it is begin().
  bool begin_factor(const MatN& H, const VecN& g) {
    iterations_ = 0;
    q_ = 0;
    for (int i = 0; i < M; ++i) is_active_[i] = false;
    factored_ = 0;
    formed_ = -1;
    warm_next_ = 0;
    picked_ = -1;
    finished_ = false;
    status_ = QpStatus::optimal;
    g_ = g;
    factor_ = H;
    if (!cholesky(factor_, N)) {
      finish(QpStatus::not_convex);
      return false;
    }
    return true;
  }
  void begin_inverse(int c0, int c1) {
    for (int c = c0; c < c1; ++c) {
      VecN w = VecN::Zero();
      w[c] = S(1);
      forward(factor_, N, w);
      backward(factor_, N, w);
      h_inverse_.col(c) = w;
    }
    if (c1 == N) z_ = -(h_inverse_ * g_);
  }

  template <class Rows>
  bool advance(const Rows& A, const VecM& b, int m, const int* warm, int n_warm) {
    if (finished_) return true;
    if (picked_ < 0) return pick(A, b, m, warm, n_warm);
    const int p = picked_;
    const S inf = std::numeric_limits<S>::infinity();
    if (iterations_ >= max_iterations || !directions()) {
      fallback();
      return finish(QpStatus::iteration_limit);
    }
    S t1 = inf;
    int k = -1;
    for (int j = 0; j < q_; ++j)
      if (step_r_[j] > S(0)) {
        const S ratio = lambda_[j] / step_r_[j];
        if (ratio < t1) t1 = ratio, k = j;
      }
    const S zn = -A.row(p).dot(step_z_);
    const S t2 = q_ < N && zn > S(1e-12) * np_hinv_np_ ? (A.row(p).dot(z_) - b[p]) / zn : inf;
    if (t1 == inf && t2 == inf) return finish(QpStatus::infeasible);
    ++iterations_;
    const S t = t1 < t2 ? t1 : t2;
    if (t2 < inf) z_ += t * step_z_;
    for (int j = 0; j < q_; ++j) lambda_[j] -= t * step_r_[j];
    u_plus_ += t;
    if (t2 <= t1) {
      normals_.col(q_) = -A.row(p).transpose();
      append(np_hinv_np_);
      active_[q_] = p;
      lambda_[q_] = u_plus_;
      ++q_;
      is_active_[p] = true;
      picked_ = -1;  // the next advance picks again
      return false;
    }
    is_active_[active_[k]] = false;
    for (int j = k; j + 1 < q_; ++j) {
      normals_.col(j) = normals_.col(j + 1);
      g_active_.col(j) = g_active_.col(j + 1);
      active_[j] = active_[j + 1];
      lambda_[j] = lambda_[j + 1];
    }
    --q_;
    // The reduced matrix of the remaining ones is formed here and factored at the next advance: the two
    // halves of the refactorisation in two advances, so that neither carries both (docs/EMBEDDED.md).
    form_reduced();
    return false;
  }

  bool finished() const { return finished_; }
  QpStatus status() const { return status_; }

  const VecN& z() const { return z_; }
  int active_count() const { return q_; }
  const int* active() const { return active_; }
  int iterations() const { return iterations_; }

 private:
  static bool cholesky(MatN& a, int q) {
    for (int j = 0; j < q; ++j) {
      S d = a(j, j);
      for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
      if (!(d > S(0))) return false;
      const S l = std::sqrt(d);
      a(j, j) = l;
      for (int i = j + 1; i < q; ++i) {
        S v = a(i, j);
        for (int k = 0; k < j; ++k) v -= a(i, k) * a(j, k);
        a(i, j) = v / l;
      }
    }
    return true;
  }
  static void forward(const MatN& l, int q, VecN& v) {
    for (int i = 0; i < q; ++i) {
      S s = v[i];
      for (int k = 0; k < i; ++k) s -= l(i, k) * v[k];
      v[i] = s / l(i, i);
    }
  }
  static void backward(const MatN& l, int q, VecN& v) {
    for (int i = q - 1; i >= 0; --i) {
      S s = v[i];
      for (int k = i + 1; k < q; ++k) s -= l(k, i) * v[k];
      v[i] = s / l(i, i);
    }
  }
  /// The primal step z = H⁻¹n_p − H⁻¹N r and the dual one r = (NᵀH⁻¹N)⁻¹NᵀH⁻¹n_p for the q_ active ones.
  bool directions() {
    step_z_ = h_np_;
    if (q_ == 0) {
      factored_ = 0;
      return true;
    }
    if (factored_ != q_) {
      if (formed_ != q_) form_reduced();
      formed_ = -1;
      if (!cholesky(reduced_, q_)) return false;
      factored_ = q_;
    }
    for (int j = 0; j < q_; ++j) step_r_[j] = normals_.col(j).dot(h_np_);
    forward(reduced_, q_, step_r_);
    forward_ = step_r_;
    backward(reduced_, q_, step_r_);
    for (int j = 0; j < q_; ++j) step_z_ -= step_r_[j] * g_active_.col(j);
    return true;
  }
  /// NᵀH⁻¹N of the q_ active normals into reduced_'s lower triangle, the part cholesky() reads; the
  /// columns of g_active_ = H⁻¹N are kept with the active set (appended as h_np_, moved on a drop: the
  /// same numbers H⁻¹n_j would give again, as −(H⁻¹a) and H⁻¹(−a) are the same in IEEE arithmetic).
  void form_reduced() {
    for (int j = 0; j < q_; ++j)
      for (int i = j; i < q_; ++i) reduced_(i, j) = normals_.col(i).dot(g_active_.col(j));
    factored_ = -1;
    formed_ = q_;
  }
  void append(S np_hinv_np) {
    g_active_.col(q_) = h_np_;
    if (factored_ != q_) {
      factored_ = formed_ = -1;
      return;
    }
    S l2 = S(0);
    for (int j = 0; j < q_; ++j) l2 += forward_[j] * forward_[j];
    const S d2 = np_hinv_np - l2;
    if (!(d2 > S(0))) {
      factored_ = formed_ = -1;
      return;
    }
    for (int j = 0; j < q_; ++j) reduced_(q_, j) = forward_[j];
    reduced_(q_, q_) = std::sqrt(d2);
    factored_ = q_ + 1;
  }
  /// One pick: the warm candidates first, then the most violated of the m rows; none: optimal.
  template <class Rows>
  bool pick(const Rows& A, const VecM& b, int m, const int* warm, int n_warm) {
    const S z_norm = z_.cwiseAbs().maxCoeff();
    auto tolerance = [&](int i) {
      return feasibility_tol * (S(1) + std::abs(b[i]) + A.row(i).cwiseAbs().maxCoeff() * z_norm);
    };
    int p = -1;
    while (warm && warm_next_ < n_warm) {
      const int c = warm[warm_next_++];
      if (c < 0 || c >= m || is_active_[c]) continue;
      const S v = A.row(c).dot(z_) - b[c];
      if (v > S(0) && v > tolerance(c)) {
        p = c;
        break;
      }
    }
    if (p < 0) {
      S worst = S(0);
      for (int i = 0; i < m; ++i) {
        if (is_active_[i]) continue;
        const S v = A.row(i).dot(z_) - b[i];
        if (v > worst && v > tolerance(i)) worst = v, p = i;
      }
    }
    if (p < 0) return finish(QpStatus::optimal);
    picked_ = p;
    u_plus_ = S(0);
    h_np_ = -(h_inverse_ * A.row(p).transpose());
    np_hinv_np_ = -A.row(p).dot(h_np_);
    return false;
  }
  bool finish(QpStatus s) {
    status_ = s;
    finished_ = true;
    return true;
  }
  void fallback() {
    z_ = -(h_inverse_ * g_);
    q_ = 0;
  }

  MatN factor_, h_inverse_, normals_, g_active_, reduced_;
  VecN z_, step_z_, step_r_, h_np_, forward_, g_;
  S u_plus_ = S(0), np_hinv_np_ = S(0);
  int picked_ = -1, warm_next_ = 0;
  bool finished_ = true;
  QpStatus status_ = QpStatus::optimal;
  // Set by begin_factor() (is_active_) or as each constraint is added (lambda_, active_), before they are
  // read: left unset at construction, which the outer loop does at every step (XyMpc::begin_solve).
  S lambda_[N];
  int active_[N];
  bool is_active_[M];
  /// factored_: the active count reduced_ holds the Cholesky factor for (−1: none); formed_: the count
  /// whose NᵀH⁻¹N reduced_ holds unfactored (−1: none).
  int q_ = 0, factored_ = 0, formed_ = -1, iterations_ = 0;
};

}  // namespace qt_core
