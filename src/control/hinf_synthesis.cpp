#include "control/hinf_synthesis.hpp"

#include <cmath>
#include <sstream>

#include "math/care.hpp"

namespace quadtrack {

namespace {

double min_eig(const Matrix4d& m) { return Eigen::SelfAdjointEigenSolver<Matrix4d>(0.5 * (m + m.transpose())).eigenvalues().minCoeff(); }

Matrix4d sym_sqrt(const Matrix4d& m) {
  const Eigen::SelfAdjointEigenSolver<Matrix4d> es(m);
  return es.eigenvectors() * es.eigenvalues().cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}

[[noreturn]] void infeasible(const std::string& condition, double value, const std::string& detail = "") {
  std::ostringstream os;
  os << "H-infinity synthesis infeasible: " << condition << " (got " << value << ")" << (detail.empty() ? "" : "; ") << detail;
  throw HinfInfeasible(os.str());
}

Matrix4d block(const Matrix12d& m, int i, int j) { return m.block<4, 4>(4 * i, 4 * j); }

}  // namespace

HinfGeneralWeights eq28_weights(const HinfWeights& w) {
  HinfGeneralWeights g;
  g.Q.setZero();
  g.Q.block<4, 4>(0, 0) = w.omega1 * w.omega1 * Matrix4d::Identity();
  g.Q.block<4, 4>(4, 4) = w.omega2 * w.omega2 * Matrix4d::Identity();
  g.Q.block<4, 4>(8, 8) = w.omega3 * w.omega3 * Matrix4d::Identity();
  g.S.setZero();
  g.R = w.omega_u * w.omega_u * Matrix4d::Identity();
  g.gamma = w.gamma;
  return g;
}

HinfChannelWeights HinfChannelWeights::uniform(const HinfWeights& w) {
  HinfChannelWeights c;
  c.omega1.setConstant(w.omega1);
  c.omega2.setConstant(w.omega2);
  c.omega3.setConstant(w.omega3);
  c.omega_u.setConstant(w.omega_u);
  c.gamma = w.gamma;
  return c;
}

HinfWeights HinfChannelWeights::channel(int i) const {
  return HinfWeights{omega1[i], omega2[i], omega3[i], omega_u[i], gamma};
}

void HinfChannelWeights::validate() const {
  static const char* names[4] = {"z", "phi", "theta", "psi"};
  for (int i = 0; i < 4; ++i) {
    try {
      channel(i).validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string(e.what()) + " (channel " + names[i] + ")");
    }
  }
}

HinfGeneralWeights channel_general_weights(const HinfChannelWeights& w) {
  HinfGeneralWeights g;
  g.Q.setZero();
  for (int i = 0; i < 4; ++i) {
    g.Q(i, i) = w.omega1[i] * w.omega1[i];
    g.Q(4 + i, 4 + i) = w.omega2[i] * w.omega2[i];
    g.Q(8 + i, 8 + i) = w.omega3[i] * w.omega3[i];
  }
  g.S.setZero();
  g.R = w.omega_u.cwiseAbs2().asDiagonal();
  g.gamma = w.gamma;
  return g;
}

Matrix12d eq25_lhs(const HinfDesign& d, const HinfGeneralWeights& w) {
  Matrix12d b = Matrix12d::Zero();
  b.block<4, 4>(0, 4) = d.Y;
  b.block<4, 4>(0, 8) = d.X;
  b.block<4, 4>(4, 0) = d.Y;
  b.block<4, 4>(4, 4) = 2 * d.X;
  b.block<4, 4>(4, 8) = d.Z + 2 * d.X;
  b.block<4, 4>(8, 0) = d.X;
  b.block<4, 4>(8, 4) = d.Z + 2 * d.X;
  Eigen::Matrix<double, 4, 12> T;
  T << d.T1, d.T2, d.T3;
  const Eigen::Matrix<double, 4, 12> ST = w.S.transpose() + T;
  return b + w.Q + T.transpose() * T / (w.gamma * w.gamma) - ST.transpose() * w.R.inverse() * ST;
}

