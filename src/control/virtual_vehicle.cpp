#include "control/virtual_vehicle.hpp"

namespace quadtrack {

VirtualReference virtual_reference(const Setpoint& r, const VehicleParams& p) {
  VirtualReference v;
  v.thrust_n = p.mass_kg * (p.gravity_mps2 + r.acceleration_mps2.z());
  v.u_x = p.mass_kg * r.acceleration_mps2.x() / v.thrust_n;
  v.u_y = p.mass_kg * r.acceleration_mps2.y() / v.thrust_n;
  return v;
}

}  // namespace quadtrack
