#pragma once
// Unconstrained linear MPC on a time-varying discrete model (paper section 5, eqs. 40–45).
//
//   x(k+i+1) = A x(k+i) + B(k+i) u(k + min(i, Nu−1)),   i = 0..N2−1
//   J = Σ_{i=1..N2} x(k+i)ᵀ Q x(k+i) + x(k+N2)ᵀ P x(k+N2) + Σ_{j=0..Nu−1} u(k+j)ᵀ R u(k+j)
//
// Stacked: x̂ = Φ x(k) + H u (eq. 41), Φ = [A; A²; ...; A^N2] (eq. 42), and H built with the last move held
// from Nu−1 to N2−1 (eq. 44 with the β term as corrected in IMPLEMENTATION_NOTES §2.6). The minimiser is
//   u* = −(Hᵀ Q̄ H + R̄)⁻¹ Hᵀ Q̄ Φ x(k)        (eq. 45 with x̃_r = 0, ũ_r = 0, IMPLEMENTATION_NOTES §4)
// with Q̄ = blockdiag(Q, ..., Q, Q + P), R̄ = blockdiag(R, ..., R). All storage is allocated by the
// constructor; `solve` does not allocate.
#include <vector>

#include <Eigen/Dense>

namespace quadtrack {

struct MpcProblem {
  Eigen::MatrixXd A;       ///< n×n
  Eigen::VectorXd Q_diag;  ///< n, > 0
  Eigen::VectorXd R_diag;  ///< m, > 0
  Eigen::MatrixXd P;       ///< n×n terminal weight, symmetric ≥ 0
  int N2 = 6;              ///< prediction horizon (steps)
  int Nu = 3;              ///< control horizon (moves), 1 ≤ Nu ≤ N2
};

class TimeVaryingMpc {
 public:
  explicit TimeVaryingMpc(const MpcProblem& problem);

  int state_size() const { return n_; }
  int input_size() const { return m_; }

  /// B(k+j), j = 0..N2−1 (n×m). Must be set for every j before `solve`.
  void set_input_matrix(int j, const Eigen::Ref<const Eigen::MatrixXd>& B) { B_[j] = B; }

  /// Optimal move sequence for the current error x(k); returns the first move u(k|k) (size m).
  const Eigen::VectorXd& solve(const Eigen::Ref<const Eigen::VectorXd>& x0);

  /// The full optimal move sequence of the last solve (size m·Nu).
  const Eigen::VectorXd& moves() const { return moves_; }
  /// The stacked prediction matrix H of the last solve.
  const Eigen::MatrixXd& prediction_matrix() const { return H_; }

 private:
  MpcProblem p_;
  int n_, m_;
  std::vector<Eigen::MatrixXd> A_pow_;  ///< A^0 .. A^N2
  std::vector<Eigen::MatrixXd> B_;      ///< B(k+j)
  Eigen::MatrixXd H_, QH_, hessian_, terminal_;
  Eigen::VectorXd free_, gradient_, moves_, first_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
};

}  // namespace quadtrack
