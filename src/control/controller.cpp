#include "control/controller.hpp"

#include <algorithm>

#include "math/rotations.hpp"

namespace quadtrack {

BodyCommand body_command_from_generalized(const GeneralizedForce& gamma, const Vector3d& euler_estimate_rad) {
  return body_command_from_generalized(gamma, EulerTrig(euler_estimate_rad));
}

BodyCommand body_command_from_generalized(const GeneralizedForce& gamma, const EulerTrig& trig) {
  BodyCommand c;
  c.thrust_n = gamma[0];
  // τ_B = W⁻ᵀ τ_η (IMPLEMENTATION_NOTES §1), with the controller's own W(η̂).
  // W⁻ᵀ in closed form (body_rate_to_euler_rate is W⁻¹), not an LU of Wᵀ.
  c.torque_nm = body_rate_to_euler_rate(trig).transpose() * gamma.tail<3>();
  return c;
}

LimitedRequest limit_to_rotor_authority(const GeneralizedForce& gamma, const Vector3d& euler, const Matrix3d& inertia,
                                        const RotorAuthority& a) {
  return limit_to_rotor_authority(gamma, EulerTrig(euler), inertia, a);
}

LimitedRequest limit_to_rotor_authority(const GeneralizedForce& gamma, const EulerTrig& trig, const Matrix3d& inertia,
                                        const RotorAuthority& a) {
  LimitedRequest out;
  out.generalized = gamma;
  const double u1 = std::clamp(gamma[0], a.thrust_min_n(), a.thrust_max_n());
  out.thrust_limited = u1 != gamma[0];
  out.generalized[0] = u1;
  const Matrix3d w = euler_rate_to_body_rate(trig);
  const Vector3d per_yaw_acc = inertia * w.col(2);  // ∂τ_B/∂ψ̈_c
  Vector3d tau_b = body_rate_to_euler_rate(trig).transpose() * gamma.tail<3>();  // W⁻ᵀ τ_η
  const double limit = a.yaw_torque_max_nm(u1);
  // Near cφcθ = 0 a yaw acceleration hardly moves the body z axis' torque: nothing sensible to cut.
  if (std::abs(tau_b.z()) > limit && std::abs(per_yaw_acc.z()) > 1e-9) {
    const double delta = (std::clamp(tau_b.z(), -limit, limit) - tau_b.z()) / per_yaw_acc.z();
    tau_b += delta * per_yaw_acc;
    out.generalized.tail<3>() += delta * (w.transpose() * per_yaw_acc);
    out.yaw_limited = true;
  }
  out.command.thrust_n = u1;
  out.command.torque_nm = tau_b;
  return out;
}

}  // namespace quadtrack