HinfSynthesis synthesize_hinf(const HinfGeneralWeights& w) {
  HinfSynthesis out;
  if (!w.Q.allFinite() || !w.S.allFinite() || !w.R.allFinite() || !std::isfinite(w.gamma))
    infeasible("weights must be finite", std::nan(""));
  if ((w.Q - w.Q.transpose()).norm() > 1e-12 * (1 + w.Q.norm())) infeasible("Q must be symmetric", (w.Q - w.Q.transpose()).norm());
  if ((w.R - w.R.transpose()).norm() > 1e-12 * (1 + w.R.norm())) infeasible("R must be symmetric", (w.R - w.R.transpose()).norm());
  const double r_min = min_eig(w.R);
  if (!(r_min > 0)) infeasible("R must be positive definite: min eigenvalue of R", r_min);
  const Eigen::JacobiSVD<Matrix4d> svd(w.R);
  out.sqrt_sigma_max_R = std::sqrt(svd.singularValues()[0]);
  if (!(w.gamma > out.sqrt_sigma_max_R))
    infeasible("gamma > sqrt(sigma_max(R)) = " + std::to_string(out.sqrt_sigma_max_R), w.gamma);
  const Matrix4d Rinv = w.R.inverse();
  const Matrix12d qs = w.Q - w.S * Rinv * w.S.transpose();
  out.min_eig_Q_minus_SRS = Eigen::SelfAdjointEigenSolver<Matrix12d>(0.5 * (qs + qs.transpose())).eigenvalues().minCoeff();
  if (!(out.min_eig_Q_minus_SRS > 0)) infeasible("Q - S R^-1 S' > 0: its min eigenvalue", out.min_eig_Q_minus_SRS);

  const Matrix4d K = Rinv - Matrix4d::Identity() / (w.gamma * w.gamma);
  const Matrix4d Kinv = K.inverse();
  const Matrix12d N = qs + w.S * Rinv * Kinv * Rinv * w.S.transpose();
  const Matrix4d N11 = block(N, 0, 0), N12 = block(N, 0, 1), N13 = block(N, 0, 2);
  const Matrix4d N22 = block(N, 1, 1), N23 = block(N, 1, 2), N33 = block(N, 2, 2);
  const Matrix4d N11inv = N11.inverse();
  Matrix4d X, Y;
  try {
    X = solve_care(-N11inv * N13, N11inv, N33 - N13.transpose() * N11inv * N13).X;
  } catch (const std::runtime_error& e) {
    infeasible("the Riccati equation for X has no stabilising solution", std::nan(""), e.what());
  }
  try {
    Y = solve_care(-N11inv * N12, N11inv, N22 + 2 * X - N12.transpose() * N11inv * N12).X;
  } catch (const std::runtime_error& e) {
    infeasible("the Riccati equation for Y has no stabilising solution", std::nan(""), e.what());
  }
  const Matrix4d U1 = sym_sqrt(N11);
  const Matrix4d U1inv = U1.inverse();
  const Matrix4d U2 = U1inv * (N12 + Y);
  const Matrix4d U3 = U1inv * (N13 + X);
  const Matrix4d Zfull = U2.transpose() * U3 - N23 - 2 * X;
  const double asym = (Zfull - Zfull.transpose()).norm();
  if (asym > 1e-9 * (1 + Zfull.norm()))
    infeasible("eq. 25 block (2,3) needs U2'U3 - N23 symmetric, i.e. weight blocks that commute: asymmetry", asym,
               "choose Q_ij, S_i and R with common eigenvectors (see docs/HINF.md)");
  const Matrix4d Z = 0.5 * (Zfull + Zfull.transpose());

  HinfDesign& d = out.design;
  const Matrix4d K_inv_sqrt = sym_sqrt(Kinv);
  Eigen::Matrix<double, 4, 12> U;
  U << U1, U2, U3;
  const Eigen::Matrix<double, 4, 12> T = K_inv_sqrt * U - Kinv * Rinv * w.S.transpose();
  d.T1 = T.block<4, 4>(0, 0);
  d.T2 = T.block<4, 4>(0, 4);
  d.T3 = T.block<4, 4>(0, 8);
  d.X = X;
  d.Y = Y;
  d.Z = Z;
  d.S1 = w.S.block<4, 4>(0, 0);
  d.S2 = w.S.block<4, 4>(4, 0);
  d.S3 = w.S.block<4, 4>(8, 0);
  d.R_inverse = Rinv;
  d.gamma = w.gamma;

  out.min_eig_X = min_eig(X);
  out.min_eig_Y = min_eig(Y);
  out.min_eig_Z = min_eig(Z);
  out.min_eig_coupling = min_eig(Z - X * Y.inverse() * X + 2 * X);
  if (!(out.min_eig_X > 0)) infeasible("X > 0: min eigenvalue of X", out.min_eig_X);
  if (!(out.min_eig_Y > 0)) infeasible("Y > 0: min eigenvalue of Y", out.min_eig_Y);
  if (!(out.min_eig_Z > 0)) infeasible("Z > 0: min eigenvalue of Z", out.min_eig_Z, "for eq. 28 weights this needs sqrt(omega2^2 + 2 omega1 omega3) > 2 omega1");
  if (!(out.min_eig_coupling > 0)) infeasible("Z - X Y^-1 X + 2X > 0: its min eigenvalue", out.min_eig_coupling);
  if (std::abs(d.T1.determinant()) < 1e-12) infeasible("T1 must be invertible: det(T1)", d.T1.determinant());
  out.residual = eq25_lhs(d, w).norm() / std::max(1.0, w.Q.norm());
  if (!(out.residual < 1e-9)) infeasible("eq. 25 residual below 1e-9", out.residual);
  return out;
}

}  // namespace quadtrack
