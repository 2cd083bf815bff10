// Which lab actor an RLMPC run deploys, and the rollback of a drifting learner (docs/rlmpc.md,
// "Checkpoint selection" and "Rolling back a drifting learner"). Online DDPG improves and then
// drifts, so the final actor is rarely the best one seen:
//   Evaluation: every eval_every lab episodes (and after the last one) the current actor is
//     scored by an evaluation cost (lower is better; the caller's function, e.g. the mean J_ac of
//     eval_phases noise-free episodes, control/rlmpc_training_run.hpp) and the lowest-cost actor
//     is kept, the initial one (episode 0) included. When an evaluation costs more than
//     (1 + revert) x the best so far, the learner is restored to the best one's state
//     (Learner::restore) and the actor's step is multiplied by revert_lr.
//   Return: the end of the best window of 10 lab episodes by mean training return.
//   Last: the final actor.
// After every episode the actor's step is set to lr0 x (product of the revert_lr factors so far)
// / (1 + episode / actor_lr_decay) (actor_lr_decay 0: no decay).
//
// Learner: rl/ddpg.hpp's Ddpg, or anything with actor(), a Checkpoint type, save(Checkpoint&),
// restore(const Checkpoint&), settings().actor_learning_rate, critic_learning_rate() and
// set_learning_rates(actor, critic). Set-up side code (allocates the checkpoint, may throw).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"

namespace rlmpc {

enum class CheckpointSelection : std::uint8_t {
  Evaluation,  // lowest evaluation cost, every eval_every lab episodes
  Return,      // best mean training return of 10 consecutive lab episodes
  Last,        // the final actor
};

[[nodiscard]] constexpr const char* to_string(CheckpointSelection s) {
  switch (s) {
    case CheckpointSelection::Evaluation: return "lowest cost of the evaluation episodes";
    case CheckpointSelection::Return: return "best 10-episode mean return";
    case CheckpointSelection::Last: return "the final one";
  }
  return "?";
}

struct CheckpointSettings {
  CheckpointSelection selection = CheckpointSelection::Evaluation;
  int eval_every = 10;        // Evaluation: lab episodes between two evaluations, >= 1
  double eval_phase = 1.0;    // [rad] phase of the first evaluation episode's sin reference
  int eval_phases = 3;        // evaluation episodes per evaluation, phases eval_phase + 2 pi k / K
  double revert = 0.1;        // RL + MPC: roll back when a cost > (1 + revert) x best (0: never)
  double warm_revert = 0.0;   // the same for Warm Start RL (0: never)
  double revert_lr = 0.5;     // the actor's step is multiplied by this at each rollback, (0, 1]
  double actor_lr_decay = 0;  // actor step lr / (1 + episode / T) (0: constant), >= 0
};

// std::invalid_argument naming the field ("CheckpointSettings: eval_every must be >= 1").
inline void validate(const CheckpointSettings& s) {
  const auto fail = [](const char* what) {
    RLMPC_THROW_DETAIL(std::invalid_argument, what, detail::message("CheckpointSettings: ", what));
  };
  if (s.selection != CheckpointSelection::Evaluation && s.selection != CheckpointSelection::Return &&
      s.selection != CheckpointSelection::Last) {
    fail("selection must be Evaluation, Return or Last");
  }
  if (s.eval_every < 1) fail("eval_every must be >= 1");
  if (!std::isfinite(s.eval_phase)) fail("eval_phase must be finite");
  if (s.eval_phases < 1 || s.eval_phases > 100) fail("eval_phases must lie in [1, 100]");
  if (!(s.revert >= 0) || !std::isfinite(s.revert)) fail("revert must be finite and >= 0");
  if (!(s.warm_revert >= 0) || !std::isfinite(s.warm_revert)) fail("warm_revert must be finite and >= 0");
  if (!(s.revert_lr > 0 && s.revert_lr <= 1)) fail("revert_lr must lie in (0, 1]");
  if (!(s.actor_lr_decay >= 0) || !std::isfinite(s.actor_lr_decay)) fail("actor_lr_decay must be finite and >= 0");
}

// Mean training return of the episodes [from, to) of `history` (0 for an empty range): the
// Return selection's 10-episode window, and what progress reports print.
template <typename Summary>
[[nodiscard]] double mean_episode_return(const std::vector<Summary>& history, std::size_t from, std::size_t to) {
  double mean = 0;
  for (std::size_t i = from; i < to; ++i) mean += history[i].episode_return / static_cast<double>(to - from);
  return mean;
}

template <typename Learner>
class RlmpcCheckpoint {
 public:
  using Actor = std::remove_cvref_t<decltype(std::declval<const Learner&>().actor())>;

