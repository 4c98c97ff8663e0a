#include "experiments/scenario.hpp"

namespace quadtrack {

}  // namespace quadtrack
