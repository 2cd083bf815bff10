// Shared by the NNMPC tests: the paper's plant and DRMPC, and a seeded random 10-128-1 network
// (an untrained network is enough wherever only the wiring is tested).
#pragma once

#include <cstdint>
#include <memory>

#include "rlmpc/control/nnmpc.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/drmpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"

namespace rlmpc::test {

using PaperDrmpc = Drmpc<4, 1, 50, 10, double, 1>;

inline DiscreteLtiModel<4, 1> nnmpc_plant_model() {
  const QubeServo2<double> qube;
  return discretize_zoh(qube.linearized(), 0.01);
}

inline std::unique_ptr<PaperDrmpc> paper_drmpc() {
  return std::make_unique<PaperDrmpc>(nnmpc_plant_model(), qube_paper_mpc_settings<double>());
}

// He-initialised, with a non-trivial normalisation and the 12 V output scale.
inline NnmpcNetwork random_nnmpc_network(std::uint64_t seed = 3) {
  NnmpcNetwork net;
  net.initialize(seed, Initialization::PerActivation);
  for (int j = 0; j < NnmpcNetwork::kInputs; ++j) {
    net.input_offset()(j) = 0.1f * static_cast<float>(j % 3);
    net.input_scale()(j) = 0.5f + 0.25f * static_cast<float>(j % 4);
  }
  net.output_scale()(0) = 12.0f;
  return net;
}

}  // namespace rlmpc::test
