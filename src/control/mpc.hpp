#pragma once
// Unconstrained linear MPC on a time-varying discrete model (paper section 5, eqs. 40–45).
//
//   x(k+i+1) = A x(k+i) + B(k+i) u(k + min(i, Nu−1)),   i = 0..N2−1
//   J = Σ_{i=1..N2} x(k+i)ᵀ Q x(k+i) + x(k+N2)ᵀ P x(k+N2) + Σ_{j=0..Nu−1} u(k+j)ᵀ R u(k+j)
//
// Stacked: x̂ = Φ x(k) + H u (eq. 41), Φ = [A; A²; ...; A^N2] (eq. 42), and H built with the last move held
// from Nu−1 to N2−1 (eq. 44 with the β term as corrected in IMPLEMENTATION_NOTES §2.6). The minimiser is
//   u* = −(Hᵀ Q̄ H + R̄)⁻¹ Hᵀ Q̄ Φ x(k)        (eq. 45 with x̃_r = 0, ũ_r = 0, IMPLEMENTATION_NOTES §4)
// with Q̄ = blockdiag(Q, ..., Q, Q + P), R̄ = blockdiag(R, ..., R).
//
// N (states) and M (inputs) are compile-time sizes so the n×n and n×m blocks are fixed-size; the horizons
// are run-time. All storage is allocated by the constructor; `solve` does not allocate.
#include <algorithm>
#include <stdexcept>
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

template <int N, int M>
class TimeVaryingMpc {
 public:
  using StateMatrix = Eigen::Matrix<double, N, N>;
  using InputMatrix = Eigen::Matrix<double, N, M>;
  using State = Eigen::Matrix<double, N, 1>;
  using Input = Eigen::Matrix<double, M, 1>;

  // ldlt_ is sized here, not assigned later: Eigen's sized LDLT constructor leaves its status field
  // uninitialised, and copying that (by assignment) is undefined behaviour (found by UBSan).
  explicit TimeVaryingMpc(const MpcProblem& p) : N2_(p.N2), Nu_(p.Nu), ldlt_(M * std::max(1, p.Nu)) {
    if (p.A.rows() != N || p.A.cols() != N || p.Q_diag.size() != N || p.R_diag.size() != M ||
        p.P.rows() != N || p.P.cols() != N)
      throw std::invalid_argument("TimeVaryingMpc: matrix sizes do not match the template sizes");
    if (N2_ < 1 || Nu_ < 1 || Nu_ > N2_) throw std::invalid_argument("TimeVaryingMpc: need 1 <= Nu <= N2");
    q_ = p.Q_diag;
    r_ = p.R_diag;
    terminal_ = StateMatrix(q_.asDiagonal()) + p.P;
    A_pow_.assign(N2_ + 1, StateMatrix::Identity());
    for (int i = 1; i <= N2_; ++i) A_pow_[i] = p.A * A_pow_[i - 1];
    B_.assign(N2_, InputMatrix::Zero());
    H_.setZero(N * N2_, M * Nu_);
    QH_.setZero(N * N2_, M * Nu_);
    hessian_.setZero(M * Nu_, M * Nu_);
    free_.setZero(N * N2_);
    gradient_.setZero(M * Nu_);
    moves_.setZero(M * Nu_);
  }

  /// B(k+j), j = 0..N2−1. Must be set for every j before `solve`.
  void set_input_matrix(int j, const InputMatrix& B) { B_[j] = B; }
  /// A, the one-step state matrix.
  const StateMatrix& state_matrix() const { return A_pow_[1]; }

  /// Optimal move sequence for the current error x(k); returns the first move u(k|k).
  Input solve(const State& x0) {
    form(x0);
    return minimise();
  }

  /// Builds the QP of the current error x(k) (hessian(), gradient()) without solving it: for a caller
  /// that solves it under constraints (the constrained outer loop), or calls minimise() after all.
  void form(const State& x0) {
    // H: block (i, j) = Σ_{l ≤ i, min(l, Nu−1) = j} A^{i−l} B(l), for the predicted step i+1.
    H_.setZero();
    for (int i = 0; i < N2_; ++i) {
      for (int l = 0; l <= i; ++l) {
        const int j = l < Nu_ - 1 ? l : Nu_ - 1;
        H_.template block<N, M>(N * i, M * j) += A_pow_[i - l] * B_[l];
      }
      free_.template segment<N>(N * i) = A_pow_[i + 1] * x0;
    }
    for (int i = 0; i < N2_ - 1; ++i) QH_.middleRows(N * i, N) = q_.asDiagonal() * H_.middleRows(N * i, N);
    QH_.middleRows(N * (N2_ - 1), N).noalias() = terminal_ * H_.middleRows(N * (N2_ - 1), N);
    hessian_.noalias() = H_.transpose() * QH_;
    for (int j = 0; j < Nu_; ++j)
      for (int c = 0; c < M; ++c) hessian_(M * j + c, M * j + c) += r_[c];
    gradient_.noalias() = QH_.transpose() * free_;
  }

  /// The unconstrained minimiser of the QP formed last; returns the first move u(k|k).
  Input minimise() {
    ldlt_.compute(hessian_);
    moves_ = ldlt_.solve(gradient_);
    moves_ *= -1.0;
    return moves_.template head<M>();
  }

  /// The QP formed last, J/2 = ½ zᵀ hessian z + gradientᵀ z + const over the moves z (size M·Nu),
  /// for a caller that adds constraints (the constrained outer loop).
  const Eigen::MatrixXd& hessian() const { return hessian_; }
  const Eigen::VectorXd& gradient() const { return gradient_; }
  /// The full optimal move sequence of the last solve (size M·Nu).
  const Eigen::VectorXd& moves() const { return moves_; }
  /// The stacked prediction matrix H of the last solve.
  const Eigen::MatrixXd& prediction_matrix() const { return H_; }

 private:
  int N2_, Nu_;
  State q_;
  Input r_;
  StateMatrix terminal_;
  std::vector<StateMatrix> A_pow_;  ///< A^0 .. A^N2
  std::vector<InputMatrix> B_;      ///< B(k+j)
  Eigen::MatrixXd H_, QH_, hessian_;
  Eigen::VectorXd free_, gradient_, moves_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
};

}  // namespace quadtrack
