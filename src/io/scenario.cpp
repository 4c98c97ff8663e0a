#include "io/scenario.hpp"

namespace quadtrack {

std::string to_string(ControllerType t) {
  switch (t) {
    case ControllerType::underactuated_hinf: return "underactuated_hinf";
    case ControllerType::fully_actuated_hinf_mpcxyz: return "fully_actuated_hinf_mpcxyz";
  }
  return "?";
}

}  // namespace quadtrack
