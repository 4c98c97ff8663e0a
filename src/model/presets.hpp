#pragma once
// Vehicle presets: a nominal vehicle (what the controllers know) and its rotors (the plant's actuator),
// each with the source of its numbers. A scenario selects one with `vehicle: {preset: NAME}` and may
// override any field of it (docs/ROTOR_FLIGHT.md flies every preset).
#include <string>
#include <vector>

#include "model/actuator.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

struct VehiclePreset {
  std::string name;
  std::string source;  ///< where the numbers come from
  VehicleParams vehicle;
  ActuatorParams actuator;  ///< rotors mode
};

/// Every preset, in a fixed order.
const std::vector<VehiclePreset>& vehicle_presets();
/// The preset called `name`, or null.
const VehiclePreset* find_vehicle_preset(const std::string& name);

}  // namespace quadtrack
