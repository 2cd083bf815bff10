// The safety supervisor of RLMPC training ("RLMPC Design": soft/hard constraints, Figure 2 and
// the constraint table): an explicit state machine fed one observation per control step.
//
//        episode_steps done /                soft violation (terminal transition, -penalty)
//        +-------------------------------+  +-----------------+
//        v                               |  |                 v
//   Recovering --(in reset range)--> Settling --(dwell steps in reset range)--> Training
//        ^                               |                                        |
//        +------(left reset range)-------+                                        |
//        +------- soft violation, predicted violation or episode complete ---------+
//   any mode --(hard violation or NaN/Inf observation)--> Fault (absorbing: 0 V, stop)
//
// Training: the RL policy acts and learns. Recovering: the fallback controller (the NNMPC)
// drives the plant back towards the origin, nothing is learned. Settling: inside the reset range,
// counting the dwell time (and optionally small velocities) before a new episode. A predicted
// violation is the trainer's recovery shield (control/recovery_shield.hpp) rejecting this
// step's RL action through intervene(): treated like a soft violation. Fault: the
// output must be 0 V and the run stops; nothing observed in or after a fault is ever learned.
// update() never allocates or throws.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/control/reward.hpp"
#include "rlmpc/core/error.hpp"

namespace rlmpc {

enum class SupervisorMode : std::uint8_t { Recovering, Settling, Training, Fault };

// What the observation just passed to update() did to the machine.
enum class SupervisorEvent : std::uint8_t {
  None,             // nothing changed (training continues, recovery or settling goes on)
  EpisodeStarted,   // Settling -> Training: this observation is the first state of an episode
  EpisodeComplete,  // Training -> Recovering/Settling after episode_steps: a time limit, not terminal
  SoftViolation,    // Training -> Recovering: this observation violates the soft range (terminal)
  PredictedViolation,  // Training -> Recovering by intervene(): the shield rejected the RL action (terminal)
  HardViolation,    // -> Fault
  NonFinite,        // -> Fault: NaN/Inf in the observation
  WrongSize,        // -> Fault: a run-time sized observation that is not the 4 states
  ReachedReset,     // Recovering -> Settling
  LeftReset,        // Settling -> Recovering
};

[[nodiscard]] constexpr const char* to_string(SupervisorMode mode) {
  switch (mode) {
    case SupervisorMode::Recovering: return "recovering";
    case SupervisorMode::Settling: return "settling";
    case SupervisorMode::Training: return "training";
    case SupervisorMode::Fault: return "fault";
  }
  return "unknown";
}

[[nodiscard]] constexpr const char* to_string(SupervisorEvent event) {
  switch (event) {
    case SupervisorEvent::None: return "none";
    case SupervisorEvent::EpisodeStarted: return "episode started";
    case SupervisorEvent::EpisodeComplete: return "episode complete";
    case SupervisorEvent::SoftViolation: return "soft violation";
    case SupervisorEvent::PredictedViolation: return "predicted violation";
    case SupervisorEvent::HardViolation: return "hard violation";
    case SupervisorEvent::NonFinite: return "non-finite observation";
    case SupervisorEvent::WrongSize: return "observation of the wrong size";
    case SupervisorEvent::ReachedReset: return "reached reset range";
    case SupervisorEvent::LeftReset: return "left reset range";
  }
  return "unknown";
}

template <typename Scalar = double>
struct SupervisorSettings {
  RlmpcConstraints<Scalar> constraints{};  // the paper's table
  int episode_steps = 700;                 // 7 s at Ts = 0.01 s (paper)
  int settle_steps = 50;                   // dwell in the reset range before an episode (0.5 s)
  // While settling, |theta_dot| and |alpha_dot| must also stay below this [rad/s] ("the system
  // is stabilized"); infinity disables the check.
  Scalar settle_velocity = Scalar(1);
};

// Throws std::invalid_argument on invalid constraints (validate(RlmpcConstraints): finite,
// ordered, penalty large enough), episode_steps or settle_steps < 1, or a settle_velocity that
// is NaN or <= 0 (+inf is allowed: it disables the velocity check).
template <typename Scalar>
void validate(const SupervisorSettings<Scalar>& s) {
  validate(s.constraints);
  if (s.episode_steps < 1) RLMPC_THROW(std::invalid_argument, "SupervisorSettings: episode_steps must be >= 1");
  if (s.settle_steps < 1) RLMPC_THROW(std::invalid_argument, "SupervisorSettings: settle_steps must be >= 1");
  if (!(s.settle_velocity > 0)) {
    RLMPC_THROW(std::invalid_argument, "SupervisorSettings: settle_velocity must be > 0 (+inf: no check)");
  }
}

struct SupervisorDecision {
  SupervisorMode mode = SupervisorMode::Recovering;  // the mode for THIS step's action
  SupervisorEvent event = SupervisorEvent::None;
  ConstraintZone zone = ConstraintZone::Reset;       // where the observation lies
  [[nodiscard]] bool training() const noexcept { return mode == SupervisorMode::Training; }
  [[nodiscard]] bool fault() const noexcept { return mode == SupervisorMode::Fault; }
};

// Counts of what happened, for progress lines and reports.
struct SupervisorCounters {
  long episodes = 0;          // episodes started
  long soft_violations = 0;
  long predicted_violations = 0;  // RL actions rejected by the recovery shield (not in soft_violations)
  long hard_violations = 0;
  long non_finite = 0;
  long training_steps = 0;
  long recovery_steps = 0;    // Recovering + Settling steps
};

template <typename Scalar = double>
class SafetySupervisor {
 public:
  using Settings = SupervisorSettings<Scalar>;

