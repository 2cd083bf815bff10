// The RLMPC training loop of the paper (Algorithm 1 "RLMPC Training", with the real-world
// modifications of "RLMPC Design": reset by the NNMPC, soft/hard constraints, penalty), for
// both architectures, on any plant that is read through encoders (io/simulated_qube.hpp: the
// nominal profile is the paper's "simulation", the lab profile its "real world").
//
// One control step (step(), allocation-free, noexcept):
//   m = plant.read(); x_k = estimator(m)                        (the controllers never see the truth)
//   d = supervisor.update(x_k)                                  (control/safety_supervisor.hpp)
//   finish the previous training transition (s, a) -> s_k:    r = -stage_cost(x_k, u, c1(t_k)),
//       or -penalty and done on a soft violation; nothing is stored on a hard violation/NaN;
//       the time limit of an episode is NOT terminal (done = false, the target bootstraps);
//       then updates_per_step learner updates (one, as in the paper)
//   Fault:       u = 0 V (and the loop stops)
//   Training:    s_k = [x_k, C_k], a = mu(s_k) + N (learner.explore), u = a (Warm Start RL) or
//                u = sat_15(u_base + a) (RL + MPC; u_base = f_nnmpc(s_k), or a model-based base
//                such as the offset-free MPC given by set_base_input, which also sees every
//                other step and the applied u: control/rl_base_input.hpp); if the recovery shield is on
//                (control/recovery_shield.hpp) and predicts that the fallback cannot recover
//                after u, (s_k, a) is stored as terminal with -penalty, the episode ends
//                (supervisor.intervene) and the fallback acts instead
//   Recovering/Settling: u = f_nnmpc([x_k, C_rec]) drives the plant back to the origin, no
//                learning; C_rec is the recovery reference (control/recovery_shield.hpp): the
//                arm's angle when the recovery began, moving to 0 at recovery_reference_rate
//                (infinite by default: 0 at once, the paper's reset)
//   plant.step(u)
// Each episode draws its reference (default sin(t) of amplitude 1, random phase) and starts at
// episode time 0 when the supervisor has seen the plant settled in the reset range.
//
// Bounded and NaN-safe (issue 15): a NaN/Inf RL action, fallback (NNMPC) output, reward or
// learner loss, or a reset that does not start a new episode within max_recovery_steps, stops
// the trainer with a TrainerStatus (status()): from that step on it writes 0 V, stores and
// learns nothing, and every TrainerStep reports decision.mode = Fault (the "stop" signal the
// callers already obey) with its status. Nothing non-finite is ever stored or learned. Before
// this, a NaN network zeroed the voltage silently and no episode ever finished (run() spun
// to max_steps with no output).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/control/recovery_shield.hpp"
#include "rlmpc/control/reward.hpp"
#include "rlmpc/control/rl_base_input.hpp"
#include "rlmpc/control/rl_policy_types.hpp"
#include "rlmpc/control/rlmpc_observation.hpp"
#include "rlmpc/control/safety_supervisor.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/eval/average_cost.hpp"
#include "rlmpc/io/plant_io.hpp"
#include "rlmpc/io/state_estimator.hpp"
#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/nn/parameter_check.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "rlmpc/rl/random.hpp"

