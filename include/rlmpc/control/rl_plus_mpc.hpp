// RL + MPC, the second RLMPC architecture ("RLMPC Design", equation RLMPCinput): the NNMPC
// keeps most of the control and the actor adds a bounded correction,
//   u_k = sat_15( f_nnmpc(x_k, C_k) + mu(s_k | theta^mu) ),   s_k = [x_k, C_k(1,:)],
// with the NNMPC bound at +-12 V, the actor at +-3 V and the sum saturated at the amplifier's
// +-15 V (reachable only if a network's bound is raised: 12 + 3 = 15). Satisfies the Policy
// concept; the untrained actor (last layer ~0, rl/ddpg_settings.hpp final_layer_init) makes it
// equal to the NNMPC.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include <Eigen/Core>

#include "rlmpc/control/input_range.hpp"
#include "rlmpc/control/rl_policy_types.hpp"
#include "rlmpc/control/rlmpc_observation.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/nn/mlp.hpp"

namespace rlmpc {

// Network: the NNMPC's network (x and the C points in, one voltage out, e.g. 10-128-1 with the
// 12 V output scale); Actor: the DDPG actor on the same observation (3 V bound). Both are
// rlmpc::Mlp and owned by the policy (copies; a few KiB each).
template <typename Network, typename Actor, int N = 50, int Factor = 10>
  requires MlpNetwork<Network> && MlpNetwork<Actor>
class RlPlusMpc : public RlObservationPolicy<RlPlusMpc<Network, Actor, N, Factor>, Actor, N, Factor> {
 public:
  // The nested names are RlPolicyTypes<Actor, N, Factor>'s (control/rl_policy_types.hpp); act()
  // and act_from_points() are RlObservationPolicy's, forwarding to act_from_observation.
  using Types = RlPolicyTypes<Actor, N, Factor>;
  using typename Types::Action;
  using typename Types::Input;
  using typename Types::Obs;
  using typename Types::Observation;
  using typename Types::Scalar;
  static_assert(std::is_same_v<typename Network::ScalarType, Scalar>, "RlPlusMpc: one Scalar for both networks");
  static_assert(Network::kInputs == Obs::kSize && Network::kOutputs == 1 && Actor::kInputs == Obs::kSize &&
                    Actor::kOutputs == 1,
                "RlPlusMpc: both networks map [x (4); C points] to one voltage");

  static constexpr double kDefaultSaturation = 15.0;  // the QUBE-Servo 2 amplifier [V]

  // saturation: finite and > 0 [V]; input_range: the validity range in the NNMPC network's
  // normalised units (control/input_range.hpp), finite and > 0. Throws std::invalid_argument.
  RlPlusMpc(const Network& nnmpc, const Actor& actor, Scalar saturation = Scalar(kDefaultSaturation),
            double input_range = kDefaultInputRange)
      : nnmpc_(nnmpc), actor_(actor), saturation_(saturation), input_range_(input_range) {
    if (!(saturation > 0) || !std::isfinite(static_cast<double>(saturation))) {
      RLMPC_THROW(std::invalid_argument, "RlPlusMpc: saturation must be finite and > 0");
    }
    validate_input_range(input_range, "RlPlusMpc");
  }

  // u = sat(nnmpc(s) + actor(s)). InvalidInput (u = 0) on NaN/Inf or an observation outside
  // the NNMPC network's validity range.
  [[nodiscard]] Action act_from_observation(const Observation& s) const noexcept {
    // ReLU may map NaN to 0: check the input, not only the output.
    if (!s.allFinite() || !within_input_range(nnmpc_, s, input_range_)) {
      Action a;
      a.status = PolicyStatus::InvalidInput;
      return a;
    }
    return compose(nnmpc_action(s), actor_.forward(s));
  }

  // The two parts, for the trainer (which adds exploration noise to the correction).
  [[nodiscard]] Input nnmpc_action(const Observation& s) const noexcept { return nnmpc_.forward(s); }
  [[nodiscard]] Input correction(const Observation& s) const noexcept { return actor_.forward(s); }
  // sat(base + correction) with the status rules of act().
  [[nodiscard]] Action compose(const Input& base, const Input& correction) const noexcept {
    Action a;
    const Input sum = base + correction;
    if (!sum.allFinite()) {
      a.status = PolicyStatus::InvalidInput;
      return a;
    }
    a.u = sum.cwiseMax(-saturation_).cwiseMin(saturation_);
    return a;
  }
  void reset() noexcept {}

  void set_actor(const Actor& actor) noexcept { actor_ = actor; }
  [[nodiscard]] const Actor& actor() const noexcept { return actor_; }
  [[nodiscard]] const Network& nnmpc() const noexcept { return nnmpc_; }
  [[nodiscard]] Scalar saturation() const noexcept { return saturation_; }
  [[nodiscard]] double input_range() const noexcept { return input_range_; }

 private:
  Network nnmpc_;
  Actor actor_;
  Scalar saturation_;
  double input_range_ = kDefaultInputRange;
};

}  // namespace rlmpc
