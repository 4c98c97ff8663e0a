#include "control/controller.hpp"

#include "math/rotations.hpp"

namespace quadtrack {

BodyCommand body_command_from_generalized(const GeneralizedForce& gamma, const Vector3d& euler_estimate_rad) {
  BodyCommand c;
  c.thrust_n = gamma[0];
  // τ_B = W⁻ᵀ τ_η (IMPLEMENTATION_NOTES §1), with the controller's own W(η̂).
  c.torque_nm = euler_rate_to_body_rate(euler_estimate_rad).transpose().partialPivLu().solve(gamma.tail<3>());
  return c;
}

}  // namespace quadtrack
