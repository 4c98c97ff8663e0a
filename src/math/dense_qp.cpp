#include "math/dense_qp.hpp"

#include <cmath>
#include <limits>

namespace quadtrack {

const char* to_string(QpStatus s) {
  switch (s) {
    case QpStatus::optimal: return "optimal";
    case QpStatus::infeasible: return "infeasible";
    case QpStatus::iteration_limit: return "iteration_limit";
    case QpStatus::not_convex: return "not_convex";
  }
  return "?";
}

namespace {

/// In-place Cholesky factor (lower) of the leading q × q block of a, and the reciprocals of its diagonal
/// in inv_diag (the solves multiply by them: a division costs as much as a dozen multiplications);
/// false if not positive definite.
bool cholesky_leading(Eigen::MatrixXd& a, int q, Eigen::VectorXd& inv_diag) {
  for (int j = 0; j < q; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
    if (!(d > 0.0)) return false;
    const double l = std::sqrt(d);
    a(j, j) = l;
    inv_diag[j] = 1.0 / l;
    for (int i = j + 1; i < q; ++i) {
      double v = a(i, j);
      for (int k = 0; k < j; ++k) v -= a(i, k) * a(j, k);
      a(i, j) = v / l;
    }
  }
  return true;
}

/// v ← L⁻¹ v and v ← L⁻ᵀ v in place with the factor of cholesky_leading; both: (L Lᵀ)⁻¹ v.
void forward_leading(const Eigen::MatrixXd& l, const Eigen::VectorXd& inv_diag, int q, Eigen::VectorXd& v) {
  for (int i = 0; i < q; ++i) {
    double s = v[i];
    for (int k = 0; k < i; ++k) s -= l(i, k) * v[k];
    v[i] = s * inv_diag[i];
  }
}
void backward_leading(const Eigen::MatrixXd& l, const Eigen::VectorXd& inv_diag, int q, Eigen::VectorXd& v) {
  for (int i = q - 1; i >= 0; --i) {
    double s = v[i];
    for (int k = i + 1; k < q; ++k) s -= l(k, i) * v[k];
    v[i] = s * inv_diag[i];
  }
}

void forward_divide(const Eigen::MatrixXd& l, int q, Eigen::VectorXd& v) {
  for (int i = 0; i < q; ++i) {
    double s = v[i];
    for (int k = 0; k < i; ++k) s -= l(i, k) * v[k];
    v[i] = s / l(i, i);
  }
}
void backward_divide(const Eigen::MatrixXd& l, int q, Eigen::VectorXd& v) {
  for (int i = q - 1; i >= 0; --i) {
    double s = v[i];
    for (int k = i + 1; k < q; ++k) s -= l(k, i) * v[k];
    v[i] = s / l(i, i);
  }
}

}  // namespace

void DenseQp::reserve(int n, int m) {
  n_ = n;
  m_ = m;
  factor_.setZero(n, n);
  h_inverse_.setZero(n, n);
  normals_.setZero(n, n);
  g_active_.setZero(n, n);
  reduced_.setZero(n, n);
  z_.setZero(n);
  step_z_.setZero(n);
  step_r_.setZero(n);
  h_np_.setZero(n);
  forward_.setZero(n);
  factor_inv_diag_.setZero(n);
  reduced_inv_diag_.setZero(n);
  w_.setZero(n);
  lambda_all_.setZero(m);
  residual_.setZero(m);
  active_.reserve(static_cast<std::size_t>(n));
  lambda_.reserve(static_cast<std::size_t>(n));
  is_active_.assign(static_cast<std::size_t>(m), 0);
}

// Adding constraint p (GI form n_pᵀz ≥ d_p with n_p = −a_p) to the q active ones N: the primal step
// direction z = H⁻¹n_p − H⁻¹N (NᵀH⁻¹N)⁻¹ NᵀH⁻¹n_p, and the dual one r = (NᵀH⁻¹N)⁻¹ NᵀH⁻¹n_p.
// Here n_p is passed through h_np_ = H⁻¹n_p. False if NᵀH⁻¹N is numerically singular.
//
// The factor L Lᵀ = NᵀH⁻¹N is kept from one iteration to the next: adding a constraint appends a row,
// [L 0; lᵀ δ] with l = L⁻¹NᵀH⁻¹n_p (the forward half of the solve for r, computed here anyway) and
// δ² = n_pᵀH⁻¹n_p − lᵀl (= n_pᵀ z, positive whenever a full step added p), so an addition costs
// O(n q) instead of the O(n² q + q³) of a refactorisation. A drop refactors from the remaining normals
// (drops are rare once warm-started).
bool DenseQp::reduced_directions(int q) {
  step_z_ = h_np_;
  if (q == 0) {
    factored_ = 0;
    return true;
  }
  auto N = normals_.leftCols(q);
  auto G = g_active_.leftCols(q);
  if (factored_ != q) {
    G = h_inverse_.lazyProduct(N);
    reduced_.topLeftCorner(q, q) = N.transpose().lazyProduct(G);
    if (!cholesky_leading(reduced_, q, reduced_inv_diag_)) return false;
    factored_ = q;
  }
  for (int j = 0; j < q; ++j) step_r_[j] = N.col(j).dot(h_np_);
  // (Divisions here, not the reciprocals: at a degenerate vertex NᵀH⁻¹N is ill-conditioned, and the
  // extra rounding of a reciprocal was seen to cost three digits of feasibility there; q is small.)
  forward_divide(reduced_, q, step_r_);
  forward_ = step_r_.head(q);  // l, for appending p's row to the factor if p is added
  backward_divide(reduced_, q, step_r_);
  for (int j = 0; j < q; ++j) step_z_ -= step_r_[j] * G.col(j);
  return true;
}

void DenseQp::append_to_factor(int q, double np_hinv_np) {
  // q active constraints before p, factor valid for them (reduced_directions ran for q).
  g_active_.col(q) = h_np_;  // H⁻¹ n_p
  if (factored_ != q) {
    factored_ = -1;
    return;
  }
  const double l2 = q > 0 ? forward_.head(q).squaredNorm() : 0.0;
  const double d2 = np_hinv_np - l2;
  if (!(d2 > 0.0)) {  // rounding: refactor from scratch at the next step
    factored_ = -1;
    return;
  }
  for (int j = 0; j < q; ++j) reduced_(q, j) = forward_[j];
  reduced_(q, q) = std::sqrt(d2);
  reduced_inv_diag_[q] = 1.0 / reduced_(q, q);
  factored_ = q + 1;
}

QpResult DenseQp::solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                        const Eigen::VectorXd& b, const std::vector<int>* warm_active) {
  const int n = static_cast<int>(H.rows()), m = static_cast<int>(A.rows());
  if (n != n_ || m != m_) reserve(n, m);  // the MPC's sizes never change: this allocates once
  QpResult res;
  active_.clear();
  lambda_.clear();
  std::fill(is_active_.begin(), is_active_.end(), 0);
  lambda_all_.setZero();
  factored_ = 0;

  factor_ = H;
  if (!cholesky_leading(factor_, n, factor_inv_diag_)) {
    res.status = QpStatus::not_convex;
    return res;
  }
  for (int c = 0; c < n; ++c) {  // H⁻¹, column by column
    w_.setZero();
    w_[c] = 1.0;
    forward_leading(factor_, factor_inv_diag_, n, w_);
    backward_leading(factor_, factor_inv_diag_, n, w_);
    h_inverse_.col(c) = w_;
  }
  z_.noalias() = -(h_inverse_.lazyProduct(g));

  auto violation = [&](int i) { return A.row(i).dot(z_) - b[i]; };  // > 0: violated
  // Rounding in a_iᵀz grows with |a_i|·|z|: a violation below that scale is not one (at a degenerate
  // vertex more constraints are tight than there are variables, and their residuals are all rounding).
  // (‖a_i‖∞ is taken when needed: only rows with a positive residual are ever tested against it.)
  double z_norm = 0.0;
  auto tolerance = [&](int i) {
    return feasibility_tol * (1.0 + std::abs(b[i]) + A.row(i).cwiseAbs().maxCoeff() * z_norm);
  };
  std::size_t warm_next = 0;
  const double inf = std::numeric_limits<double>::infinity();

  auto unconstrained_fallback = [&](QpStatus s) {
    z_.noalias() = -(h_inverse_.lazyProduct(g));
    active_.clear();
    lambda_.clear();
    res.status = s;
  };

  for (;;) {
    // The constraint to add: the next violated one of the warm start, else the most violated.
    z_norm = z_.lpNorm<Eigen::Infinity>();
    int p = -1;
    while (warm_active && warm_next < warm_active->size()) {
      const int c = (*warm_active)[warm_next++];
      if (c < 0 || c >= m || is_active_[static_cast<std::size_t>(c)]) continue;
      const double v = violation(c);
      if (v > 0.0 && v > tolerance(c)) {
        p = c;
        break;
      }
    }
    if (p < 0) {
      residual_.noalias() = A * z_;  // every a_iᵀz at once (A is column-major: one pass)
      residual_ -= b;
      double worst = 0.0;
      for (int i = 0; i < m; ++i) {
        if (is_active_[static_cast<std::size_t>(i)]) continue;
        const double v = residual_[i];
        if (v > worst && v > tolerance(i)) worst = v, p = i;
      }
    }
    if (p < 0) break;  // every constraint holds: optimal

    double u_plus = 0.0;  // the multiplier of p as it is added
    h_np_.noalias() = -(h_inverse_.lazyProduct(A.row(p).transpose()));  // H⁻¹ n_p, n_p = −a_p
    const double np_hinv_np = -A.row(p).dot(h_np_);                      // n_pᵀ H⁻¹ n_p > 0
    for (;;) {
      if (res.iterations >= max_iterations) {
        unconstrained_fallback(QpStatus::iteration_limit);
        return res;
      }
      const int q = static_cast<int>(active_.size());
      if (!reduced_directions(q)) {  // the active normals became numerically dependent
        unconstrained_fallback(QpStatus::iteration_limit);
        return res;
      }
      // Partial (dual) step: the largest t keeping every active multiplier ≥ 0.
      double t1 = inf;
      int k = -1;
      for (int j = 0; j < q; ++j) {
        if (step_r_[j] > 0.0) {
          const double ratio = lambda_[static_cast<std::size_t>(j)] / step_r_[j];
          if (ratio < t1) t1 = ratio, k = j;
        }
      }
      // Full (primal) step: the t that makes constraint p active, unless n_p lies in the span of the
      // active normals (z = 0: then only a dual step can make room for it).
      const double zn = -A.row(p).dot(step_z_);  // zᵀ n_p = n_pᵀ H_r n_p ≥ 0
      // (With n active normals they span everything: n_p is dependent whatever rounding leaves in z.)
      const double t2 = q < n && zn > 1e-12 * np_hinv_np ? violation(p) / zn : inf;
      if (t1 == inf && t2 == inf) {
        res.status = QpStatus::infeasible;
        return res;
      }
      ++res.iterations;
      const double t = std::min(t1, t2);
      if (t2 < inf) z_ += t * step_z_;
      for (int j = 0; j < q; ++j) lambda_[static_cast<std::size_t>(j)] -= t * step_r_[j];
      u_plus += t;
      if (t2 <= t1) {  // p is now active
        normals_.col(q) = -A.row(p).transpose();
        append_to_factor(q, np_hinv_np);
        active_.push_back(p);
        lambda_.push_back(u_plus);
        is_active_[static_cast<std::size_t>(p)] = 1;
        break;
      }
      // Drop constraint k (its multiplier reached 0) and try p again from here.
      is_active_[static_cast<std::size_t>(active_[static_cast<std::size_t>(k)])] = 0;
      for (int j = k; j + 1 < q; ++j) normals_.col(j) = normals_.col(j + 1);
      factored_ = -1;  // refactor from the remaining normals
      active_.erase(active_.begin() + k);
      lambda_.erase(lambda_.begin() + k);
    }
  }
  for (std::size_t j = 0; j < active_.size(); ++j) lambda_all_[active_[j]] = lambda_[j];
  res.status = QpStatus::optimal;
  h_np_.noalias() = H.lazyProduct(z_);
  res.objective = 0.5 * z_.dot(h_np_) + g.dot(z_);
  return res;
}

}  // namespace quadtrack
