#include "control/hinf_gains.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadtrack {

void HinfWeights::validate() const {
  std::ostringstream os;
  if (!std::isfinite(omega1) || omega1 <= 0) {
    os << "omega1 = " << omega1 << ": expected a finite number > 0";
  } else if (!std::isfinite(omega2) || omega2 < 0) {
    os << "omega2 = " << omega2 << ": expected a finite number >= 0";
  } else if (!std::isfinite(omega3) || omega3 < 0) {
    os << "omega3 = " << omega3 << ": expected a finite number >= 0";
  } else if (!std::isfinite(omega_u) || omega_u <= 0) {
    os << "omega_u = " << omega_u << ": expected a finite number > 0";
  } else if (!std::isfinite(gamma) || gamma <= omega_u) {
    os << "gamma = " << gamma << ": expected a finite number > omega_u = " << omega_u
       << " (the theorem needs gamma > sqrt(sigma_max(R)) = omega_u)";
  } else {
    return;
  }
  throw std::invalid_argument(os.str());
}

HinfDesign analytic_hinf_design(const HinfWeights& w) {
  w.validate();
  const double s = std::sqrt(w.omega2 * w.omega2 + 2.0 * w.omega1 * w.omega3);
  const double kappa = 1.0 / (w.omega_u * w.omega_u) - 1.0 / (w.gamma * w.gamma);
  const double rk = std::sqrt(kappa);
  const Matrix4d I = Matrix4d::Identity();
  HinfDesign d;
  d.T1 = (w.omega1 / rk) * I;
  d.T2 = (s / rk) * I;
  d.T3 = (w.omega3 / rk) * I;
  d.X = (w.omega1 * w.omega3) * I;
  d.Y = (w.omega1 * s) * I;
  d.Z = (w.omega3 * (s - 2.0 * w.omega1)) * I;
  d.S1 = d.S2 = d.S3 = Matrix4d::Zero();
  d.R_inverse = I / (w.omega_u * w.omega_u);
  d.gamma = w.gamma;
  return d;
}

HinfGains hinf_gains(const HinfDesign& d, const Matrix4d& I_aa, const Matrix4d& C_aa) {
  // I_aa is block-diagonal (scalar z block, 3×3 M(η)); invert it blockwise.
  Matrix4d iaa_inv = Matrix4d::Zero();
  iaa_inv(0, 0) = 1.0 / I_aa(0, 0);
  iaa_inv.bottomRightCorner<3, 3>() = I_aa.bottomRightCorner<3, 3>().inverse();
  const Matrix4d a = iaa_inv * C_aa;
  const Matrix4d b = iaa_inv * d.R_inverse;
  const Matrix4d t1_inv = d.T1.inverse();
  HinfGains g;
  g.K_D = t1_inv * (d.T2 + a * d.T1 + b * (d.S1.transpose() + d.T1));
  g.K_P = t1_inv * (d.T3 + a * d.T2 + b * (d.S2.transpose() + d.T2));
  g.K_I = t1_inv * (a * d.T3 + b * (d.S3.transpose() + d.T3));
  return g;
}

HinfGains analytic_eq28_gains(const HinfWeights& w, const Matrix4d& I_aa, const Matrix4d& C_aa) {
  const double s = std::sqrt(w.omega2 * w.omega2 + 2.0 * w.omega1 * w.omega3);
  const Matrix4d I = Matrix4d::Identity();
  const Matrix4d a = I_aa.inverse() * (C_aa + I / (w.omega_u * w.omega_u));
  HinfGains g;
  g.K_D = (s / w.omega1) * I + a;
  g.K_P = (w.omega3 / w.omega1) * I + (s / w.omega1) * a;
  g.K_I = (w.omega3 / w.omega1) * a;
  return g;
}

}  // namespace quadtrack
