#pragma once
// Scenario → YAML text: the resolved scenario with every default filled in, so a run can be repeated
// from its own output (`quadtrack run DIR/scenario.yaml` reproduces it).
#include <string>

#include "experiments/scenario.hpp"

namespace quadtrack {

std::string scenario_to_yaml(const Scenario& s);

}  // namespace quadtrack
