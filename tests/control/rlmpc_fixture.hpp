// Test fixture for the RLMPC tests: a hand-built "NNMPC" network that is an LQR tracking
// controller saturating smoothly at 12 V, u = 12 tanh(-K (x - [c0, 0, 0, 0]) / 12), written as a
// 10-H-1 ReLU/tanh Mlp (two ReLU units carry +v and -v, v = -K x + K_0 c0). K is the discrete LQR
// gain of the nominal QUBE (ZOH, Ts = 0.01 s, Q = diag(5, 5, 0, 0), R = 0.5) from a Riccati
// iteration, independent of the library's MPC (tests/support/qube_lqr_gain.hpp and
// control/lqr_network.hpp, tested on its own). It stabilises the plant, so the supervisor really reaches Training, without depending
// on the shipped NNMPC weights.
#pragma once

#include <Eigen/Dense>

#include "rlmpc/control/lqr_network.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/rl/ddpg.hpp"
#include "support/qube_lqr_gain.hpp"

namespace rlmpc::test {

// The LQR-as-network of the header comment; `Hidden` >= 2 (unused units stay dead).
template <typename Scalar, int Hidden = 32>
DdpgActor<Scalar, 10, 1, Hidden> lqr_network(Scalar bound = Scalar(12)) {
  return lqr_tracking_network<DdpgActor<Scalar, 10, 1, Hidden>>(qube_lqr_gain(), bound);
}

}  // namespace rlmpc::test
