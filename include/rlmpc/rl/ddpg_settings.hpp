// Every hyper-parameter of the DDPG / TD3 learner (rl/ddpg.hpp) in one plain struct.
// The paper ("RLMPC Design") does not list its DDPG hyper-parameters; the defaults are those of
// DDPG (Lillicrap et al. 2015, "Continuous control with deep reinforcement learning", section 7)
// and, for the TD3 switch, of TD3 (Fujimoto et al. 2018, "Addressing function approximation
// error in actor-critic methods"). The batch size and the replay capacity are template
// parameters of the learner, because they size its static memory (Lillicrap: 64 and 10^6).
#pragma once

#include <cstdint>
#include <limits>
#include <stdexcept>

#include "rlmpc/core/error.hpp"
#include "rlmpc/rl/exploration_noise.hpp"

namespace rlmpc {

template <typename Scalar = double>
struct DdpgSettings {
  // Discount gamma of the TD target y = r + gamma (1 - done) Q'(s', mu'(s')). Lillicrap: 0.99.
  Scalar discount = Scalar(0.99);
  // Soft target update theta' <- tau theta + (1 - tau) theta' after every update. Lillicrap: 0.001.
  Scalar target_smoothing = Scalar(0.001);
  // Adam step sizes. Lillicrap: 1e-4 (actor) and 1e-3 (critic).
  Scalar actor_learning_rate = Scalar(1e-4);
  Scalar critic_learning_rate = Scalar(1e-3);
  // |a| <= action_bound: the actor's output is action_bound * tanh(.) and explore() clips to it.
  // (The paper: 15 V for Warm Start RL, 3 V for the actor of RL + MPC.)
  Scalar action_bound = Scalar(1);
  // update() does nothing until the buffer holds max(warmup_steps, Batch) transitions.
  int warmup_steps = 1000;
  // If > 0, each network's gradient is rescaled to at most this Euclidean norm before the Adam
  // step (after it is computed on the whole batch). 0 disables clipping.
  Scalar gradient_clip_norm = Scalar(0);
  // If > 0, the last layer of the actor and of the critic(s) is re-drawn uniformly from
  // [-final_layer_init, final_layer_init] after the library's He initialization, so that the
  // initial policy outputs ~0 and the initial Q ~0 (Lillicrap: 3e-3). With RL + MPC this makes
  // the untrained controller equal to the NNMPC.
  Scalar final_layer_init = Scalar(3e-3);
  // Exploration noise added by explore(). Its scale, min_scale and mean are FRACTIONS OF
  // action_bound (so the same settings fit a 15 V and a 3 V actor). Lillicrap: OU, theta 0.15,
  // sigma 0.2; time_step should be the control sample time.
  NoiseSettings<Scalar> noise = {};

  // Anchor of the actor (beyond DDPG; the behaviour-cloning term of TD3+BC, Fujimoto and Gu
  // 2021, taken against a fixed reference policy mu_0 instead of the stored actions). If > 0,
  // the actor minimises
  //   -J + anchor_weight * 1/M sum_i ||mu(s_i) - mu_0(s_i)||^2 / action_bound^2
  // with mu_0 the anchor: the actor at construction or as given to set_actor (Warm Start RL: the
  // NNMPC refit) or set_anchor. It keeps a full-authority actor near the policy it started from
  // while the critic is still poor. 0 = the paper's DDPG (no anchor term, no extra cost).
  Scalar anchor_weight = Scalar(0);

  // TD3 (Fujimoto et al. 2018) instead of DDPG: twin critics with the minimum in the TD target,
  // target policy smoothing, delayed actor and target updates.
  bool twin_delayed = false;
  Scalar target_policy_noise = Scalar(0.2);  // sigma of the smoothing noise, fraction of the bound
  Scalar target_noise_clip = Scalar(0.5);    // the smoothing noise is clipped to +-this fraction
  int policy_delay = 2;                      // actor and targets updated every policy_delay updates

  // Flush subnormal floats to zero during update() (nn/flush_denormals.hpp: a scope that
  // restores the caller's mode on return). Adam's moments of weights with zero gradient decay
  // into the subnormal range in long runs, where every operation on them is microcoded: the
  // update then slows down several times. false keeps IEEE gradual underflow.
  bool flush_denormals = true;

  // Seeds the networks' initialization, the replay sampling and both noise processes.
  std::uint64_t seed = 0;
};

// Throws std::invalid_argument with the offending field's name if a setting is out of range.
template <typename Scalar>
void validate(const DdpgSettings<Scalar>& s) {
  auto require = [](bool ok, const char* message) {
    if (!ok) RLMPC_THROW(std::invalid_argument, message);
  };
  require(s.discount >= 0 && s.discount <= 1, "DdpgSettings: discount must lie in [0, 1]");
  require(s.target_smoothing > 0 && s.target_smoothing <= 1,
          "DdpgSettings: target_smoothing must lie in (0, 1]");
  require(s.actor_learning_rate >= 0 && s.critic_learning_rate >= 0,
          "DdpgSettings: learning rates must be >= 0");
  require(s.action_bound > 0, "DdpgSettings: action_bound must be > 0");
  require(s.warmup_steps >= 0, "DdpgSettings: warmup_steps must be >= 0");
  require(s.gradient_clip_norm >= 0, "DdpgSettings: gradient_clip_norm must be >= 0 (0: off)");
  require(s.final_layer_init >= 0, "DdpgSettings: final_layer_init must be >= 0 (0: off)");
  require(s.target_policy_noise >= 0 && s.target_noise_clip >= 0,
          "DdpgSettings: target_policy_noise and target_noise_clip must be >= 0");
  require(s.policy_delay >= 1, "DdpgSettings: policy_delay must be >= 1");
  require(s.anchor_weight >= 0 && s.anchor_weight < std::numeric_limits<Scalar>::infinity(),
          "DdpgSettings: anchor_weight must be finite and >= 0 (0: off)");
}

}  // namespace rlmpc
