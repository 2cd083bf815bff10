// A known stabilising controller in the NNMPC's shape, for when no trained NNMPC exists yet (the
// stand-in of train_rlmpc) and as a known answer in tests and benchmarks:
//   discrete_lqr_gain(model, Q, R)        K of the infinite-horizon discrete LQR (Riccati iteration)
//   lqr_tracking_network<Net>(K, bound)   u = bound tanh(-K (x - [c0, 0, 0, 0]) / bound) as an Mlp
// The network takes the NNMPC's input [x (4 states), c0 = the first reference point, ...] and
// writes the law exactly with two ReLU units carrying +v and -v of v = -K x + K_0 c0 (the other
// hidden units stay dead) and a tanh output: 12 tanh(v / 12) is linear near 0 and saturates
// smoothly at the NNMPC's 12 V, like the trained network. Set-up code: may throw.
#pragma once

#include <cmath>
#include <stdexcept>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "rlmpc/core/error.hpp"
#include "rlmpc/model/lti_model.hpp"
#include "rlmpc/nn/mlp.hpp"

namespace rlmpc {

// K (NU x NX) with u = -K x minimising sum x' Q x + u' R u for x(k+1) = A x + B u, from the
// Riccati iteration P <- Q + A' P A - A' P B (R + B' P B)^-1 B' P A started at P = Q, until the
// relative change of P is below `tolerance`. Throws std::invalid_argument if R + B' P B is not
// invertible and std::runtime_error if P does not converge within max_iterations (e.g. (A, B)
// not stabilisable). Q and R: any expression of their size (they take the model's Scalar).
template <int NX, int NU, typename Scalar>
[[nodiscard]] Eigen::Matrix<Scalar, NU, NX> discrete_lqr_gain(const DiscreteLtiModel<NX, NU, Scalar>& model,
                                                             const std::type_identity_t<Eigen::Matrix<Scalar, NX, NX>>& q,
                                                             const std::type_identity_t<Eigen::Matrix<Scalar, NU, NU>>& r,
                                                             int max_iterations = 100000,
                                                             Scalar tolerance = Scalar(1e-12)) {
  static_assert(std::is_floating_point_v<Scalar>, "discrete_lqr_gain needs a floating-point Scalar");
  const auto& a = model.A;
  const auto& b = model.B;
  Eigen::Matrix<Scalar, NX, NX> p = q;
  auto gain = [&](const Eigen::Matrix<Scalar, NX, NX>& pk) {
    const Eigen::Matrix<Scalar, NU, NU> s = r + b.transpose() * pk * b;
    const Eigen::FullPivLU<Eigen::Matrix<Scalar, NU, NU>> lu(s);
    if (!lu.isInvertible()) RLMPC_THROW(std::invalid_argument, "discrete_lqr_gain: R + B' P B is singular");
    return Eigen::Matrix<Scalar, NU, NX>(lu.solve(b.transpose() * pk * a));
  };
  for (int i = 0; i < max_iterations; ++i) {
    const Eigen::Matrix<Scalar, NX, NX> next = q + a.transpose() * p * a - (a.transpose() * p * b) * gain(p);
    if (!next.allFinite()) break;
    const Scalar change = (next - p).cwiseAbs().maxCoeff();
    p = next;
    if (change <= tolerance * (Scalar(1) + p.cwiseAbs().maxCoeff())) return gain(p);
  }
  RLMPC_THROW(std::runtime_error,
      "discrete_lqr_gain: the Riccati iteration did not converge (is (A, B) stabilisable?)");
}

// The LQR tracking law of the header comment as `Net` (an rlmpc::Mlp of two layers: ReLU hidden
// with >= 2 units, one tanh output; >= 5 inputs: the 4 states, then c0). `input_scale` is stored
// as the network's input normalisation (x_n = x .* input_scale, offset 0) and divided out of the
// weights, so the law is the same for any scale: an actor warm-started from this network
// inherits a normalisation of the typical magnitudes. Throws std::invalid_argument on a
// non-positive bound or a non-positive or non-finite scale.
template <typename Net>
  requires MlpNetwork<Net>
[[nodiscard]] Net lqr_tracking_network(const Eigen::Matrix<double, 1, 4>& k, typename Net::ScalarType bound,
                                       const typename Net::Input& input_scale = Net::Input::Ones()) {
  using Scalar = typename Net::ScalarType;
  static_assert(Net::kLayerCount == 2, "lqr_tracking_network: a network with one hidden layer");
  static_assert(std::is_same_v<typename Net::template Layer<0>::ActivationType, ReLU>,
                "lqr_tracking_network: the hidden layer must be ReLU");
  static_assert(std::is_same_v<typename Net::template Layer<1>::ActivationType, Tanh> ||
                    std::is_same_v<typename Net::template Layer<1>::ActivationType, TanhExact>,
                "lqr_tracking_network: the output layer must be tanh");
  static_assert(Net::template Layer<0>::kOutputs >= 2 && Net::kOutputs == 1 && Net::kInputs >= 5,
                "lqr_tracking_network: >= 5 inputs ([x, c0, ...]), >= 2 hidden units, one output");
  if (!(bound > 0) || !std::isfinite(static_cast<double>(bound))) {
    RLMPC_THROW(std::invalid_argument, "lqr_tracking_network: the bound must be finite and > 0");
  }
  if (!(input_scale.array() > Scalar(0)).all() || !input_scale.allFinite()) {
    RLMPC_THROW(std::invalid_argument, "lqr_tracking_network: the input scale must be finite and > 0");
  }
  Net net;  // every parameter 0, offset 0
  net.input_scale() = input_scale;
  auto w0 = net.template weights<0>();
  for (int j = 0; j < 4; ++j) {
    w0(0, j) = static_cast<Scalar>(-k(j) / static_cast<double>(input_scale(j)));
    w0(1, j) = static_cast<Scalar>(k(j) / static_cast<double>(input_scale(j)));
  }
  w0(0, 4) = static_cast<Scalar>(k(0) / static_cast<double>(input_scale(4)));  // + K_0 c0
  w0(1, 4) = static_cast<Scalar>(-k(0) / static_cast<double>(input_scale(4)));
  auto w1 = net.template weights<1>();
  w1(0, 0) = Scalar(1) / bound;
  w1(0, 1) = Scalar(-1) / bound;
  net.output_scale().setConstant(bound);
  return net;
}

}  // namespace rlmpc
