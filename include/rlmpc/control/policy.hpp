// Deprecated location (rlmpc 0.1): the Policy contract moved to rlmpc/core/policy.hpp, below
// every module that satisfies or consumes it (docs/architecture.md, "Layers"). This forwarding
// header keeps existing includes compiling and will be removed in 0.3.
#pragma once

#include "rlmpc/core/policy.hpp"