namespace rlmpc {

enum class RlmpcArchitecture : std::uint8_t {
  WarmStartRl,  // u = mu(s), actor bound 15 V, actor initialised from the NNMPC
  RlPlusMpc,    // u = sat_15(NNMPC(s) + mu(s)), actor bound 3 V
};

[[nodiscard]] constexpr const char* to_string(RlmpcArchitecture a) {
  return a == RlmpcArchitecture::WarmStartRl ? "Warm Start RL" : "RL + MPC";
}

// Why a trainer stopped (RlmpcTrainer::status()); Running while it has not.
enum class TrainerStatus : std::uint8_t {
  Running,            // not stopped
  SupervisorFault,    // the supervisor faulted (hard violation, NaN/Inf observation)
  NonFiniteAction,    // the learner's action (explore) was NaN/Inf
  NonFiniteFallback,  // the NNMPC's output (fallback, or the MPC part of RL + MPC) was NaN/Inf
  NonFiniteReward,    // a reward or a stored observation was NaN/Inf (not stored)
  NonFiniteUpdate,    // the learner's update reported a NaN/Inf loss or gradient (diverged)
  RecoveryTimeout,    // max_recovery_steps steps of Recovering/Settling without a new episode
};

[[nodiscard]] constexpr const char* to_string(TrainerStatus status) {
  switch (status) {
    case TrainerStatus::Running: return "running";
    case TrainerStatus::SupervisorFault: return "supervisor fault (hard violation or NaN/Inf observation)";
    case TrainerStatus::NonFiniteAction: return "the RL action was NaN/Inf";
    case TrainerStatus::NonFiniteFallback: return "the NNMPC output was NaN/Inf";
    case TrainerStatus::NonFiniteReward: return "a reward or observation to store was NaN/Inf";
    case TrainerStatus::NonFiniteUpdate: return "the learner's update was NaN/Inf (training diverged)";
    case TrainerStatus::RecoveryTimeout: return "the reset did not start a new episode within max_recovery_steps";
  }
  return "unknown";
}

// The per-episode reference A sin(w t + phi) + offset with A, phi drawn per episode.
template <typename Scalar = double>
struct EpisodeReferenceSettings {
  Scalar amplitude = Scalar(1);          // paper: sin(t) of amplitude 1 only
  Scalar amplitude_spread = Scalar(0);   // A ~ U[amplitude - spread, amplitude + spread]
  Scalar angular_frequency = Scalar(1);  // [rad/s]
  Scalar offset = Scalar(0);
  bool random_phase = true;              // phi ~ U[0, 2 pi), else 0
};

template <typename Scalar = double>
struct RlmpcTrainerSettings {
  RlmpcArchitecture architecture = RlmpcArchitecture::RlPlusMpc;
  Scalar sample_time = Scalar(0.01);               // Ts [s] (paper)
  SupervisorSettings<Scalar> supervisor{};         // constraint table, 700-step episodes
  RecoveryShieldSettings<Scalar> shield{};         // off by default (the paper's supervisor only)
  // Speed [rad/s] at which the fallback's arm reference returns to 0 in recovery, starting from
  // the arm's angle; infinity = the paper's reset (reference 0 at once).
  Scalar recovery_reference_rate = std::numeric_limits<Scalar>::infinity();
  EpisodeReferenceSettings<Scalar> reference{};
  Scalar saturation = Scalar(15);                  // amplifier limit for RL + MPC's sum [V]
  int updates_per_step = 1;                        // learner updates per training step (paper: 1), 0..1000
  // Consecutive Recovering/Settling steps after which the trainer stops (RecoveryTimeout): a
  // fallback that never brings the plant back into the reset range. 30000 = 300 s at 10 ms.
  long max_recovery_steps = 30000;
  // Rewards are multiplied by this before they are stored (the critic's scale); returns and
  // logs use the unscaled reward. 1 keeps the paper's values.
  Scalar reward_scale = Scalar(1);
  DerivativeFilterSettings<Scalar> estimator{};    // velocity estimation from the encoders
  std::uint64_t seed = 1;                          // reference draws
};

// One finished episode.
template <typename Scalar = double>
struct EpisodeSummary {
  long index = 0;             // 0-based episode number
  int steps = 0;              // transitions stored
  Scalar episode_return = 0;  // sum of unscaled rewards, including the penalty
  bool soft_violation = false;       // ended by a soft violation (observed or predicted)
  bool predicted_violation = false;  // ... predicted: the recovery shield rejected an RL action
  Scalar amplitude = 0;
  Scalar phase = 0;
  Scalar critic_loss = std::numeric_limits<Scalar>::quiet_NaN();  // mean over the episode's updates
  int updates = 0;
};

template <typename Scalar = double>
struct TrainerStep {
  SupervisorDecision decision{};    // mode Fault once the trainer has stopped (status says why)
  Scalar voltage = 0;               // what was written to the plant
  bool episode_finished = false;    // summary() holds the episode that ended at this step
  TrainerStatus status = TrainerStatus::Running;
};

// Learner: rl/ddpg.hpp Ddpg (or anything with its State, explore, observe, update,
// reset_episode; update() returns a diagnostics struct whose status enum has Updated and
// NonFinite). Network: the NNMPC's rlmpc::Mlp on the same observation (12 V bound).
// Plant: read() -> Measurement, step(u) (io/simulated_qube.hpp). N, Factor: the horizon and
// the downsampling factor of the observation (paper: 50, 10).
template <typename Learner, typename Network, int N = 50, int Factor = 10>
  requires MlpNetwork<Network>
class RlmpcTrainer : public RlPolicyTypes<Network, N, Factor> {
 public:
  // Scalar, Obs, Observation, State, Points, Input (and the rest of the shared names) are
  // RlPolicyTypes<Network, N, Factor>'s (control/rl_policy_types.hpp).
  using Types = RlPolicyTypes<Network, N, Factor>;
  using typename Types::Input;
  using typename Types::Obs;
  using typename Types::Observation;
  using typename Types::Points;
  using typename Types::Scalar;
  using typename Types::State;
  using Settings = RlmpcTrainerSettings<Scalar>;
  static_assert(Learner::kStateDim == Obs::kSize && Learner::kActionDim == 1,
                "RlmpcTrainer: the learner's state is the RLMPC observation, its action one voltage");

