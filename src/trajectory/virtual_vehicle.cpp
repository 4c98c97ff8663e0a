#include "trajectory/virtual_vehicle.hpp"

namespace quadtrack {

VirtualReference virtual_reference(const ReferenceSample& r, const VehicleParams& p) {
  VirtualReference v;
  v.thrust_n = p.mass_kg * (p.gravity_mps2 + r.position[2].z());
  v.u_x = p.mass_kg * r.position[2].x() / v.thrust_n;
  v.u_y = p.mass_kg * r.position[2].y() / v.thrust_n;
  return v;
}

}  // namespace quadtrack
