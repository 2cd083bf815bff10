// DDPG (Lillicrap et al. 2015) with static memory, and TD3 (Fujimoto et al. 2018) behind a
// switch: the learner of the paper's RLMPC ("Neural Network Approximated MPC (NNMPC) and
// Reinforcement Learning", equation of grad_theta J; "RLMPC Design", Algorithm 1).
//
//   critic:  minimise  L(theta^Q) = 1/M sum_i (Q(s_i, a_i) - y_i)^2,
//            y_i = r_i + gamma (1 - done_i) Q'(s'_i, mu'(s'_i))
//   actor:   ascend    J(theta^mu) = 1/M sum_i Q(s_i, mu(s_i)),
//            grad J = 1/M sum_i dQ/da(s_i, mu(s_i)) dmu/dtheta(s_i)
//   targets: theta' <- tau theta + (1 - tau) theta'
// TD3: two critics, y uses min(Q'_1, Q'_2) at a' = clip(mu'(s') + clip(eps, -c, c), -b, b),
// eps ~ N(0, sigma^2); the actor (on Q_1) and all targets are updated every policy_delay steps.
//
// The critic is a plain Mlp whose input is [s; a] (the action joined at the input, as in TD3):
// dQ/da is then the critic's input gradient restricted to the action rows. Lillicrap et al.
// joined the action at the second layer; see docs/rl.md for the comparison.
//
// Everything (networks, target copies, Adam moments, replay buffer, batch matrices, tapes,
// gradients) is a member: constructing the learner allocates nothing (on a hosted system create
// it once at set-up with std::make_unique, it is large; on a microcontroller place it in static
// memory). act(), explore(), observe() and update() never allocate, throw or print.
//
// NaN-safe (issue 15): the networks given at set-up (set_actor, set_anchor, set_critic,
// set_observation_normalization) must be finite with input scales > 0 (std::invalid_argument
// naming the layer, nn/parameter_check.hpp); observe() refuses a non-finite transition; update()
// never steps on a NaN/Inf target, loss or gradient (DdpgStatus::NonFinite, nothing changed), so
// no NaN reaches the learned weights.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/nn/activation.hpp"
#include "rlmpc/nn/dense.hpp"
#include "rlmpc/nn/flush_denormals.hpp"
#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/nn/optimizer.hpp"
#include "rlmpc/nn/parameter_check.hpp"
#include "rlmpc/nn/parameter_transfer.hpp"
#include "rlmpc/rl/ddpg_settings.hpp"
#include "rlmpc/rl/exploration_noise.hpp"
#include "rlmpc/rl/random.hpp"
#include "rlmpc/rl/replay_buffer.hpp"

