#include "commands.hpp"
namespace quadtrack { int cmd_reproduce(const ReproduceOptions&) { return 1; } }
