#include "math/dare.hpp"

#include <stdexcept>
#include <string>

namespace quadtrack {

DareResult solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R) {
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m ||
      R.cols() != m) {
    throw std::invalid_argument("solve_dare: inconsistent matrix sizes");
  }
  Eigen::LLT<Eigen::MatrixXd> r_llt(R);
  if (r_llt.info() != Eigen::Success) throw std::invalid_argument("solve_dare: R is not positive definite");

  // SDA: A_{k+1} = A_k (I + G_k H_k)⁻¹ A_k, G_{k+1} = G_k + A_k (I + G_k H_k)⁻¹ G_k A_kᵀ,
  //      H_{k+1} = H_k + A_kᵀ H_k (I + G_k H_k)⁻¹ A_k;  H_k → X.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd Ak = A;
  Eigen::MatrixXd Gk = B * r_llt.solve(B.transpose());
  Eigen::MatrixXd Hk = Q;
  DareResult out;
  for (int it = 1; it <= 200; ++it) {
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(I + Gk * Hk);
    const Eigen::MatrixXd winv_a = lu.solve(Ak);
    const Eigen::MatrixXd winv_g = lu.solve(Gk);
    const Eigen::MatrixXd h_next = Hk + Ak.transpose() * Hk * winv_a;
    const Eigen::MatrixXd g_next = Gk + Ak * winv_g * Ak.transpose();
    const Eigen::MatrixXd a_next = Ak * winv_a;
    const double change = (h_next - Hk).norm() / std::max(1.0, h_next.norm());
    Hk = 0.5 * (h_next + h_next.transpose());
    Gk = 0.5 * (g_next + g_next.transpose());
    Ak = a_next;
    out.iterations = it;
    if (!Hk.allFinite()) break;
    if (change < 1e-14) break;
  }
  out.X = Hk;
  const Eigen::MatrixXd s = R + B.transpose() * Hk * B;
  out.K = s.ldlt().solve(B.transpose() * Hk * A);
  const Eigen::MatrixXd res = A.transpose() * Hk * A - A.transpose() * Hk * B * out.K + Q - Hk;
  out.residual = res.norm() / std::max(1.0, Hk.norm());
  if (!Hk.allFinite() || out.residual > 1e-8) {
    throw std::runtime_error("solve_dare: no stabilising solution found (residual " +
                             std::to_string(out.residual) + "); is (A, B) stabilisable?");
  }
  return out;
}

}  // namespace quadtrack
