// Copying and averaging parameters between networks of the same shape: DDPG's target networks
// (soft update, "Reinforcement learning" section of the paper: theta' <- tau theta + (1-tau) theta')
// and warm starts. Allocation-free and noexcept.
#pragma once

#include "rlmpc/nn/mlp.hpp"

namespace rlmpc {

// dst = src: trainable parameters and the non-trainable input/output affine stages.
template <typename Scalar, typename... Layers>
void copy_parameters(Mlp<Scalar, Layers...>& dst, const Mlp<Scalar, Layers...>& src) noexcept {
  dst.parameters() = src.parameters();
  dst.input_offset() = src.input_offset();
  dst.input_scale() = src.input_scale();
  dst.output_scale() = src.output_scale();
}

// Copies between precisions (e.g. train in double, deploy in float). Values are rounded.
template <typename ScalarDst, typename ScalarSrc, typename... Layers>
  requires(!std::is_same_v<ScalarDst, ScalarSrc>)
void copy_parameters(Mlp<ScalarDst, Layers...>& dst, const Mlp<ScalarSrc, Layers...>& src) noexcept {
  dst.parameters() = src.parameters().template cast<ScalarDst>();
  dst.input_offset() = src.input_offset().template cast<ScalarDst>();
  dst.input_scale() = src.input_scale().template cast<ScalarDst>();
  dst.output_scale() = src.output_scale().template cast<ScalarDst>();
}

// target = tau * source + (1 - tau) * target for the trainable parameters (tau in [0, 1]);
// the affine stages are constants, copied from source.
template <typename Scalar, typename... Layers>
void soft_update(Mlp<Scalar, Layers...>& target, const Mlp<Scalar, Layers...>& source, Scalar tau) noexcept {
  auto t = target.parameters();
  t = tau * source.parameters() + (Scalar(1) - tau) * t;
  target.input_offset() = source.input_offset();
  target.input_scale() = source.input_scale();
  target.output_scale() = source.output_scale();
}

}  // namespace rlmpc