namespace rlmpc {

// The paper's actor: StateDim-Hidden(ReLU)-ActionDim(tanh), scaled by the action bound.
template <typename Scalar, int StateDim, int ActionDim = 1, int Hidden = 128>
using DdpgActor = Mlp<Scalar, Dense<StateDim, Hidden, ReLU>, Dense<Hidden, ActionDim, Tanh>>;

// Default critic: Q([s; a]) with two ReLU hidden layers.
template <typename Scalar, int StateDim, int ActionDim = 1, int Hidden = 128>
using DdpgCritic = Mlp<Scalar, Dense<StateDim + ActionDim, Hidden, ReLU>,
                       Dense<Hidden, Hidden, ReLU>, Dense<Hidden, 1, Identity>>;

// The cheaper critic: one ReLU hidden layer.
template <typename Scalar, int StateDim, int ActionDim = 1, int Hidden = 128>
using DdpgCriticOneHidden =
    Mlp<Scalar, Dense<StateDim + ActionDim, Hidden, ReLU>, Dense<Hidden, 1, Identity>>;

enum class DdpgStatus : std::uint8_t {
  Updated,    // the critic(s) took a step; see actor_updated for the actor and targets
  WarmingUp,  // too few transitions yet: nothing changed
  NonFinite,  // a target, loss or gradient was NaN/Inf: the step was skipped, nothing changed
};

[[nodiscard]] constexpr const char* to_string(DdpgStatus status) {
  switch (status) {
    case DdpgStatus::Updated: return "updated";
    case DdpgStatus::WarmingUp: return "warming up";
    case DdpgStatus::NonFinite: return "non-finite";
  }
  return "unknown";
}

// What one update() did. Losses and means are over the sampled batch; NaN when not computed.
template <typename Scalar>
struct DdpgDiagnostics {
  DdpgStatus status = DdpgStatus::WarmingUp;
  bool actor_updated = false;
  Scalar critic_loss = std::numeric_limits<Scalar>::quiet_NaN();      // MSE of critic 1 before its step
  Scalar mean_q = std::numeric_limits<Scalar>::quiet_NaN();           // mean Q_1(s, a) before the step
  Scalar mean_target = std::numeric_limits<Scalar>::quiet_NaN();      // mean TD target y
  Scalar actor_objective = std::numeric_limits<Scalar>::quiet_NaN();  // mean Q_1(s, mu(s)) before the actor step
  Scalar critic_gradient_norm = std::numeric_limits<Scalar>::quiet_NaN();  // before clipping
  Scalar actor_gradient_norm = std::numeric_limits<Scalar>::quiet_NaN();   // before clipping
  Scalar anchor_loss = std::numeric_limits<Scalar>::quiet_NaN();  // the anchor term (anchor_weight > 0)
};

// Actor: an Mlp with kInputs = state dimension, kOutputs = action dimension, whose last layer
// is tanh (so that output_scale = action_bound bounds it). Critic: an Mlp with
// kInputs = state + action dimension and one output. Capacity: replay buffer size. Batch: the
// minibatch size M.
template <typename Scalar, typename Actor, typename Critic, int Capacity, int Batch>
class Ddpg {
  static_assert(MlpNetwork<Actor> && MlpNetwork<Critic>, "Ddpg: actor and critic must be rlmpc::Mlp");
  static_assert(std::is_same_v<typename Actor::ScalarType, Scalar> &&
                    std::is_same_v<typename Critic::ScalarType, Scalar>,
                "Ddpg: the networks must use the learner's Scalar");
  static_assert(Critic::kInputs == Actor::kInputs + Actor::kOutputs,
                "Ddpg: the critic's input is [state; action]");
  static_assert(Critic::kOutputs == 1, "Ddpg: the critic has one output, Q(s, a)");
  static_assert(std::is_same_v<typename Actor::template Layer<Actor::kLayerCount - 1>::ActivationType, Tanh> ||
                    std::is_same_v<typename Actor::template Layer<Actor::kLayerCount - 1>::ActivationType, TanhExact>,
                "Ddpg: the actor's last layer must be tanh (the output is bound * tanh)");
  static_assert(Batch > 0, "Ddpg: the batch size must be positive");

 public:
  static constexpr int kStateDim = Actor::kInputs;
  static constexpr int kActionDim = Actor::kOutputs;
  static constexpr int kCriticInputs = Critic::kInputs;
  static constexpr int kBatch = Batch;
  static constexpr int kCapacity = Capacity;

  using ActorNetwork = Actor;
  using CriticNetwork = Critic;
  using State = Eigen::Matrix<Scalar, kStateDim, 1>;
  using Action = Eigen::Matrix<Scalar, kActionDim, 1>;
  using Buffer = ReplayBuffer<Scalar, kStateDim, kActionDim, Capacity>;
  using Item = typename Buffer::Item;
  using Sample = typename Buffer::template Sample<Batch>;
  using Row = Eigen::Matrix<Scalar, 1, Batch>;
  using StateBatch = Eigen::Matrix<Scalar, kStateDim, Batch>;
  using ActionBatch = Eigen::Matrix<Scalar, kActionDim, Batch>;
  using CriticInputBatch = Eigen::Matrix<Scalar, kCriticInputs, Batch>;
  // A parameter gradient: a view of the learner's own storage (std::array members, so that
  // constructing the learner allocates nothing, also on a heap-free microcontroller).
  using Gradient = Eigen::Map<Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>;
  using ConstGradient = Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>;
  using Settings = DdpgSettings<Scalar>;

