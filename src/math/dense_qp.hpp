#pragma once
// A small dense strictly convex QP solver, for the constrained outer-loop MPC (tens of variables at most):
//
//   minimise ½ zᵀ H z + gᵀ z   subject to   A z ≤ b,        H symmetric positive definite.
//
// The dual active-set method of Goldfarb & Idnani (D. Goldfarb, A. Idnani, "A numerically stable dual
// method for solving strictly convex quadratic programs", Mathematical Programming 27:1–33, 1983). It
// starts from the unconstrained minimiser −H⁻¹g, which is dual feasible, and adds the most violated
// constraint one at a time, dropping active constraints whose multiplier would turn negative, so every
// iterate is optimal for the constraints it has made active. The active normals stay linearly independent
// (a constraint is only added along a primal direction it is not already fixed by), which is what makes
// degenerate and redundant constraint sets safe. A constraint that can be added neither by a primal nor
// by a dual step proves the problem infeasible.
//
// This version keeps H⁻¹ and the Cholesky factor of the reduced matrix NᵀH⁻¹N of the active normals N,
// appending a row when a constraint is added (O(n q) per addition, q ≤ n active constraints) and
// refactoring when one is dropped, instead of the paper's QR-factor updates: for the MPC's sizes that is
// as fast and much simpler to check. All storage is allocated by `reserve` (or the constructor);
// `solve` does not allocate for problems within the reserved sizes.
//
// Warm start: `solve` may be given the previous solution's active set; those constraints are tried
// first, in that order, so a problem that changed little usually needs as many iterations as it has
// active constraints, with no drops.
#include <vector>

#include <Eigen/Dense>

namespace quadtrack {

enum class QpStatus {
  optimal,          ///< KKT conditions hold (to the tolerances)
  infeasible,       ///< no z satisfies A z ≤ b (a constraint could be added neither by a primal nor a dual step); `z` is the last iterate
  iteration_limit,  ///< stopped at `max_iterations` (or the active normals became numerically dependent);
                    ///< `z` is the unconstrained minimiser, not a solution
  not_convex,       ///< H is not (numerically) positive definite
};
const char* to_string(QpStatus s);

struct QpResult {
  QpStatus status = QpStatus::optimal;
  int iterations = 0;  ///< constraints added plus constraints dropped
  double objective = 0.0;
};

class DenseQp {
 public:
  DenseQp() = default;
  /// Sizes the storage for up to `n` variables and `m` constraints.
  DenseQp(int n, int m) { reserve(n, m); }
  void reserve(int n, int m);

  /// Solves the QP of size n = H.rows(), m = A.rows() (sizes other than the reserved ones re-reserve).
  /// `warm_active` lists constraint indices to try first (e.g. the previous `active()`); may be null.
  QpResult solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                 const Eigen::VectorXd& b, const std::vector<int>* warm_active = nullptr);

  /// The solution of the last solve (size n).
  const Eigen::VectorXd& z() const { return z_; }
  /// Indices of the active constraints at the solution, in the order they were made active.
  const std::vector<int>& active() const { return active_; }
  /// Their multipliers λ ≥ 0 (H z + g + Σ λ_i a_i = 0 over the active set), in the same order.
  const std::vector<double>& multipliers() const { return lambda_; }
  /// The multiplier of every constraint (0 for the inactive ones), size m.
  const Eigen::VectorXd& all_multipliers() const { return lambda_all_; }

  int max_iterations = 100;
  /// A constraint counts as violated when a_iᵀz − b_i > feasibility_tol·(1 + |b_i| + ‖a_i‖∞‖z‖∞).
  /// At a degenerate vertex (more constraints tight than variables) the iterate's residuals are rounding
  /// amplified by the conditioning of NᵀH⁻¹N: on the random degenerate problems of tests/test_qp.cpp they
  /// reach 6e-11 (1e-11 declared one of 7,636 feasible problems infeasible), hence 1e-10.
  double feasibility_tol = 1e-10;

 private:
  bool reduced_directions(int q);  ///< z-step and r-step for adding the constraint in h_np_ to q active ones
  void append_to_factor(int q, double np_hinv_np);  ///< the constraint in h_np_ became the (q+1)-th active one

  int n_ = 0, m_ = 0;
  Eigen::MatrixXd factor_;          ///< Cholesky factor of H (lower)
  Eigen::MatrixXd h_inverse_;        ///< H⁻¹
  Eigen::MatrixXd normals_;          ///< active normals, as columns (n × q)
  Eigen::MatrixXd g_active_;         ///< H⁻¹ N (n × q)
  Eigen::MatrixXd reduced_;          ///< the Cholesky factor L of Nᵀ H⁻¹ N (q × q, lower)
  int factored_ = 0;                 ///< how many active constraints reduced_ and g_active_ hold (−1: none)
  Eigen::VectorXd factor_inv_diag_, reduced_inv_diag_;  ///< 1/diagonal of factor_ and reduced_
  Eigen::VectorXd z_, step_z_, step_r_, h_np_, forward_, w_, lambda_all_, residual_;
  std::vector<int> active_;
  std::vector<double> lambda_;
  std::vector<char> is_active_;
};

}  // namespace quadtrack