  // The learner must outlive the trainer (it is large: create it with std::make_unique). Validates
  // the settings and the NNMPC (finite values, input scales > 0; std::invalid_argument naming
  // the setting or the layer).
  RlmpcTrainer(const Settings& settings, const Network& nnmpc, Learner& learner)
      : settings_(checked(settings)),
        nnmpc_(checked(nnmpc)),
        learner_(&learner),
        supervisor_(settings.supervisor),
        shield_(settings.shield, settings.recovery_reference_rate, settings.sample_time),
        estimator_(settings.estimator),
        rng_(settings.seed) {}

  // Starts a run on a plant that was just reset: the estimator restarts at the plant's angles,
  // the supervisor in Recovering (the NNMPC must first settle the plant).
  template <typename PlantT>
  void begin(PlantT& plant) noexcept {
    const auto m = plant.read();
    estimator_.reset(static_cast<Scalar>(m.theta), static_cast<Scalar>(m.alpha));
    supervisor_.reset();
    pending_ = false;
    status_ = TrainerStatus::Running;
    recovery_steps_ = 0;
    last_voltage_ = 0;
    recovery_reference_ = static_cast<Scalar>(m.theta);
    if (base_ != nullptr) base_->reset();
  }

  // RL + MPC's u_base from `base` instead of the NNMPC network (control/rl_base_input.hpp;
  // nullptr: the NNMPC again). The base must outlive the trainer; set it before begin()/run().
  void set_base_input(RlmpcBaseInput<Scalar>* base) noexcept { base_ = base; }

