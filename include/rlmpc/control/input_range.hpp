// The validity range of the network-based controllers (Nnmpc, WarmStartRl, RlPlusMpc, the
// recovery shield; docs/rlmpc.md "Plausibility"). A network is only meaningful near the data
// it was trained on, and its input normalisation (nn/mlp.hpp: x_n = (x - input_offset) .*
// input_scale, set by fit_input_normalization to the training data's mean and 1 / standard
// deviation) records where that is. An input is plausible when every normalised feature lies
// within +-range, i.e. within `range` standard deviations of the training mean:
//   |x_i - offset_i| <= range / scale_i.
// The default, 100, accepts every state the paper's runs visit and refuses absurd ones: for the
// shipped NNMPC (examples/weights) it is |theta| <= 86 rad, |alpha| <= 18 rad, |theta_dot| <=
// 376 rad/s, |alpha_dot| <= 485 rad/s, reference points within 76 rad (training data: |theta|
// <= 1.7, |alpha| <= 0.45 rad). Refused inputs give PolicyStatus::InvalidInput and u = 0.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"

namespace rlmpc {

inline constexpr double kDefaultInputRange = 100.0;  // normalised units (standard deviations)

// Throws std::invalid_argument unless range is finite and > 0. Set-up code.
inline void validate_input_range(double range, const char* who) {
  if (!(range > 0) || !std::isfinite(range)) {
    RLMPC_THROW(std::invalid_argument, detail::message(who, ": input_range must be finite and > 0, got ",
                                                range));
  }
}

// True if every feature of s, normalised by net's input normalisation, lies within +-range
// (false for NaN/Inf). Allocation-free, O(inputs).
template <typename Net, typename Features>
[[nodiscard]] bool within_input_range(const Net& net, const Eigen::MatrixBase<Features>& s,
                                      double range) noexcept {
  using S = typename Net::ScalarType;
  const S r = static_cast<S>(range);
  for (int i = 0; i < Net::kInputs; ++i) {
    const S z = (static_cast<S>(s(i)) - net.input_offset()(i)) * net.input_scale()(i);
    if (!(std::abs(z) <= r)) return false;
  }
  return true;
}

}  // namespace rlmpc