  // Validates the settings (std::invalid_argument), initializes the networks from the seed
  // (He for ReLU layers, then the last layers as settings.final_layer_init says), sets the
  // actor's output scale to the bound and copies every network into its target.
  explicit Ddpg(const Settings& settings = {})
      : settings_(checked(settings)),
        noise_(scaled_noise(settings), mix(settings.seed, 1)),
        sample_rng_(mix(settings.seed, 2)),
        target_noise_rng_(mix(settings.seed, 3)) {
    RandomEngine init_rng(mix(settings.seed, 4));
    learned_.actor.initialize(mix(settings.seed, 5), Initialization::PerActivation);
    reinitialize_last_layer(learned_.actor, init_rng);
    for (int i = 0; i < 2; ++i) {
      learned_.critic[i].initialize(mix(settings.seed, 6 + static_cast<std::uint64_t>(i)), Initialization::PerActivation);
      reinitialize_last_layer(learned_.critic[i], init_rng);
    }
    learned_.actor.output_scale().setConstant(settings_.action_bound);
    const Scalar inverse_bound = Scalar(1) / settings_.action_bound;
    for (auto& c : learned_.critic) c.input_scale().template tail<kActionDim>().setConstant(inverse_bound);
    apply_learning_rates(settings_.actor_learning_rate, settings_.critic_learning_rate);
    sync_targets();
    anchor_ = learned_.actor;
  }

  // ---- acting (hot path) ----

  // The deterministic policy mu(s), within +-action_bound.
  [[nodiscard]] Action act(const State& s) const noexcept { return learned_.actor.forward(s); }

  // mu(s) plus exploration noise, clipped to +-action_bound.
  [[nodiscard]] Action explore(const State& s) noexcept {
    const Scalar b = settings_.action_bound;
    return (learned_.actor.forward(s) + noise_.sample()).cwiseMax(-b).cwiseMin(b);
  }

  // Start of an episode: restarts the OU process and decays the noise scale per episode.
  void reset_episode() noexcept { noise_.reset(); }

  // Stores a transition. `action` must be the action the learner's actor is trained for (with
  // RL + MPC: the actor's correction, not the summed voltage); done = terminal s'. False (not
  // stored, counted in buffer().refused()) if any of it is NaN/Inf.
  template <typename S, typename A, typename S2>
  bool observe(const Eigen::MatrixBase<S>& state, const Eigen::MatrixBase<A>& action, Scalar reward,
               const Eigen::MatrixBase<S2>& next_state, bool done) noexcept {
    return buffer_.push(state, action, reward, next_state, done);
  }
  bool observe(const Item& t) noexcept { return buffer_.push(t); }

  // ---- learning (hot path) ----

  // One DDPG/TD3 step on a minibatch sampled from the buffer. Does nothing (WarmingUp) until the
  // buffer holds max(warmup_steps, Batch) transitions.
  DdpgDiagnostics<Scalar> update() noexcept {
    if (buffer_.size() < std::max(settings_.warmup_steps, Batch)) return {};
    buffer_.sample(sample_rng_, batch_);
    return update(batch_);
  }

