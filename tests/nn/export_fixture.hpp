// The seeded networks shared by the header-export generator and the export test.
#pragma once

#include <cstdint>
#include <limits>

#include "rlmpc/nn/mlp.hpp"

namespace rlmpc::test {

using ExportFloatNet = Mlp<float, Dense<10, 128, ReLU>, Dense<128, 1, Tanh>>;
using ExportDoubleNet = Mlp<double, Dense<3, 8, TanhExact>, Dense<8, 8, ReLU>, Dense<8, 2, Identity>>;

template <typename Net>
void make_export_fixture(Net& net, std::uint64_t seed) {
  net.initialize(seed, Initialization::PerActivation);
  for (int i = 0; i < Net::kInputs; ++i) {
    net.input_offset()(i) = static_cast<typename Net::ScalarType>(0.1 * i - 0.3);
    net.input_scale()(i) = static_cast<typename Net::ScalarType>(1.0 / (1.0 + i));
  }
  net.output_scale().setConstant(typename Net::ScalarType(12));
  // Biases non-zero, negative zero and a denormal, to prove the literals are exact.
  net.parameters().tail(Net::kOutputs).setConstant(typename Net::ScalarType(-0.125));
  net.parameters()(1) = typename Net::ScalarType(-0.0);
  net.parameters()(2) = std::numeric_limits<typename Net::ScalarType>::denorm_min();
}

}  // namespace rlmpc::test