  // `revert`: the rollback threshold F of this architecture (settings.revert or warm_revert);
  // `episodes`: the run's lab episodes (the last one is always evaluated). The learner must
  // outlive this object.
  RlmpcCheckpoint(const CheckpointSettings& settings, double revert, long episodes, Learner& learner)
      : settings_(checked(settings, revert)),
        revert_(revert),
        episodes_(episodes),
        learner_(&learner),
        best_learner_(std::make_unique<typename Learner::Checkpoint>()) {}

  // Before the first lab episode: the learner's actor is the initial candidate (Evaluation: its
  // cost(actor) is the first best) and its state the first rollback target.
  template <typename Cost>
  void start(Cost&& cost) {
    best_score_ = settings_.selection == CheckpointSelection::Evaluation
                      ? cost(learner_->actor())
                      : -std::numeric_limits<double>::infinity();
    actor_ = learner_->actor();
    kept_episode_ = 0;
    learner_->save(*best_learner_);
  }

  // After each lab episode (`history`: the lab episodes so far, this one last). Evaluation: on
  // the due episodes calls on_evaluated(episode, cost, is_best, actor) before any rollback. Then
  // sets the actor's step for the next episode. Returns true if the learner was rolled back.
  template <typename Summary, typename Cost, typename OnEvaluated>
  bool after_episode(const std::vector<Summary>& history, Cost&& cost, OnEvaluated&& on_evaluated) {
    const std::size_t n = history.size();
    bool reverted = false;
    if (settings_.selection == CheckpointSelection::Return && n >= 10) {
      const double mean10 = mean_episode_return(history, n - 10, n);
      if (mean10 > best_score_) {
        best_score_ = mean10;
        actor_ = learner_->actor();
        kept_episode_ = static_cast<long>(n);
      }
    }
    if (settings_.selection == CheckpointSelection::Evaluation &&
        (n % static_cast<std::size_t>(settings_.eval_every) == 0 || n == static_cast<std::size_t>(episodes_))) {
      const double j = cost(learner_->actor());
      final_cost_ = j;
      on_evaluated(static_cast<long>(n), j, j < best_score_, learner_->actor());
      if (j < best_score_) {
        best_score_ = j;
        actor_ = learner_->actor();
        kept_episode_ = static_cast<long>(n);
        learner_->save(*best_learner_);
      } else if (revert_ > 0 && j > (1.0 + revert_) * best_score_) {
        // The learner drifted: continue from the best one, with a smaller actor step.
        learner_->restore(*best_learner_);
        lr_scale_ *= settings_.revert_lr;
        ++reverts_;
        reverted = true;
      }
    }
    // The actor's step for the next episode: the decay schedule times the rollback factors so far.
    if (settings_.actor_lr_decay > 0 || lr_scale_ != 1.0) {
      const double decay = settings_.actor_lr_decay > 0 ? 1.0 + static_cast<double>(n) / settings_.actor_lr_decay : 1.0;
      const double lr = learner_->settings().actor_learning_rate * lr_scale_ / decay;
      using Rate = std::remove_cvref_t<decltype(learner_->critic_learning_rate())>;
      learner_->set_learning_rates(static_cast<Rate>(lr), learner_->critic_learning_rate());
    }
    return reverted;
  }

  // After the run (`episodes_done` lab episodes): Last, or Return without a full window, deploys
  // the learner's final actor.
  void finish(long episodes_done) {
    if (settings_.selection == CheckpointSelection::Last ||
        (settings_.selection == CheckpointSelection::Return && kept_episode_ == 0)) {
      actor_ = learner_->actor();
      kept_episode_ = episodes_done;
    }
  }

  [[nodiscard]] const Actor& actor() const noexcept { return actor_; }  // the deployed actor
  [[nodiscard]] long kept_episode() const noexcept { return kept_episode_; }
  [[nodiscard]] int reverts() const noexcept { return reverts_; }
  // Evaluation: the lowest and the last evaluation cost; NaN for the other selections.
  [[nodiscard]] double best_cost() const noexcept {
    return settings_.selection == CheckpointSelection::Evaluation ? best_score_ : std::numeric_limits<double>::quiet_NaN();
  }
  [[nodiscard]] double final_cost() const noexcept { return final_cost_; }
  [[nodiscard]] double actor_lr_scale() const noexcept { return lr_scale_; }

 private:
  static CheckpointSettings checked(const CheckpointSettings& s, double revert) {
    validate(s);
    if (!(revert >= 0) || !std::isfinite(revert)) {
      RLMPC_THROW(std::invalid_argument, "RlmpcCheckpoint: revert must be finite and >= 0");
    }
    return s;
  }

  CheckpointSettings settings_;
  double revert_;
  long episodes_;
  Learner* learner_;
  std::unique_ptr<typename Learner::Checkpoint> best_learner_;
  Actor actor_{};
  long kept_episode_ = 0;
  int reverts_ = 0;
  double best_score_ = -std::numeric_limits<double>::infinity();
  double final_cost_ = std::numeric_limits<double>::quiet_NaN();
  double lr_scale_ = 1.0;
};

}  // namespace rlmpc