  // One step on a given minibatch (for tests and for users with their own sampling).
  // Subnormals are flushed to zero for the duration of the call (settings.flush_denormals).
  DdpgDiagnostics<Scalar> update(const Sample& batch) noexcept {
    const ScopedFlushDenormals flush(settings_.flush_denormals);
    DdpgDiagnostics<Scalar> d;
    const int critics = twin() ? 2 : 1;
    compute_td_targets(batch);
    d.mean_target = targets_.mean();
    Scalar norms[2] = {0, 0};
    for (int i = 0; i < critics; ++i) {
      const Scalar loss = compute_critic_gradient(i, batch);
      if (i == 0) {
        d.critic_loss = loss;
        d.mean_q = last_mean_q_;
      }
      norms[i] = critic_gradient(i).norm();
      if (i == 0) d.critic_gradient_norm = norms[i];
      // A NaN/Inf target, loss or weight shows up in the loss or the gradient's norm.
      if (!std::isfinite(loss) || !std::isfinite(norms[i])) {
        d.status = DdpgStatus::NonFinite;
        return d;
      }
    }
    for (int i = 0; i < critics; ++i) {
      clip(critic_gradient_map(i), norms[i]);
      learned_.critic_optimizer[i].step(learned_.critic[i].parameters(), critic_gradient(i));
    }
    ++critic_updates_;
    d.status = DdpgStatus::Updated;

    const bool delayed_step = !twin() || critic_updates_ % settings_.policy_delay == 0;
    if (delayed_step) {
      d.actor_objective = compute_actor_gradient(batch.states);
      d.actor_gradient_norm = actor_gradient().norm();
      if (settings_.anchor_weight > 0) d.anchor_loss = last_anchor_loss_;
      if (std::isfinite(d.actor_gradient_norm) && std::isfinite(d.actor_objective)) {
        clip(actor_gradient_map(), d.actor_gradient_norm);
        learned_.actor_optimizer.step(learned_.actor.parameters(), actor_gradient());
        rlmpc::soft_update(learned_.target_actor, learned_.actor, settings_.target_smoothing);
        d.actor_updated = true;
        ++actor_updates_;
      } else {
        d.status = DdpgStatus::NonFinite;
      }
      for (int i = 0; i < critics; ++i) {
        rlmpc::soft_update(learned_.target_critic[i], learned_.critic[i], settings_.target_smoothing);
      }
    }
    return d;
  }

  // ---- building blocks of update(), public for tests and custom training loops ----

  // y = r + gamma (1 - done) Q'(s', a') with a' = mu'(s') (TD3: smoothed, min of both
  // targets), into targets().
  void compute_td_targets(const Sample& batch) noexcept {
    learned_.target_actor.forward(batch.next_states, actor_tape_);
    next_input_.template topRows<kStateDim>() = batch.next_states;
    auto next_actions = next_input_.template bottomRows<kActionDim>();
    next_actions = actor_tape_.output();
    if (twin()) {
      const Scalar b = settings_.action_bound;
      const Scalar sigma = settings_.target_policy_noise * b;
      const Scalar c = settings_.target_noise_clip * b;
      for (int j = 0; j < Batch; ++j) {
        for (int k = 0; k < kActionDim; ++k) {
          const Scalar eps = std::clamp(sigma * static_cast<Scalar>(target_noise_rng_.normal()), -c, c);
          next_actions(k, j) = std::clamp(next_actions(k, j) + eps, -b, b);
        }
      }
    }
    learned_.target_critic[0].forward(next_input_, critic_tape_);
    next_q_ = critic_tape_.output();
    if (twin()) {
      learned_.target_critic[1].forward(next_input_, critic_tape_);
      next_q_ = next_q_.cwiseMin(critic_tape_.output());
    }
    targets_ = batch.rewards + settings_.discount * batch.not_done.cwiseProduct(next_q_);
  }

  // Gradient of the TD loss of critic `which` (0 or 1) w.r.t. its parameters, for the targets
  // in targets(), into critic_gradient(which). Returns the loss (mean squared TD error).
  Scalar compute_critic_gradient(int which, const Sample& batch) noexcept {
    input_.template topRows<kStateDim>() = batch.states;
    input_.template bottomRows<kActionDim>() = batch.actions;
    learned_.critic[which].forward(input_, critic_tape_);
    const Row error = critic_tape_.output() - targets_;
    last_mean_q_ = critic_tape_.output().mean();
    const Row output_gradient = (Scalar(2) / Scalar(Batch)) * error;
    learned_.critic[which].backward(critic_tape_, output_gradient, critic_gradient_map(which),
                            no_input_gradient<Critic>());
    return error.squaredNorm() / Scalar(Batch);
  }

