#pragma once
// The virtual reference vehicle of section 3 / eq. 35: the nominal model flown along the reference
// without disturbances and with its attitude in steady state.
//   U1d  = m (g + z̈_d)                 (hovering assumption of section 3)
//   u_xd = m ẍ_d / U1d,  u_yd = m ÿ_d / U1d    (eq. 31 solved for the reference inputs)
#include "control/setpoint.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

struct VirtualReference {
  double thrust_n = 0.0;  ///< U1d [N]
  double u_x = 0.0;       ///< u_xd, dimensionless direction (eq. 32)
  double u_y = 0.0;       ///< u_yd
};

VirtualReference virtual_reference(const Setpoint& r, const VehicleParams& nominal);

}  // namespace quadtrack
