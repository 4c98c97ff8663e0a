#pragma once
// Continuous algebraic Riccati equation   Aᵀ X + X A − X G X + Q = 0   (G, Q symmetric),
// stabilising solution (A − G X Hurwitz), by the matrix sign function of the Hamiltonian
//   H = [[A, −G], [−Q, −Aᵀ]]   (Newton iteration with determinant scaling).
// Design-time only (allocates). Throws std::runtime_error when H has eigenvalues on the imaginary axis
// or the iteration does not converge.
#include <Eigen/Dense>

namespace quadtrack {

struct CareResult {
  Eigen::MatrixXd X;
  double residual = 0.0;  ///< ‖AᵀX + XA − XGX + Q‖_F / max(1, ‖Q‖_F)
  int iterations = 0;
};

CareResult solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G, const Eigen::MatrixXd& Q);

}  // namespace quadtrack