  // Gradient of -J = -1/M sum_i Q_1(s_i, mu(s_i)) w.r.t. the actor's parameters (the deterministic
  // policy gradient, negated for a minimiser), plus the anchor term if anchor_weight > 0
  // (ddpg_settings.hpp; its value then in anchor_loss()), into actor_gradient(). Returns J.
  Scalar compute_actor_gradient(const StateBatch& states) noexcept {
    if (settings_.anchor_weight > 0) {
      // mu_0(s) first, through the actor's tape, whose output is kept (in anchor_difference_):
      // a tape of its own would take as much memory as the actor's (100 kB at batch 64 in float).
      anchor_.forward(states, actor_tape_);
      anchor_difference_ = actor_tape_.output();
    }
    learned_.actor.forward(states, actor_tape_);
    input_.template topRows<kStateDim>() = states;
    input_.template bottomRows<kActionDim>() = actor_tape_.output();
    learned_.critic[0].forward(input_, critic_tape_);
    const Scalar objective = critic_tape_.output().mean();
    // dL/da = -1/M dQ/da per sample. Only the action rows of the input gradient are needed
    // here, so the critic's parameter gradient (a third of its backward pass) is skipped.
    learned_.critic[0].template backward_inputs<kStateDim, kActionDim>(critic_tape_, Row::Constant(Scalar(-1) / Scalar(Batch)),
                                                               action_gradient_);
    if (settings_.anchor_weight > 0) {
      // d/da of w / (M b^2) ||a - mu_0(s)||^2 = 2 w / (M b^2) (a - mu_0(s)), per sample.
      const Scalar b = settings_.action_bound;
      const Scalar per_sample = settings_.anchor_weight / (Scalar(Batch) * b * b);
      anchor_difference_ = actor_tape_.output() - anchor_difference_;
      action_gradient_ += (Scalar(2) * per_sample) * anchor_difference_;
      last_anchor_loss_ = per_sample * anchor_difference_.squaredNorm();
    }
    learned_.actor.backward(actor_tape_, action_gradient_, actor_gradient_map(), no_input_gradient<Actor>());
    return objective;
  }

  [[nodiscard]] const Row& targets() const noexcept { return targets_; }
  // The anchor term of the last compute_actor_gradient (0 before; only with anchor_weight > 0).
  [[nodiscard]] Scalar anchor_loss() const noexcept { return last_anchor_loss_; }
  [[nodiscard]] ConstGradient critic_gradient(int which = 0) const noexcept {
    return ConstGradient(critic_gradient_[which].data(), Critic::kParameterCount);
  }
  [[nodiscard]] ConstGradient actor_gradient() const noexcept {
    return ConstGradient(actor_gradient_.data(), Actor::kParameterCount);
  }

  // ---- set-up: networks, warm start, transfer ----

  // Warm start (Warm Start RL: the actor starts as the trained NNMPC): copies the parameters
  // and the input normalization of `source` into the actor and its target. The source's output
  // scale must equal action_bound (std::invalid_argument otherwise), so that the actor
  // reproduces the source exactly, and its values finite with input scales > 0.
  void set_actor(const Actor& source) {
    check_parameters(source, "Ddpg::set_actor");
    if (!((source.output_scale().array() - settings_.action_bound).abs() <=
          Scalar(1e-6) * settings_.action_bound).all()) {
      RLMPC_THROW(std::invalid_argument, "Ddpg::set_actor: the source's output_scale differs from action_bound");
    }
    learned_.actor = source;
    learned_.target_actor = source;
    anchor_ = source;
  }

  // The anchor mu_0 of the actor loss (anchor_weight > 0); set_actor sets it too. Same output
  // scale and finiteness rules as set_actor (std::invalid_argument).
  void set_anchor(const Actor& anchor) {
    check_parameters(anchor, "Ddpg::set_anchor");
    if (!((anchor.output_scale().array() - settings_.action_bound).abs() <=
          Scalar(1e-6) * settings_.action_bound).all()) {
      RLMPC_THROW(std::invalid_argument, "Ddpg::set_anchor: the anchor's output_scale differs from action_bound");
    }
    anchor_ = anchor;
  }
  [[nodiscard]] const Actor& anchor() const noexcept { return anchor_; }

  // Critic transfer (pre-trained in simulation): copies `source` into every critic and target.
  // Throws std::invalid_argument (nothing changed) if a value is NaN/Inf or an input scale <= 0.
  void set_critic(const Critic& source) {
    check_parameters(source, "Ddpg::set_critic");
    for (int i = 0; i < 2; ++i) {
      learned_.critic[i] = source;
      learned_.target_critic[i] = source;
    }
  }

