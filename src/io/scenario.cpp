#include "io/scenario.hpp"

namespace quadtrack {

}  // namespace quadtrack
