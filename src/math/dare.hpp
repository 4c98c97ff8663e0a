#pragma once
// Discrete algebraic Riccati equation, used for the MPC terminal weight P (IMPLEMENTATION_NOTES §4).
//
//   X = Aᵀ X A − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q,     K = (R + Bᵀ X B)⁻¹ Bᵀ X A
//
// Solved by the structure-preserving doubling algorithm (quadratic convergence). Design-time only:
// allocates, and throws std::invalid_argument on bad sizes or std::runtime_error when the iteration does
// not converge (e.g. (A, B) not stabilisable).
#include <Eigen/Dense>

namespace quadtrack {

struct DareResult {
  Eigen::MatrixXd X;        ///< stabilising solution, n×n, symmetric positive semidefinite
  Eigen::MatrixXd K;        ///< optimal state feedback gain u = −K x, m×n
  int iterations = 0;       ///< doubling steps taken
  double residual = 0.0;    ///< ‖Riccati residual‖_F / max(1, ‖X‖_F)
};

DareResult solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R);

}  // namespace quadtrack