  // Sets the observation normalization s_n = (s - offset) .* scale of the actor and the
  // critics (the critics' action rows keep offset 0 and scale 1 / action_bound), and targets.
  // Throws std::invalid_argument (nothing changed) unless offset is finite and scale finite > 0.
  void set_observation_normalization(const State& offset, const State& scale) {
    if (!offset.allFinite() || !scale.allFinite() || !(scale.array() > Scalar(0)).all()) {
      RLMPC_THROW(std::invalid_argument,
          "Ddpg::set_observation_normalization: the offset must be finite and the scale finite and > 0");
    }
    for (Actor* a : {&learned_.actor, &learned_.target_actor, &anchor_}) {
      a->input_offset() = offset;
      a->input_scale() = scale;
    }
    for (int i = 0; i < 2; ++i) {
      for (Critic* c : {&learned_.critic[i], &learned_.target_critic[i]}) {
        c->input_offset().template head<kStateDim>() = offset;
        c->input_scale().template head<kStateDim>() = scale;
      }
    }
  }

  // Hard copy of every network into its target.
  void sync_targets() noexcept {
    learned_.target_actor = learned_.actor;
    for (int i = 0; i < 2; ++i) learned_.target_critic[i] = learned_.critic[i];
  }

  // Adam step sizes of the following updates, for a schedule (e.g. a decay per episode from the
  // trainer's episode callback); settings() keeps reporting the initial ones. Throws
  // std::invalid_argument on a negative or non-finite rate.
  void set_learning_rates(Scalar actor, Scalar critic) {
    if (!(actor >= 0 && critic >= 0 && actor < std::numeric_limits<Scalar>::infinity() &&
          critic < std::numeric_limits<Scalar>::infinity())) {
      RLMPC_THROW(std::invalid_argument, "Ddpg::set_learning_rates: learning rates must be finite and >= 0");
    }
    apply_learning_rates(actor, critic);
  }
  [[nodiscard]] Scalar actor_learning_rate() const noexcept { return learned_.actor_optimizer.settings.learning_rate; }
  [[nodiscard]] Scalar critic_learning_rate() const noexcept { return learned_.critic_optimizer[0].settings.learning_rate; }

  // What the learner has learned so far: the networks, their targets and the Adam moments (not
  // the replay buffer, the anchor, the noise, the random streams nor the update counters). For
  // rolling back to an earlier, better actor (train_rlmpc --revert, docs/rlmpc.md). Large (two
  // copies of every network and the optimiser moments): keep one with std::make_unique.
  struct Checkpoint {
    Actor actor;
    Actor target_actor;
    Critic critic[2];
    Critic target_critic[2];
    Adam<Scalar, Actor::kParameterCount> actor_optimizer;
    Adam<Scalar, Critic::kParameterCount> critic_optimizer[2];
  };
  void save(Checkpoint& checkpoint) const noexcept { checkpoint = learned_; }
  // Restores a save()d state. The learning rates in force stay (a schedule owns them), and so
  // does everything save() does not keep.
  void restore(const Checkpoint& checkpoint) noexcept {
    const Scalar actor_rate = actor_learning_rate();
    const Scalar critic_rate = critic_learning_rate();
    learned_ = checkpoint;
    apply_learning_rates(actor_rate, critic_rate);
  }


  // Forgets the Adam moments (e.g. after a transfer to the real plant).
  void reset_optimizers() noexcept {
    learned_.actor_optimizer.reset();
    for (auto& o : learned_.critic_optimizer) o.reset();
  }

  [[nodiscard]] Actor& actor() noexcept { return learned_.actor; }
  [[nodiscard]] const Actor& actor() const noexcept { return learned_.actor; }
  [[nodiscard]] Critic& critic(int which = 0) noexcept { return learned_.critic[which]; }
  [[nodiscard]] const Critic& critic(int which = 0) const noexcept { return learned_.critic[which]; }
  [[nodiscard]] const Actor& target_actor() const noexcept { return learned_.target_actor; }
  [[nodiscard]] const Critic& target_critic(int which = 0) const noexcept { return learned_.target_critic[which]; }
  [[nodiscard]] Buffer& buffer() noexcept { return buffer_; }
  [[nodiscard]] const Buffer& buffer() const noexcept { return buffer_; }
  [[nodiscard]] ExplorationNoise<Scalar, kActionDim>& noise() noexcept { return noise_; }
  [[nodiscard]] const Settings& settings() const noexcept { return settings_; }
  [[nodiscard]] long critic_updates() const noexcept { return critic_updates_; }
  [[nodiscard]] long actor_updates() const noexcept { return actor_updates_; }
  [[nodiscard]] bool twin() const noexcept { return settings_.twin_delayed; }

