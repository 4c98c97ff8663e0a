#include "control/underactuated_hinf.hpp"

#include <algorithm>

#include "control/controller.hpp"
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

HinfDesign inner_design(const InnerParams& params) {
  return params.general ? synthesize_hinf(*params.general).design : analytic_hinf_design(params.weights);
}

double rotor_yaw_error_limit(const HinfDesign& design, const VehicleParams& nominal, const RotorAuthority& authority) {
  const PartitionedModel pm = partitioned_model(VehicleState{}, nominal);  // hover
  const HinfGains k = hinf_gains(design, pm.I_aa, Matrix4d::Zero());
  const double alpha = authority.yaw_torque_max_nm(nominal.mass_kg * nominal.gravity_mps2) / nominal.inertia_kgm2.z();
  const double kd_over_kp = k.K_D(3, 3) / k.K_P(3, 3);
  const double infinity = std::numeric_limits<double>::infinity();
  if (!(kd_over_kp > 0)) return infinity;
  const double braking = alpha > 0 ? 2.0 * alpha * kd_over_kp * kd_over_kp : infinity;
  const double lag = authority.motor_time_constant_s > 0 ? kYawLagTurnRad * kd_over_kp / authority.motor_time_constant_s : infinity;
  return std::min(braking, lag);
}

UnderactuatedHinf::UnderactuatedHinf(const VehicleParams& nominal, const InnerParams& params)
    : nominal_(nominal), design_(inner_design(params)), t1_inverse_(design_.T1.inverse()),
      p1_(design_.S1.transpose() + design_.T1), p2_(design_.S2.transpose() + design_.T2),
      p3_(design_.S3.transpose() + design_.T3) {}

InnerOutput UnderactuatedHinf::update(const VehicleState& s, const ActiveReference& r, double dt_s,
                                      const std::array<bool, 4>& saturated) {
  Vector4d q, q_dot;
  q << s.position_m.z(), s.euler_rad;
  q_dot << s.velocity_mps.z(), s.euler_rate_radps;
  InnerOutput out;
  out.error = q - r.q;
  out.error[3] = wrap_angle(out.error[3]);
  out.error = out.error.cwiseMax(-error_limit_).cwiseMin(error_limit_);
  const Vector4d error_rate = q_dot - r.q_dot;

  const PartitionedModel pm = partitioned_model(s, nominal_);
  const Vector4d& ei = error_integral_;
  const Vector4d v1 = design_.T1 * error_rate + design_.T2 * out.error + design_.T3 * ei;
  const Vector4d v2 = p1_ * error_rate + p2_ * out.error + p3_ * ei;
  Vector4d w = pm.C_aa * v1 + design_.R_inverse * v2;
  w[0] /= pm.I_aa(0, 0);  // I_aa is block-diagonal: scalar z block, M(η) for the angles
  // M(η)⁻¹ = W⁻¹ J⁻¹ W⁻ᵀ (M = WᵀJW with the nominal diagonal J) in closed form, not an LDLT of M.
  const Matrix3d w_inv = body_rate_to_euler_rate(pm.trig);
  w.tail<3>() = w_inv * (w_inv.transpose() * w.tail<3>()).cwiseQuotient(nominal_.inertia_kgm2);
  out.q_ddot_c = r.q_ddot - t1_inverse_ * (design_.T2 * error_rate + design_.T3 * out.error + w);
  out.gamma_a = applied_forces_eq29(pm, s, out.q_ddot_c);
  out.trig = pm.trig;
  if (!out.gamma_a.allFinite()) return out;  // a result the arithmetic cannot hold leaves ∫q̃_a as it was
  for (int i = 0; i < 4; ++i)
    error_integral_[i] = integrate_conditionally(error_integral_[i], out.error[i], dt_s, saturated[i]);
  return out;
}

}  // namespace quadtrack
