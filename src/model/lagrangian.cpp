#include "model/lagrangian.hpp"

#include <cmath>

#include "math/rotations.hpp"

namespace quadtrack {

Matrix3d inertia_matrix(const Vector3d& e, const Vector3d& J) { return inertia_matrix(EulerTrig(e), J); }

Matrix3d inertia_matrix(const EulerTrig& t, const Vector3d& J) {
  const Matrix3d w = euler_rate_to_body_rate(t);
  return w.transpose() * J.asDiagonal() * w;
}

Matrix3d coriolis_matrix(const Vector3d& e, const Vector3d& ed, const Vector3d& J) {
  return coriolis_matrix(EulerTrig(e), ed, J);
}

Matrix3d coriolis_matrix(const EulerTrig& t, const Vector3d& ed, const Vector3d& J) {
  const double Ixx = J.x(), Iyy = J.y(), Izz = J.z();
  const double cf = t.cf, sf = t.sf, ct = t.ct, st = t.st;
  const double fd = ed.x(), td = ed.y(), pd = ed.z();
  const double cf2 = cf * cf, sf2 = sf * sf, ct2 = ct * ct;
  Matrix3d c;
  // Entries as printed under eq. 7 (c_ij, row i, column j).
  c(0, 0) = 0.0;
  c(0, 1) = (Iyy - Izz) * (td * cf * sf + pd * sf2 * ct) + (Izz - Iyy) * pd * cf2 * ct - Ixx * pd * ct;
  c(0, 2) = (Izz - Iyy) * pd * cf * sf * ct2;
  c(1, 0) = (Izz - Iyy) * (td * cf * sf + pd * sf2 * ct) + (Iyy - Izz) * pd * cf2 * ct + Ixx * pd * ct;
  c(1, 1) = (Izz - Iyy) * fd * cf * sf;
  c(1, 2) = -Ixx * pd * st * ct + Iyy * pd * sf2 * ct * st + Izz * pd * cf2 * st * ct;
  c(2, 0) = (Iyy - Izz) * pd * ct2 * sf * cf - Ixx * td * ct;
  c(2, 1) = (Izz - Iyy) * (td * cf * sf * st + fd * sf2 * ct) + (Iyy - Izz) * fd * cf2 * ct +
            Ixx * pd * st * ct - Iyy * pd * sf2 * st * ct - Izz * pd * cf2 * st * ct;
  c(2, 2) = (Iyy - Izz) * fd * cf * sf * ct2 - Iyy * td * sf2 * ct * st - Izz * td * cf2 * ct * st +
            Ixx * td * ct * st;
  return c;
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
