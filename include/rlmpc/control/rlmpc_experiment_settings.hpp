// The settings of one run of the paper's Algorithm 1 (control/rlmpc_training_run.hpp): the two
// phases' lengths, the learner, the safety layer, the checkpoint selection and rollback
// (control/rlmpc_checkpoint.hpp), and the two plants (the nominal "simulation" and the "real
// world", io/lab_profile.hpp). Plain data; validate() throws std::invalid_argument naming the
// field. The defaults are examples/train_rlmpc's (the short CI run: 3 + 5 episodes); the
// paper's run is 50 + 300 (examples/config/table3.toml).
//
// rlmpc_learner_settings / rlmpc_trainer_settings map them to the library's DdpgSettings and
// RlmpcTrainerSettings for one architecture and seed.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "rlmpc/control/rlmpc_checkpoint.hpp"
#include "rlmpc/control/rlmpc_trainer.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/qube_offset_free_settings.hpp"
#include "rlmpc/rl/ddpg_settings.hpp"

namespace rlmpc {

struct RlmpcExperimentSettings {
  int pretrain_episodes = 3;     // phase 1: critic pre-training on the nominal model (actor frozen), >= 0
  int lab_episodes = 5;          // phase 2: both learn on the lab plant, >= 1
  // The learner.
  bool td3 = true;               // TD3's twin critics, smoothing and delayed actor (false: plain DDPG)
  int critic_layers = 1;         // hidden layers of the critic: 1 (1x128) or 2 (2x128)
  float actor_lr = 1e-5f;        // Adam step of the RL + MPC actor in the lab, [0, 1]
  float warm_actor_lr = 1e-5f;   // the same for Warm Start RL, [0, 1]
  float critic_lr = 1e-3f;       // Adam step of the critic(s), (0, 1]
  float tau = 0.005f;            // soft target update, (0, 1]
  float reward_scale = 0.1f;     // rewards are stored x this (critic scale), > 0
  float anchor = 1000.0f;        // Warm Start RL: anchor weight to the NNMPC (DdpgSettings::anchor_weight), >= 0
  float plus_anchor = 0.0f;      // RL + MPC: anchor weight to the initial correction, >= 0
  int updates_per_step = 1;      // learner updates per training step (0: no learning), [0, 1000]
  bool flush_denormals = true;   // FTZ/DAZ in the learner's update (the caller flushes the rest)
  // Safety (control/safety_supervisor.hpp, control/recovery_shield.hpp).
  float lookahead = 0.0f;        // soft-range lookahead [s] (0: the paper's table), [0, 1]
  bool shield = true;            // the recovery shield
  int shield_horizon = 50;       // its prediction horizon [steps], >= 1
  float recovery_rate = 0.5f;    // [rad/s] of the recovery reference (infinity: the paper's reset), > 0
  float shield_alpha = 0.45f;    // limits of its predicted fallback trajectory [rad], (0, hard limit]
  float shield_theta = 1.8f;
  bool shield_nonlinear = true;  // nonlinear nominal model in the shield (false: A, B)
  // Which lab actor is deployed, rollback, the actor's step schedule.
  CheckpointSettings checkpoint{};
  // RL + MPC's base input (control/rl_base_input.hpp): the NNMPC (false, the paper) or the
  // offset-free MPC of `offset_free` on the nominal linearisation (true, issue 18's "RL on top of
  // the offset-free MPC"; Warm Start RL ignores it). The offset-free MPC row of the Table III
  // analog uses `offset_free` too. Its constructor refuses bad covariances.
  bool offset_free_base = false;
  OffsetFreeSettings<4, 1, 1, double> offset_free = qube_offset_free_settings<double>();
  // The plants: phase 1 and the NNMPC's observations on `simulation`, phase 2 and every
  // evaluation on `lab`.
  SimulatedQubeSettings<double> simulation = nominal_profile<double>();
  SimulatedQubeSettings<double> lab = lab_profile<double>();
};

// std::invalid_argument naming the field ("RlmpcExperimentSettings: tau must lie in (0, 1]").
inline void validate(const RlmpcExperimentSettings& s) {
  const auto fail = [](const char* what) {
    RLMPC_THROW_DETAIL(std::invalid_argument, what, detail::message("RlmpcExperimentSettings: ", what));
  };
  const auto in = [](float v, float lo, float hi, bool lo_open) {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
  };
  if (s.pretrain_episodes < 0) fail("pretrain_episodes must be >= 0");
  if (s.lab_episodes < 1) fail("lab_episodes must be >= 1");
  if (s.critic_layers != 1 && s.critic_layers != 2) fail("critic_layers must be 1 or 2");
  if (!in(s.actor_lr, 0, 1, false)) fail("actor_lr must lie in [0, 1]");
  if (!in(s.warm_actor_lr, 0, 1, false)) fail("warm_actor_lr must lie in [0, 1]");
  if (!in(s.critic_lr, 0, 1, true)) fail("critic_lr must lie in (0, 1]");
  if (!in(s.tau, 0, 1, true)) fail("tau must lie in (0, 1]");
  if (!(s.reward_scale > 0) || !std::isfinite(s.reward_scale)) fail("reward_scale must be finite and > 0");
  if (!(s.anchor >= 0) || !std::isfinite(s.anchor)) fail("anchor must be finite and >= 0");
  if (!(s.plus_anchor >= 0) || !std::isfinite(s.plus_anchor)) fail("plus_anchor must be finite and >= 0");
  if (s.updates_per_step < 0 || s.updates_per_step > 1000) fail("updates_per_step must lie in [0, 1000]");
  if (!in(s.lookahead, 0, 1, false)) fail("lookahead must lie in [0, 1] s");
  if (s.shield_horizon < 1) fail("shield_horizon must be >= 1");
  if (!(s.recovery_rate > 0)) fail("recovery_rate must be > 0 (infinity: the paper's reset)");
  if (!(s.shield_alpha > 0) || !std::isfinite(s.shield_alpha)) fail("shield_alpha must be finite and > 0");
  if (!(s.shield_theta > 0) || !std::isfinite(s.shield_theta)) fail("shield_theta must be finite and > 0");
#ifdef RLMPC_NO_EXCEPTIONS
  validate(s.checkpoint);  // the handler names the checkpoint's own check
#else
  try {
    validate(s.checkpoint);
  } catch (const std::invalid_argument& e) {
    RLMPC_THROW(std::invalid_argument, detail::message("RlmpcExperimentSettings: checkpoint: ", e.what()));
  }
#endif
}

// The learner of one phase: train_actor false in phase 1 (the actor frozen).
[[nodiscard]] inline DdpgSettings<float> rlmpc_learner_settings(RlmpcArchitecture arch, std::uint64_t seed,
                                                                bool train_actor, const RlmpcExperimentSettings& o) {
  DdpgSettings<float> s;
  const bool warm = arch == RlmpcArchitecture::WarmStartRl;
  s.action_bound = warm ? 15.0f : 3.0f;
  s.discount = 0.99f;
  s.target_smoothing = o.tau;
  s.actor_learning_rate = train_actor ? (warm ? o.warm_actor_lr : o.actor_lr) : 0.0f;
  s.anchor_weight = warm ? o.anchor : o.plus_anchor;
  s.twin_delayed = o.td3;
  s.critic_learning_rate = o.critic_lr;
  s.warmup_steps = 1000;
  s.gradient_clip_norm = 10.0f;
  s.noise.kind = NoiseKind::OrnsteinUhlenbeck;
  s.noise.scale = warm ? 0.02f : 0.1f;  // fractions of the bound: 0.3 V sigma for both
  s.noise.time_step = 0.01f;
  s.noise.episode_decay = 0.99f;
  s.noise.min_scale = warm ? 0.005f : 0.025f;
  s.flush_denormals = o.flush_denormals;
  s.seed = seed;
  return s;
}

// The trainer of one phase on `plant`. The shield predicts with the controller's own knowledge:
// the nominal model o.simulation.parameters (nonlinear by default, its linearisation with shield_nonlinear = false),
// never the lab profile's parameters, and the plant's actuation delay (the lab rig's one
// sample, a measurable property of the I/O).
[[nodiscard]] inline RlmpcTrainerSettings<float> rlmpc_trainer_settings(RlmpcArchitecture arch, std::uint64_t seed,
                                                                        const RlmpcExperimentSettings& o,
                                                                        const SimulatedQubeSettings<double>& plant) {
  constexpr double ts = 0.01;
  RlmpcTrainerSettings<float> s;
  s.architecture = arch;
  s.seed = seed;
  s.reward_scale = o.reward_scale;
  s.updates_per_step = o.updates_per_step;
  s.supervisor.constraints.soft_lookahead = o.lookahead;
  s.shield.enabled = o.shield;
  s.recovery_reference_rate = o.recovery_rate;
  s.shield.horizon = o.shield_horizon;
  s.shield.alpha_limit = o.shield_alpha;
  s.shield.theta_limit = o.shield_theta;
  s.shield.actuation_delay = plant.actuation_delay > 0 ? 1 : 0;
  const auto model = discretize_zoh(QubeServo2<double>(o.simulation.parameters).linearized(), ts).cast<float>();
  s.shield.a = model.A;
  s.shield.b = model.B;
  s.shield.nonlinear = o.shield_nonlinear;
  s.shield.sample_time = static_cast<float>(ts);
  return s;
}

}  // namespace rlmpc
