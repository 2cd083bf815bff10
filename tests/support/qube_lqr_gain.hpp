// K of u = -K x, the discrete LQR of the nominal QUBE (ZOH at the paper's Ts = 0.01 s, the
// paper's weights Q = diag(5, 5, 0, 0), R = 0.5), from the library's Riccati iteration
// (control/lqr_network.hpp, tested on its own against the Riccati equation). The io tests' LQR
// policy and the RLMPC tests' LQR-as-network both use it: a stabilising controller that does
// not depend on the MPC or on trained weights.
#pragma once

#include <Eigen/Core>

#include "rlmpc/control/lqr_network.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"

namespace rlmpc::test {

inline Eigen::Matrix<double, 1, 4> qube_lqr_gain() {
  const auto paper = qube_paper_mpc_settings<double>();
  return discrete_lqr_gain(discretize_zoh(QubeServo2<double>().linearized(), kQubePaperSampleTime),
                           paper.state_weight, paper.input_weight);
}

}  // namespace rlmpc::test
