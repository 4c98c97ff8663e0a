#include "model/vehicle.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadtrack {

void VehicleParams::validate() const {
  auto fail = [](const char* what, double v) {
    std::ostringstream os;
    os << "vehicle: " << what << " must be finite and > 0, got " << v;
    throw std::invalid_argument(os.str());
  };
  if (!(std::isfinite(mass_kg) && mass_kg > 0)) fail("mass_kg", mass_kg);
  if (!(std::isfinite(arm_length_m) && arm_length_m > 0)) fail("arm_length_m", arm_length_m);
  if (!(std::isfinite(gravity_mps2) && gravity_mps2 > 0)) fail("gravity_mps2", gravity_mps2);
  for (int i = 0; i < 3; ++i) {
    if (!(std::isfinite(inertia_kgm2[i]) && inertia_kgm2[i] > 0)) fail("inertia_kgm2", inertia_kgm2[i]);
  }
}

}  // namespace quadtrack
