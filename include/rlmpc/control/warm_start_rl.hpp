// Warm Start RL, the first RLMPC architecture ("RLMPC Design", equation WarmStartRLMPC): the
// applied voltage is the actor's output u_k = mu(s_k | theta^mu), s_k = [x_k, C_k(1,:)]
// (control/rlmpc_observation.hpp), with the actor bound at the amplifier's +-15 V and the actor
// initialised from the trained NNMPC (warm_start_actor below). Satisfies the Policy concept.
//
// The NNMPC's output is 12 tanh(z) and the actor's 15 tanh(z'): no affine change of the last
// layer makes them equal, so warm_start_actor copies the hidden layers (and the normalisation)
// exactly and refits the output layer by least squares to z' = atanh(12 tanh(z) / 15) on sample
// observations; with equal bounds the copy is exact. docs/rlmpc.md reports the residual.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <type_traits>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "rlmpc/control/input_range.hpp"
#include "rlmpc/control/rl_policy_types.hpp"
#include "rlmpc/control/rlmpc_observation.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/nn/mlp.hpp"

namespace rlmpc {

// The actor of Warm Start RL initialised from `nnmpc` (same architecture) with output bound
// `bound`. `observations` (kInputs x M, raw, un-normalised) are the states the fit should be
// good on, e.g. closed-loop samples of the NNMPC; ignored when the bounds are equal. Set-up
// code: allocates; throws std::invalid_argument on a non-positive or infinite bound, a non-tanh output
// layer or too few observations for the fit.
template <typename Net>
  requires MlpNetwork<Net>
[[nodiscard]] Net warm_start_actor(const Net& nnmpc, typename Net::ScalarType bound,
                                   const Eigen::Matrix<typename Net::ScalarType, Net::kInputs, Eigen::Dynamic>& observations) {
  using Scalar = typename Net::ScalarType;
  constexpr int kLast = Net::kLayerCount - 1;
  using LastLayer = typename Net::template Layer<kLast>;
  static_assert(kLast >= 1, "warm_start_actor: the network needs a hidden layer");
  static_assert(std::is_same_v<typename LastLayer::ActivationType, Tanh> ||
                    std::is_same_v<typename LastLayer::ActivationType, TanhExact>,
                "warm_start_actor: the output layer must be tanh");
  if (!(bound > 0) || !std::isfinite(static_cast<double>(bound))) {
    RLMPC_THROW(std::invalid_argument, "warm_start_actor: the bound must be finite and > 0");
  }
  Net actor = nnmpc;
  actor.output_scale().setConstant(bound);
  if ((nnmpc.output_scale().array() == bound).all()) return actor;
  constexpr int kHidden = LastLayer::kInputs;
  constexpr int kOut = LastLayer::kOutputs;
  const Eigen::Index m = observations.cols();
  if (m < 4 * (kHidden + 1)) {
    RLMPC_THROW(std::invalid_argument, "warm_start_actor: need at least 4 (hidden + 1) observations for the refit");
  }
  // Hidden features h (the last layer's input) and the wanted pre-activations, in double.
  using MatrixXd = Eigen::MatrixXd;
  MatrixXd features(kHidden + 1, m);
  MatrixXd targets(kOut, m);
  constexpr int kBatch = 1;
  auto tape = std::make_unique<typename Net::template Tape<kBatch>>();
  for (Eigen::Index j = 0; j < m; ++j) {
    const Eigen::Matrix<Scalar, Net::kInputs, 1> s = observations.col(j);
    nnmpc.forward(s, *tape);
    features.col(j).head(kHidden) = tape->template layer_output<kLast - 1>().template cast<double>();
    features(kHidden, j) = 1.0;
    for (int o = 0; o < kOut; ++o) {
      const double u = static_cast<double>(tape->output()(o, 0));
      const double ratio = std::clamp(u / static_cast<double>(bound), -1.0 + 1e-9, 1.0 - 1e-9);
      targets(o, j) = std::atanh(ratio);
    }
  }
  // Least squares in the pre-activation (ridge-regularised: dead ReLUs give zero features),
  // then Gauss-Newton in volts on sum_i (bound tanh(theta' phi_i) - u_i)^2, which weighs the
  // samples by how much a pre-activation error moves the voltage.
  auto ridge_solve = [](MatrixXd gram, const MatrixXd& rhs) {
    gram.diagonal().array() += 1e-9 * (gram.diagonal().maxCoeff() + 1.0);
    return MatrixXd(gram.ldlt().solve(rhs));
  };
  MatrixXd solution = ridge_solve(features * features.transpose(), features * targets.transpose());
  const double b_out = static_cast<double>(bound);
  for (int iteration = 0; iteration < 8; ++iteration) {
    for (int o = 0; o < kOut; ++o) {
      Eigen::VectorXd residual(m);
      MatrixXd jacobian(kHidden + 1, m);
      for (Eigen::Index j = 0; j < m; ++j) {
        const double th = std::tanh(features.col(j).dot(solution.col(o)));
        const double u = b_out * std::tanh(targets(o, j));
        residual(j) = u - b_out * th;
        jacobian.col(j) = b_out * (1.0 - th * th) * features.col(j);
      }
      solution.col(o) += ridge_solve(jacobian * jacobian.transpose(), jacobian * residual);
    }
  }
  auto w = actor.template weights<kLast>();
  auto b = actor.template bias<kLast>();
  for (int o = 0; o < kOut; ++o) {
    for (int i = 0; i < kHidden; ++i) w(o, i) = static_cast<Scalar>(solution(i, o));
    b(o) = static_cast<Scalar>(solution(kHidden, o));
  }
  return actor;
}

// Actor: an rlmpc::Mlp with kInputs = 4 + (N / Factor + 1) and one tanh output scaled by the
// bound (the DDPG actor, rl/ddpg.hpp DdpgActor). The policy owns a copy of the actor (a few KiB):
// the trainer copies the learner's actor in with set_actor() after (or during) training.
template <typename Actor, int N = 50, int Factor = 10>
  requires MlpNetwork<Actor>
class WarmStartRl : public RlObservationPolicy<WarmStartRl<Actor, N, Factor>, Actor, N, Factor> {
 public:
  // The nested names (Scalar, Obs, kStates, kInputs, kHorizon, State, ReferenceWindow, Points,
  // Observation, Action, Input) are RlPolicyTypes<Actor, N, Factor>'s (control/rl_policy_types.hpp);
  // act() and act_from_points() are RlObservationPolicy's, forwarding to act_from_observation.
  using Types = RlPolicyTypes<Actor, N, Factor>;
  using typename Types::Action;
  using typename Types::Obs;
  using typename Types::Observation;
  using typename Types::Scalar;
  static_assert(Actor::kInputs == Obs::kSize && Actor::kOutputs == 1,
                "WarmStartRl: the actor maps [x (4); C points] to one voltage");