  // One control step (header comment). Never allocates or throws. After a Fault or a stop
  // (status() != Running), keeps writing 0 V.
  template <typename PlantT>
  TrainerStep<Scalar> step(PlantT& plant) noexcept {
    TrainerStep<Scalar> out;
    // A supervisor fault is absorbing in the supervisor itself (0 V below); any other stop here.
    if (status_ != TrainerStatus::Running && status_ != TrainerStatus::SupervisorFault) return stopped_step(plant, out);
    const auto m = plant.read();
    State x = estimator_.update(static_cast<Scalar>(m.theta), static_cast<Scalar>(m.alpha));
    if (m.status != MeasurementStatus::Ok) x.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    last_x_ = x;
    out.decision = supervisor_.update(x);
    const SupervisorDecision& d = out.decision;
    const Scalar t = static_cast<Scalar>(episode_k_) * settings_.sample_time;
    if (d.event == SupervisorEvent::SoftViolation || d.event == SupervisorEvent::EpisodeComplete) {
      recovery_reference_ = x(0);  // a recovery starts where the arm is
    }

    // The reference points of this step, computed once: s' of the previous transition and s of
    // this one must be bit-identical (the replay buffer's consecutive items chain).
    Points points;
    bool have_points = false;
    if (pending_) {
      pending_ = false;
      if (d.event != SupervisorEvent::HardViolation && d.event != SupervisorEvent::NonFinite) {
        reference_points(t, points);
        have_points = true;
        Obs::from_points(x, points, next_);
        const bool terminal = d.event == SupervisorEvent::SoftViolation;
        const Scalar reward = terminal ? -settings_.supervisor.constraints.penalty
                                       : -stage_cost(x, last_u_, points(0));
        if (!learn(last_s_, reward, next_, terminal)) return stopped_step(plant, out);
        if (terminal || d.event == SupervisorEvent::EpisodeComplete) {
          finish_episode(terminal, false);
          out.episode_finished = true;
        }
      }
    }

    Input u = Input::Zero();
    bool base_stepped = false;  // u_base was computed at this step (its estimator saw x)
    if (d.mode == SupervisorMode::Training) {
      recovery_steps_ = 0;
    } else if (d.mode != SupervisorMode::Fault && ++recovery_steps_ > settings_.max_recovery_steps) {
      return stop(TrainerStatus::RecoveryTimeout, plant, out);
    }
    switch (d.mode) {
      case SupervisorMode::Fault: status_ = TrainerStatus::SupervisorFault; break;
      case SupervisorMode::Training: {
        if (d.event == SupervisorEvent::EpisodeStarted) {
          start_episode();
          have_points = false;
        }
        if (!have_points) reference_points(static_cast<Scalar>(episode_k_) * settings_.sample_time, points);
        Obs::from_points(x, points, last_s_);
        last_a_ = learner_->explore(last_s_);
        if (!last_a_.allFinite()) return stop(TrainerStatus::NonFiniteAction, plant, out);
        if (settings_.architecture == RlmpcArchitecture::WarmStartRl) {
          u = last_a_;
        } else {
          Input mpc;
          if (base_ != nullptr) {
            mpc(0) = base_->input(x, signal_, static_cast<Scalar>(episode_k_) * settings_.sample_time);
            base_stepped = true;
          } else {
            mpc = nnmpc_.forward(last_s_);
          }
          if (!mpc.allFinite()) return stop(TrainerStatus::NonFiniteFallback, plant, out);
          u = (mpc + last_a_).cwiseMax(-settings_.saturation).cwiseMin(settings_.saturation);
        }
        if (!shield_.recoverable(nnmpc_, x, u(0), last_voltage_)) {
          // The rejected action itself is what leads out of the recoverable set: it gets the
          // penalty as a terminal transition (its next state is irrelevant: done = 1).
          if (!learn(last_s_, -settings_.supervisor.constraints.penalty, last_s_, true)) {
            return stopped_step(plant, out);
          }
          finish_episode(true, true);
          out.episode_finished = true;
          out.decision = supervisor_.intervene(d.zone);
          recovery_reference_ = x(0);
          if (!fallback_action(x, u)) return stop(TrainerStatus::NonFiniteFallback, plant, out);
        } else {
          last_u_ = u;
          pending_ = true;
        }
        ++episode_k_;
        break;
      }
      case SupervisorMode::Recovering:
      case SupervisorMode::Settling:
        if (!fallback_action(x, u)) return stop(TrainerStatus::NonFiniteFallback, plant, out);
        break;
    }
    if (base_ != nullptr) {
      if (!base_stepped) base_->track(x, recovery_reference_);
      base_->applied(u(0));
    }
    out.status = status_;
    out.voltage = u(0);
    last_voltage_ = u(0);
    plant.step(static_cast<decltype(m.theta)>(u(0)));
    return out;
  }

  // The episode that ended at the step whose TrainerStep said episode_finished.
  [[nodiscard]] const EpisodeSummary<Scalar>& summary() const noexcept { return summary_; }
  [[nodiscard]] const SafetySupervisor<Scalar>& supervisor() const noexcept { return supervisor_; }
  // The estimated state of the last step (e.g. to report where a fault happened).
  [[nodiscard]] const State& last_observation() const noexcept { return last_x_; }
  [[nodiscard]] long episodes_finished() const noexcept { return episodes_finished_; }
  [[nodiscard]] const Settings& settings() const noexcept { return settings_; }
  [[nodiscard]] Learner& learner() noexcept { return *learner_; }
  [[nodiscard]] const Network& nnmpc() const noexcept { return nnmpc_; }
  // Why the trainer stopped (Running: it has not). begin() clears it.
  [[nodiscard]] TrainerStatus status() const noexcept { return status_; }

