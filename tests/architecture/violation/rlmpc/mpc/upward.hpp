#pragma once
#include "rlmpc/control/policy.hpp"
