// Dense (fully connected) layer specification for the fixed-size MLP: y = f(W x + b) with
// W of size Out x In and an activation tag f (nn/activation.hpp). The paper's NNMPC is
// Dense<10,128,ReLU> followed by Dense<128,1,Tanh> ("Neural Network Approximated MPC").
// A Dense is only a compile-time description; the weights live in the Mlp that uses it.
#pragma once

#include "rlmpc/nn/activation.hpp"

namespace rlmpc {

template <int In, int Out, typename ActivationT>
struct Dense {
  static_assert(In > 0 && Out > 0, "Dense layer sizes must be positive");
  static_assert(Activation<ActivationT>, "Dense needs an activation tag from nn/activation.hpp");
  using ActivationType = ActivationT;
  static constexpr int kInputs = In;
  static constexpr int kOutputs = Out;
  static constexpr int kWeightCount = In * Out;
  // Stored layout inside the network's parameter array: W (column-major) then b.
  static constexpr int kParameterCount = In * Out + Out;
};

}  // namespace rlmpc
