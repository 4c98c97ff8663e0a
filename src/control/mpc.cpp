#include "control/mpc.hpp"

#include <stdexcept>

namespace quadtrack {

TimeVaryingMpc::TimeVaryingMpc(const MpcProblem& problem)
    : p_(problem), n_(static_cast<int>(problem.A.rows())), m_(static_cast<int>(problem.R_diag.size())) {
  if (p_.A.cols() != n_ || p_.Q_diag.size() != n_ || p_.P.rows() != n_ || p_.P.cols() != n_ || m_ < 1)
    throw std::invalid_argument("TimeVaryingMpc: inconsistent sizes");
  if (p_.N2 < 1 || p_.Nu < 1 || p_.Nu > p_.N2)
    throw std::invalid_argument("TimeVaryingMpc: need 1 <= Nu <= N2");
  A_pow_.assign(p_.N2 + 1, Eigen::MatrixXd::Identity(n_, n_));
  for (int i = 1; i <= p_.N2; ++i) A_pow_[i] = p_.A * A_pow_[i - 1];
  B_.assign(p_.N2, Eigen::MatrixXd::Zero(n_, m_));
  H_.setZero(n_ * p_.N2, m_ * p_.Nu);
  QH_.setZero(n_ * p_.N2, m_ * p_.Nu);
  hessian_.setZero(m_ * p_.Nu, m_ * p_.Nu);
  terminal_ = Eigen::MatrixXd(p_.Q_diag.asDiagonal()) + p_.P;
  free_.setZero(n_ * p_.N2);
  gradient_.setZero(m_ * p_.Nu);
  moves_.setZero(m_ * p_.Nu);
  first_.setZero(m_);
  ldlt_ = Eigen::LDLT<Eigen::MatrixXd>(m_ * p_.Nu);
}

const Eigen::VectorXd& TimeVaryingMpc::solve(const Eigen::Ref<const Eigen::VectorXd>& x0) {
  const int N2 = p_.N2, Nu = p_.Nu;
  // H: block (i, j) = Σ_{l: min(l, Nu−1) = j, l < i+1} A^{i−l} B(l), for predicted step i+1.
  H_.setZero();
  for (int i = 0; i < N2; ++i) {
    for (int l = 0; l <= i; ++l) {
      const int j = l < Nu - 1 ? l : Nu - 1;
      H_.block(n_ * i, m_ * j, n_, m_).noalias() += A_pow_[i - l] * B_[l];
    }
    free_.segment(n_ * i, n_).noalias() = A_pow_[i + 1] * x0;
  }
  // Q̄ H, with the terminal weight on the last block row.
  for (int i = 0; i < N2 - 1; ++i) {
    QH_.middleRows(n_ * i, n_).noalias() = p_.Q_diag.asDiagonal() * H_.middleRows(n_ * i, n_);
  }
  QH_.middleRows(n_ * (N2 - 1), n_).noalias() = terminal_ * H_.middleRows(n_ * (N2 - 1), n_);
  hessian_.noalias() = H_.transpose() * QH_;
  for (int j = 0; j < Nu; ++j) {
    for (int c = 0; c < m_; ++c) hessian_(m_ * j + c, m_ * j + c) += p_.R_diag[c];
  }
  gradient_.noalias() = QH_.transpose() * free_;
  ldlt_.compute(hessian_);
  moves_ = ldlt_.solve(gradient_);
  moves_ *= -1.0;
  first_ = moves_.head(m_);
  return first_;
}

}  // namespace quadtrack
