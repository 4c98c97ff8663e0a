#include "control/virtual_vehicle.hpp"

namespace quadtrack {

VirtualReference virtual_reference(const Setpoint& r, const VehicleParams& p, ReferenceThrust thrust) {
  VirtualReference v;
  v.thrust_n = thrust == ReferenceThrust::tilted
                   ? p.mass_kg * (r.acceleration_mps2 + Eigen::Vector3d(0, 0, p.gravity_mps2)).norm()
                   : p.mass_kg * (p.gravity_mps2 + r.acceleration_mps2.z());
  v.u_x = p.mass_kg * r.acceleration_mps2.x() / v.thrust_n;
  v.u_y = p.mass_kg * r.acceleration_mps2.y() / v.thrust_n;
  return v;
}

}  // namespace quadtrack
