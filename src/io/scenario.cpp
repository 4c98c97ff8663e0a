#include "io/scenario.hpp"

namespace quadtrack {

std::string to_string(ControllerType t) {
  switch (t) {
    case ControllerType::underactuated_hinf: return "underactuated_hinf";
    case ControllerType::fully_actuated_hinf_mpcxyz: return "fully_actuated_hinf_mpcxyz";
    case ControllerType::cascade_pid: return "cascade_pid";
    case ControllerType::geometric_se3: return "geometric_se3";
  }
  return "?";
}

ControllerType controller_type_from_string(const std::string& name) {
  for (ControllerType t : {ControllerType::underactuated_hinf, ControllerType::fully_actuated_hinf_mpcxyz,
                           ControllerType::cascade_pid, ControllerType::geometric_se3})
    if (to_string(t) == name) return t;
  throw std::invalid_argument("unknown controller '" + name +
                              "': expected underactuated_hinf, fully_actuated_hinf_mpcxyz, cascade_pid or geometric_se3");
}

}  // namespace quadtrack
