#pragma once
// The virtual reference vehicle of section 3 / eq. 35: the nominal model flown along the reference
// without disturbances and with its attitude in steady state.
//   U1d  = m (g + z̈_d)                 (hovering assumption of section 3)
//   u_xd = m ẍ_d / U1d,  u_yd = m ÿ_d / U1d    (eq. 31 solved for the reference inputs)
// controller.outer.reference_thrust: tilted drops the hovering assumption: U1d = m‖ä_d + g e_z‖, the thrust
// along the direction the reference's acceleration needs. Then (u_xd, u_yd) is that direction's horizontal
// part, and eq. 34 inverted from it gives the attitude whose vertical thrust m(g + z̈_d) the altitude law
// also asks. With the paper's U1d the horizontal acceleration the feedforward asks for comes out 1/(cφ cθ)
// too large at the reference's tilt.
#include "control/setpoint.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

/// controller.outer.reference_thrust: the virtual vehicle's U1d.
enum class ReferenceThrust {
  hover,   ///< m (g + z̈_d): the paper's (its attitude in steady state at hover)
  tilted,  ///< m ‖ä_d + g e_z‖: the thrust the reference's acceleration needs at its own tilt
};

struct VirtualReference {
  double thrust_n = 0.0;  ///< U1d [N]
  double u_x = 0.0;       ///< u_xd, dimensionless direction (eq. 32)
  double u_y = 0.0;       ///< u_yd
};

VirtualReference virtual_reference(const Setpoint& r, const VehicleParams& nominal,
                                   ReferenceThrust thrust = ReferenceThrust::hover);

}  // namespace quadtrack
