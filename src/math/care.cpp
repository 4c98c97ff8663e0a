#include "math/care.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace quadtrack {

CareResult solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G, const Eigen::MatrixXd& Q) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd H(2 * n, 2 * n);
  H << A, -G, -Q, -A.transpose();
  Eigen::MatrixXd W = H;
  CareResult out;
  for (int it = 1; it <= 100; ++it) {
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(W);
    const double det = std::abs(lu.determinant());
    if (!(det > 0) || !std::isfinite(det))
      throw std::runtime_error("solve_care: the Hamiltonian has eigenvalues on the imaginary axis");
    const double c = std::pow(det, -1.0 / static_cast<double>(2 * n));  // determinant scaling
    const Eigen::MatrixXd next = 0.5 * (c * W + lu.inverse() / c);
    const double change = (next - W).norm() / std::max(1.0, W.norm());
    W = next;
    out.iterations = it;
    if (change < 1e-13) break;
  }
  // Stable invariant subspace of H: the columns of (W − I); X from [W12; W22 + I] X = −[W11 + I; W21].
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd lhs(2 * n, n), rhs(2 * n, n);
  lhs << W.topRightCorner(n, n), W.bottomRightCorner(n, n) + I;
  rhs << W.topLeftCorner(n, n) + I, W.bottomLeftCorner(n, n);
  Eigen::MatrixXd X = lhs.colPivHouseholderQr().solve(-rhs);
  X = 0.5 * (X + X.transpose());
  out.X = X;
  out.residual = (A.transpose() * X + X * A - X * G * X + Q).norm() / std::max(1.0, Q.norm());
  if (!X.allFinite() || out.residual > 1e-9)
    throw std::runtime_error("solve_care: no stabilising solution (residual " + std::to_string(out.residual) + ")");
  return out;
}

}  // namespace quadtrack