  // input_range: the validity range in the actor's normalised units (control/input_range.hpp;
  // the actor carries the NNMPC's input normalisation). Throws std::invalid_argument unless
  // finite and > 0.
  explicit WarmStartRl(const Actor& actor, double input_range = kDefaultInputRange)
      : actor_(actor), input_range_(input_range) {
    validate_input_range(input_range, "WarmStartRl");
  }

  // u = mu([x; C]) with C the downsampled x1 row of the window (act, act_from_points: the
  // base). InvalidInput (u = 0) on NaN/Inf or an observation outside the validity range.
  [[nodiscard]] Action act_from_observation(const Observation& s) const noexcept {
    Action a;
    if (!s.allFinite() || !within_input_range(actor_, s, input_range_)) {
      a.status = PolicyStatus::InvalidInput;
      return a;
    }
    a.u = actor_.forward(s);
    if (!a.u.allFinite()) {
      a.u.setZero();
      a.status = PolicyStatus::InvalidInput;
    }
    return a;
  }
  void reset() noexcept {}

  void set_actor(const Actor& actor) noexcept { actor_ = actor; }
  [[nodiscard]] const Actor& actor() const noexcept { return actor_; }
  [[nodiscard]] Scalar bound() const noexcept { return actor_.output_scale()(0); }
  [[nodiscard]] double input_range() const noexcept { return input_range_; }

 private:
  Actor actor_;
  double input_range_ = kDefaultInputRange;
};

}  // namespace rlmpc
