// Umbrella header: everything rlmpc provides. Include single module headers instead to keep
// compile times short.
#pragma once

// model: plant parameters, nonlinear dynamics, linearization, ZOH discretization, RK4
#include "rlmpc/model/lti_model.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/rk4.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
