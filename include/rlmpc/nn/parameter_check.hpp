// The one check of an Mlp's saved values (issue 15, "Hardening"): every trainable parameter and
// the affine stages must be finite, and every input scale > 0. The input stage is
// x_n = (x - input_offset) .* input_scale (nn/mlp.hpp): a zero scale drops that input, and
// every producer in the library (fit_input_normalization: 1 / std, lqr_tracking_network, the
// DDPG critics' 1 / action_bound) makes positive scales, so zero, negative or non-finite scales
// mean a corrupted or meaningless network. The output scale only has to be finite.
//
// Used by save_weights / load_weights (nn/weight_file.hpp), and so by Nnmpc::load, by the
// RLMPC trainer and the DDPG learner at set-up, and by train_supervised / train_nnmpc after a
// fit. Set-up code: allocates a string only to describe a problem.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/nn/mlp.hpp"

namespace rlmpc {
namespace detail {

template <typename Scalar>
const char* non_finite_name(Scalar v) {
  return std::isnan(v) ? "NaN" : v > 0 ? "+Inf" : "-Inf";
}

// Looks for the first problem among the values of a network of type Net held in raw arrays
// (offset and scale: kInputs, output_scale: kOutputs, parameters: kParameterCount, layout of
// nn/mlp.hpp: layer by layer W (Out x In, column-major), then b). On the first one it calls
// found(pieces...) with the pieces of its description (detail::message's pieces: e.g. "layer ",
// 1, " bias ", 3, " is ", "NaN") and returns true; false if there is none. The description is
// built only by the caller that wants it (parameter_problem), so that the check itself needs no
// strings and no heap (the freestanding build, core/error.hpp).
template <typename Net, typename Scalar, typename Found>
bool find_parameter_problem(const Scalar* input_offset, const Scalar* input_scale, const Scalar* output_scale,
                            const Scalar* parameters, Found&& found) {
  for (int i = 0; i < Net::kInputs; ++i) {
    if (!std::isfinite(input_offset[i])) {
      found("input offset ", i, " is ", non_finite_name(input_offset[i]));
      return true;
    }
  }
  for (int i = 0; i < Net::kInputs; ++i) {
    if (!std::isfinite(input_scale[i])) {
      found("input scale ", i, " is ", non_finite_name(input_scale[i]));
      return true;
    }
    if (!(input_scale[i] > 0)) {
      found("input scale ", i, " is ", input_scale[i] == 0 ? "0" : "negative",
            " (must be > 0: x_n = (x - offset) .* scale)");
      return true;
    }
  }
  for (int i = 0; i < Net::kOutputs; ++i) {
    if (!std::isfinite(output_scale[i])) {
      found("output scale ", i, " is ", non_finite_name(output_scale[i]));
      return true;
    }
  }
  for (int l = 0; l < Net::kLayerCount; ++l) {
    const int in = Net::kLayerInputs[static_cast<std::size_t>(l)];
    const int out = Net::kLayerOutputs[static_cast<std::size_t>(l)];
    const Scalar* w = parameters + Net::kLayerOffsets[static_cast<std::size_t>(l)];
    for (int i = 0; i < in * out; ++i) {
      if (!std::isfinite(w[i])) {
        found("layer ", l, " weight ", i, " (row ", i % out, ", column ", i / out, ") is ", non_finite_name(w[i]));
        return true;
      }
    }
    const Scalar* b = w + in * out;
    for (int i = 0; i < out; ++i) {
      if (!std::isfinite(b[i])) {
        found("layer ", l, " bias ", i, " is ", non_finite_name(b[i]));
        return true;
      }
    }
  }
  return false;
}

// The first problem, described as e.g. "layer 1 bias 3 is NaN", "layer 0 weight 17 (row 7,
// column 1) is +Inf", "input scale 2 is 0 (must be > 0)"; "" if none.
template <typename Net, typename Scalar>
std::string parameter_problem(const Scalar* input_offset, const Scalar* input_scale, const Scalar* output_scale,
                              const Scalar* parameters) {
  std::string text;
  find_parameter_problem<Net>(input_offset, input_scale, output_scale, parameters,
                              [&](const auto&... pieces) { text = message(pieces...); });
  return text;
}

}  // namespace detail

// The first problem of net's values (see above), or "" if it has none.
template <typename Scalar, typename... Layers>
[[nodiscard]] std::string parameter_problem(const Mlp<Scalar, Layers...>& net) {
  return detail::parameter_problem<Mlp<Scalar, Layers...>>(net.input_offset().data(), net.input_scale().data(),
                                                           net.output_scale().data(), net.parameter_data());
}

// True if net has none of the problems above (no strings: usable in the freestanding build).
template <typename Scalar, typename... Layers>
[[nodiscard]] bool parameters_valid(const Mlp<Scalar, Layers...>& net) noexcept {
  return !detail::find_parameter_problem<Mlp<Scalar, Layers...>>(
      net.input_offset().data(), net.input_scale().data(), net.output_scale().data(), net.parameter_data(),
      [](const auto&...) {});
}

// Throws std::invalid_argument("<what>: <problem>") if net has a problem (the freestanding
// build: calls rlmpc_error_handler, core/error.hpp).
template <typename Scalar, typename... Layers>
void check_parameters(const Mlp<Scalar, Layers...>& net, const char* what) {
  if (!parameters_valid(net)) {
    RLMPC_THROW_DETAIL(std::invalid_argument, what, detail::message(what, ": ", parameter_problem(net)));
  }
}

}  // namespace rlmpc
