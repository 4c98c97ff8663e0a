#include "control/underactuated_hinf.hpp"

#include "math/rotations.hpp"

namespace quadtrack {

GeneralizedForce applied_forces_eq29(const PartitionedModel& pm, const VehicleState& s,
                                     const Vector4d& q_ddot_c) {
  Vector4d qa_dot;
  qa_dot << s.velocity_mps.z(), s.euler_rate_radps;
  const Vector2d qp_dot = s.velocity_mps.head<2>();
  const Vector4d b_a = pm.C_aa * qa_dot + pm.C_ap * qp_dot + pm.G_a;
  const Vector2d b_p = pm.C_pa * qa_dot + pm.C_pp * qp_dot + pm.G_p;
  const Matrix2d ipp_inv = pm.I_pp.inverse();
  return (pm.I_aa - pm.I_ap * ipp_inv * pm.I_pa) * q_ddot_c + b_a - pm.I_ap * (ipp_inv * b_p);
}

UnderactuatedHinf::UnderactuatedHinf(const VehicleParams& nominal, const InnerParams& params)
    : nominal_(nominal), design_(analytic_hinf_design(params.weights)) {}

InnerOutput UnderactuatedHinf::update(const VehicleState& s, const ActiveReference& r, double dt_s) {
  Vector4d q, q_dot;
  q << s.position_m.z(), s.euler_rad;
  q_dot << s.velocity_mps.z(), s.euler_rate_radps;
  InnerOutput out;
  out.error = q - r.q;
  out.error[3] = wrap_angle(out.error[3]);
  const Vector4d error_rate = q_dot - r.q_dot;

  const PartitionedModel pm = partitioned_model(s, nominal_);
  const HinfGains k = hinf_gains(design_, pm.I_aa, pm.C_aa);
  out.q_ddot_c = r.q_ddot - k.K_D * error_rate - k.K_P * out.error - k.K_I * error_integral_;
  out.gamma_a = applied_forces_eq29(pm, s, out.q_ddot_c);
  error_integral_ += dt_s * out.error;
  return out;
}

}  // namespace quadtrack