  // Runs begin(plant) and then steps until `episodes` episodes have finished, a fault or a stop,
  // or max_steps control steps. `on_episode(const EpisodeSummary&)` is called after each episode
  // (set-up side: may print). Returns the final supervisor mode, Fault if the run stopped
  // (status() says why: a supervisor fault or a NaN/Inf/timeout stop).
  template <typename PlantT, typename Callback>
  SupervisorMode run(PlantT& plant, long episodes, long max_steps, Callback&& on_episode) {
    begin(plant);
    const long target = episodes_finished_ + episodes;
    for (long k = 0; k < max_steps && episodes_finished_ < target; ++k) {
      const TrainerStep<Scalar> s = step(plant);
      if (s.episode_finished) on_episode(summary_);
      if (s.decision.fault() || s.status != TrainerStatus::Running) return SupervisorMode::Fault;
    }
    return supervisor_.mode();
  }

 private:
  static Settings checked(const Settings& s) {
    validate(s.supervisor);
    validate(s.shield, s.supervisor.constraints.hard_alpha, s.supervisor.constraints.hard_theta);
    const auto finite = [](Scalar v) { return std::isfinite(static_cast<double>(v)); };
    if (!(s.sample_time > 0) || !finite(s.sample_time)) {
      RLMPC_THROW(std::invalid_argument, "RlmpcTrainerSettings: sample_time must be finite and > 0");
    }
    if (s.updates_per_step < 0 || s.updates_per_step > 1000) {
      RLMPC_THROW(std::invalid_argument, "RlmpcTrainerSettings: updates_per_step must lie in [0, 1000]");
    }
    if (s.max_recovery_steps < 1)
      RLMPC_THROW(std::invalid_argument, "RlmpcTrainerSettings: max_recovery_steps must be >= 1");
    if (!(s.saturation > 0) || !finite(s.saturation)) {
      RLMPC_THROW(std::invalid_argument, "RlmpcTrainerSettings: saturation must be finite and > 0");
    }
    if (!(s.recovery_reference_rate > 0)) {
      RLMPC_THROW(std::invalid_argument,
          "RlmpcTrainerSettings: recovery_reference_rate must be > 0 (infinity: the paper's reset)");
    }
    if (!(s.reward_scale > 0) || !finite(s.reward_scale)) {
      RLMPC_THROW(std::invalid_argument, "RlmpcTrainerSettings: reward_scale must be finite and > 0");
    }
    if (!(s.reference.amplitude_spread >= 0) || !finite(s.reference.amplitude_spread)) {
      RLMPC_THROW(std::invalid_argument, "RlmpcTrainerSettings: reference.amplitude_spread must be finite and >= 0");
    }
    if (!finite(s.reference.amplitude) || !finite(s.reference.angular_frequency) || !finite(s.reference.offset)) {
      RLMPC_THROW(std::invalid_argument,
          "RlmpcTrainerSettings: reference amplitude, angular_frequency and offset must be finite");
    }
    return s;
  }
  static const Network& checked(const Network& nnmpc) {
    check_parameters(nnmpc, "RlmpcTrainer: the NNMPC network");
    return nnmpc;
  }

  // Stops the trainer: 0 V now and from now on (stopped_step).
  template <typename PlantT>
  TrainerStep<Scalar> stop(TrainerStatus why, PlantT& plant, TrainerStep<Scalar>& out) noexcept {
    status_ = why;
    pending_ = false;
    return stopped_step(plant, out);
  }
  // A step of a stopped trainer: 0 V, decision Fault, the status.
  template <typename PlantT>
  TrainerStep<Scalar> stopped_step(PlantT& plant, TrainerStep<Scalar>& out) noexcept {
    out.decision.mode = SupervisorMode::Fault;
    out.status = status_;
    out.voltage = 0;
    last_voltage_ = 0;
    plant.step(static_cast<decltype(plant.read().theta)>(0));
    return out;
  }

