#include "model/lagrangian.hpp"

#include <cmath>

#include "math/rotations.hpp"

#include <qt_core/inner.hpp>

namespace quadtrack {

Matrix3d inertia_matrix(const Vector3d& e, const Vector3d& J) { return inertia_matrix(EulerTrig(e), J); }

Matrix3d inertia_matrix(const EulerTrig& t, const Vector3d& J) {
  const Matrix3d w = euler_rate_to_body_rate(t);
  return w.transpose() * J.asDiagonal() * w;
}

Matrix3d coriolis_matrix(const Vector3d& e, const Vector3d& ed, const Vector3d& J) {
  return coriolis_matrix(EulerTrig(e), ed, J);
}

// Entries as printed under eq. 7: one source with the firmware core (qt_core::coriolis), in double here.
Matrix3d coriolis_matrix(const EulerTrig& t, const Vector3d& ed, const Vector3d& J) {
  return qt_core::coriolis<double>(qt_core::Trig<double>(t.cf, t.sf, t.ct, t.st), ed, J);
}

Vector3d translational_acceleration(const Vector3d& e, double thrust_n, const Vector3d& force_n,
                                    const VehicleParams& p) {
  const Vector3d thrust_dir = rotation_body_to_inertial(e).col(2);
  return (thrust_dir * thrust_n + force_n) / p.mass_kg - Vector3d(0.0, 0.0, p.gravity_mps2);
}

Vector3d rotational_acceleration(const Vector3d& e, const Vector3d& ed, const Vector3d& tau,
                                 const VehicleParams& p) {
  const Matrix3d m = inertia_matrix(e, p.inertia_kgm2);
  return m.ldlt().solve(tau - coriolis_matrix(e, ed, p.inertia_kgm2) * ed);
}

PartitionedModel partitioned_model(const VehicleState& s, const VehicleParams& p) {
  const EulerTrig trig(s.euler_rad);
  const double m = p.mass_kg, g = p.gravity_mps2;
  const Matrix3d r = rotation_body_to_inertial(trig);
  // Rows of eq. 10 are R_IBᵀ·(m ξ̈ + m g e3) = [0, 0, U1] stacked on eq. 7: the passive rows are body x
  // and y, the first active row is body z.
  PartitionedModel pm;
  pm.trig = trig;
  pm.I_pp << m * r(0, 0), m * r(1, 0),  //
      m * r(0, 1), m * r(1, 1);
  pm.I_pa.setZero();
  pm.I_pa(0, 0) = m * r(2, 0);
  pm.I_pa(1, 0) = m * r(2, 1);
  pm.I_ap.setZero();
  pm.I_ap(0, 0) = m * r(0, 2);
  pm.I_ap(0, 1) = m * r(1, 2);
  pm.I_aa.setZero();
  pm.I_aa(0, 0) = m * r(2, 2);
  pm.I_aa.bottomRightCorner<3, 3>() = inertia_matrix(trig, p.inertia_kgm2);
  pm.C_pp.setZero();
  pm.C_pa.setZero();
  pm.C_ap.setZero();
  pm.C_aa.setZero();
  pm.C_aa.bottomRightCorner<3, 3>() = coriolis_matrix(trig, s.euler_rate_radps, p.inertia_kgm2);
  pm.G_p << m * g * r(2, 0), m * g * r(2, 1);
  pm.G_a << m * g * r(2, 2), 0.0, 0.0, 0.0;
  return pm;
}

}  // namespace quadtrack