 private:
  static Settings checked(const Settings& s) {
    validate(s);
    return s;
  }
  static NoiseSettings<Scalar> scaled_noise(const Settings& s) {
    NoiseSettings<Scalar> n = s.noise;
    n.scale *= s.action_bound;
    n.min_scale *= s.action_bound;
    n.mean *= s.action_bound;
    return n;
  }
  // Independent seeds for each random stream from one user seed.
  static std::uint64_t mix(std::uint64_t seed, std::uint64_t stream) noexcept {
    RandomEngine r(seed ^ (0xD1B54A32D192ED03ULL * (stream + 1)));
    return r();
  }

  template <typename Net>
  void reinitialize_last_layer(Net& net, RandomEngine& rng) const noexcept {
    if (settings_.final_layer_init <= 0) return;
    constexpr int kLast = Net::kLayerCount - 1;
    auto w = net.template weights<kLast>();
    auto b = net.template bias<kLast>();
    const double limit = static_cast<double>(settings_.final_layer_init);
    for (int i = 0; i < w.size(); ++i) w.data()[i] = static_cast<Scalar>(limit * (2 * rng.uniform() - 1));
    for (int i = 0; i < b.size(); ++i) b.data()[i] = static_cast<Scalar>(limit * (2 * rng.uniform() - 1));
  }

  Gradient critic_gradient_map(int which) noexcept { return Gradient(critic_gradient_[which].data(), Critic::kParameterCount); }
  Gradient actor_gradient_map() noexcept { return Gradient(actor_gradient_.data(), Actor::kParameterCount); }

  // A typed null pointer: Mlp::backward deduces Batch from this argument too.
  template <typename Net>
  static Eigen::Matrix<Scalar, Net::kInputs, Batch>* no_input_gradient() noexcept {
    return nullptr;
  }

  // The Adam step sizes of the actor and of both critics (rates already validated).
  void apply_learning_rates(Scalar actor, Scalar critic) noexcept {
    learned_.actor_optimizer.settings.learning_rate = actor;
    for (auto& o : learned_.critic_optimizer) o.settings.learning_rate = critic;
  }

  // Rescales g to gradient_clip_norm if it is longer; `norm` is ||g||, already computed.
  void clip(Gradient g, Scalar norm) const noexcept {
    const Scalar max_norm = settings_.gradient_clip_norm;
    if (max_norm > 0 && norm > max_norm) g *= max_norm / norm;
  }

  Settings settings_;
  Checkpoint learned_;  // the networks, their targets and the Adam moments: what save() keeps
  Actor anchor_;
  ExplorationNoise<Scalar, kActionDim> noise_;
  RandomEngine sample_rng_;
  RandomEngine target_noise_rng_;
  Buffer buffer_;

  Sample batch_;
  CriticInputBatch input_;
  CriticInputBatch next_input_;
  ActionBatch action_gradient_;
  Row next_q_;
  Row targets_;
  Scalar last_mean_q_ = Scalar(0);
  typename Actor::template Tape<Batch> actor_tape_;
  ActionBatch anchor_difference_;  // mu_0(s), then mu(s) - mu_0(s) (compute_actor_gradient)
  Scalar last_anchor_loss_ = Scalar(0);
  typename Critic::template Tape<Batch> critic_tape_;
  std::array<Scalar, Critic::kParameterCount> critic_gradient_[2]{};
  std::array<Scalar, Actor::kParameterCount> actor_gradient_{};
  long critic_updates_ = 0;
  long actor_updates_ = 0;
};

}  // namespace rlmpc