  // Validates the settings (std::invalid_argument). Starts in Recovering: nothing is trained
  // until the plant has been seen settled in the reset range.
  explicit SafetySupervisor(const Settings& settings = {}) : settings_(settings) { validate(settings_); }

  // Feeds the observation x_k (before this step's action) and returns the mode to act in.
  // x: the 4 states; a fixed-size vector of another size does not compile, a run-time sized
  // one of another size is a Fault (event WrongSize, counted in non_finite: 0 V, stop).
  template <typename StateVector>
  SupervisorDecision update(const StateVector& x) noexcept {
    SupervisorDecision d;
    d.zone = classify(x, settings_.constraints);
    if (mode_ == SupervisorMode::Fault) {
      d.mode = mode_;
      return d;
    }
    if (d.zone == ConstraintZone::NonFinite || d.zone == ConstraintZone::HardViolation ||
        d.zone == ConstraintZone::WrongSize) {
      mode_ = SupervisorMode::Fault;
      d.mode = mode_;
      if (d.zone == ConstraintZone::WrongSize) {
        d.event = SupervisorEvent::WrongSize;
        ++counters_.non_finite;
      } else if (d.zone == ConstraintZone::NonFinite) {
        d.event = SupervisorEvent::NonFinite;
        ++counters_.non_finite;
      } else {
        d.event = SupervisorEvent::HardViolation;
        ++counters_.hard_violations;
      }
      return d;
    }
    switch (mode_) {
      case SupervisorMode::Training:
        if (d.zone == ConstraintZone::SoftViolation) {
          d.event = SupervisorEvent::SoftViolation;
          ++counters_.soft_violations;
          enter_recovery(d.zone);
        } else if (++episode_step_ >= settings_.episode_steps) {
          d.event = SupervisorEvent::EpisodeComplete;
          enter_recovery(d.zone);
        }
        break;
      case SupervisorMode::Recovering:
        if (d.zone == ConstraintZone::Reset) {
          d.event = SupervisorEvent::ReachedReset;
          mode_ = SupervisorMode::Settling;
          dwell_ = 0;
          settle(x, d);
        }
        break;
      case SupervisorMode::Settling:
        if (d.zone != ConstraintZone::Reset) {
          d.event = SupervisorEvent::LeftReset;
          mode_ = SupervisorMode::Recovering;
        } else {
          settle(x, d);
        }
        break;
      case SupervisorMode::Fault: break;
    }
    d.mode = mode_;
    if (mode_ == SupervisorMode::Training) {
      ++counters_.training_steps;
    } else {
      ++counters_.recovery_steps;
    }
    return d;
  }

  // The edge Training -> Recovering (Settling if x is in the reset range) for an RL action the
  // recovery shield rejected after update() returned Training for this step: the episode ends
  // like a soft violation. Returns the new decision; outside Training nothing changes (the
  // returned decision has event None).
  SupervisorDecision intervene(ConstraintZone zone) noexcept {
    SupervisorDecision d;
    d.zone = zone;
    if (mode_ == SupervisorMode::Training) {
      d.event = SupervisorEvent::PredictedViolation;
      ++counters_.predicted_violations;
      --counters_.training_steps;  // this step is the fallback's after all
      ++counters_.recovery_steps;
      enter_recovery(zone);
    }
    d.mode = mode_;
    return d;
  }

  // Back to Recovering with the counters kept (e.g. a new run on the same supervisor after a
  // fault was cleared by an operator). Counters are cleared by reset_counters().
  void reset() noexcept {
    mode_ = SupervisorMode::Recovering;
    dwell_ = 0;
    episode_step_ = 0;
  }
  void reset_counters() noexcept { counters_ = {}; }

  [[nodiscard]] SupervisorMode mode() const noexcept { return mode_; }
  [[nodiscard]] int episode_step() const noexcept { return episode_step_; }  // steps of this episode so far
  [[nodiscard]] const SupervisorCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const Settings& settings() const noexcept { return settings_; }

 private:
  void enter_recovery(ConstraintZone zone) noexcept {
    episode_step_ = 0;
    dwell_ = 0;
    mode_ = zone == ConstraintZone::Reset ? SupervisorMode::Settling : SupervisorMode::Recovering;
  }

  // One more step inside the reset range while settling; starts an episode after the dwell.
  template <typename StateVector>
  void settle(const StateVector& x, SupervisorDecision& d) noexcept {
    const bool slow = std::abs(static_cast<Scalar>(x(2))) < settings_.settle_velocity &&
                      std::abs(static_cast<Scalar>(x(3))) < settings_.settle_velocity;
    dwell_ = slow ? dwell_ + 1 : 0;
    if (dwell_ >= settings_.settle_steps) {
      mode_ = SupervisorMode::Training;
      episode_step_ = 0;
      dwell_ = 0;
      d.event = SupervisorEvent::EpisodeStarted;
      ++counters_.episodes;
    }
  }

  Settings settings_;
  SupervisorMode mode_ = SupervisorMode::Recovering;
  int dwell_ = 0;
  int episode_step_ = 0;
  SupervisorCounters counters_{};
};

}  // namespace rlmpc