  // The fallback (Recovering/Settling, and a rejected RL action): the NNMPC on the recovery
  // reference, which then advances one step. False (u = 0) if its output is not finite.
  [[nodiscard]] bool fallback_action(const State& x, Input& u) noexcept {
    Observation s;
    Points points;
    const Scalar rate = settings_.recovery_reference_rate;
    RecoveryShield<Network, N, Factor>::recovery_points(recovery_reference_, rate, settings_.sample_time, points);
    Obs::from_points(x, points, s);
    u = nnmpc_.forward(s);
    recovery_reference_ = recovery_reference(recovery_reference_, rate, settings_.sample_time);
    if (!u.allFinite()) {
      u.setZero();
      return false;
    }
    return true;
  }

  // Stores (s, last_a_, reward, next, terminal) with the reward scaled, runs the updates and
  // accumulates the episode's summary (unscaled reward). False (the trainer is stopped, nothing
  // stored or learned) if the transition is not finite or an update reports NaN/Inf.
  [[nodiscard]] bool learn(const Observation& s, Scalar reward, const Observation& next, bool terminal) noexcept {
    const Scalar scaled = reward * settings_.reward_scale;
    if (!std::isfinite(static_cast<double>(scaled)) || !s.allFinite() || !next.allFinite() || !last_a_.allFinite()) {
      status_ = TrainerStatus::NonFiniteReward;
      pending_ = false;
      return false;
    }
    learner_->observe(s, last_a_, scaled, next, terminal);
    ++summary_.steps;
    summary_.episode_return += reward;
    for (int i = 0; i < settings_.updates_per_step; ++i) {
      const auto diag = learner_->update();
      if (diag.status == decltype(diag.status)::Updated) {
        loss_sum_ += diag.critic_loss;
        ++summary_.updates;
      } else if (diag.status == decltype(diag.status)::NonFinite) {
        status_ = TrainerStatus::NonFiniteUpdate;
        pending_ = false;
        return false;
      }
    }
    return true;
  }

  void finish_episode(bool violation, bool predicted) noexcept {
    summary_.soft_violation = violation;
    summary_.predicted_violation = predicted;
    summary_.critic_loss = summary_.updates > 0 ? loss_sum_ / Scalar(summary_.updates)
                                                : std::numeric_limits<Scalar>::quiet_NaN();
    ++episodes_finished_;
  }

  void start_episode() noexcept {
    const auto& r = settings_.reference;
    signal_.amplitude = r.amplitude + r.amplitude_spread * Scalar(2 * rng_.uniform() - 1);
    signal_.angular_frequency = r.angular_frequency;
    signal_.offset = r.offset;
    signal_.phase = r.random_phase ? Scalar(2 * std::numbers::pi * rng_.uniform()) : Scalar(0);
    episode_k_ = 0;
    loss_sum_ = 0;
    summary_ = {};
    summary_.index = episodes_finished_;
    summary_.amplitude = signal_.amplitude;
    summary_.phase = signal_.phase;
    learner_->reset_episode();
  }

  // The C points f_ref(t + j Factor Ts), j = 0..C-1, of the episode's reference.
  void reference_points(Scalar t, Points& points) const noexcept {
    for (int j = 0; j < Obs::kPoints; ++j) {
      points(j) = signal_.value(t + Scalar(j * Factor) * settings_.sample_time);
    }
  }

  Settings settings_;
  Network nnmpc_;
  Learner* learner_;
  RlmpcBaseInput<Scalar>* base_ = nullptr;  // RL + MPC's u_base if not the NNMPC (not owned)
  SafetySupervisor<Scalar> supervisor_;
  RecoveryShield<Network, N, Factor> shield_;
  StateEstimator<Scalar> estimator_;
  RandomEngine rng_;
  SineReference<Scalar> signal_{};
  long episode_k_ = 0;
  long episodes_finished_ = 0;
  bool pending_ = false;
  TrainerStatus status_ = TrainerStatus::Running;
  long recovery_steps_ = 0;  // consecutive Recovering/Settling steps
  State last_x_ = State::Zero();
  Observation last_s_ = Observation::Zero();
  Observation next_ = Observation::Zero();
  Input last_a_ = Input::Zero();
  Input last_u_ = Input::Zero();
  Scalar loss_sum_ = 0;
  Scalar last_voltage_ = 0;
  Scalar recovery_reference_ = 0;  // the fallback's arm reference now (Recovering/Settling)  // written to the plant at the previous step (the shield's delay model)
  EpisodeSummary<Scalar> summary_{};
};

}  // namespace rlmpc
