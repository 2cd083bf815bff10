// Recovery shield for RLMPC training (beyond the paper; its Figure 2 remark asks for velocity-
// aware constraints "to make the training safer"). The supervisor alone hands the plant to the
// fallback (the NNMPC) only once a soft limit is crossed; when that happens at speed, the
// fallback cannot catch the pendulum within the 0.1 rad between the soft and the hard alpha
// limit and the run faults. The shield instead checks every RL action BEFORE it is applied:
//
//   predict on the nominal model (the nonlinear QUBE-Servo 2 model with RK4, or the linear
//   x+ = A x + B u, which is cheaper but accepted states from which the nonlinear plant
//   reaches |alpha| = 0.52: tests/control/test_recovery_shield.cpp): apply the proposed voltage u, then let
//   the fallback act for `horizon` steps exactly as the trainer's Recovering mode does (the
//   NNMPC on the recovery reference: from the arm's angle when it takes over towards 0 at
//   `reference_rate`, recovery_reference below); if any predicted state leaves |alpha| < alpha_limit, |theta| < theta_limit,
//   the action is rejected: the trainer ends the episode as a predicted soft violation (terminal,
//   -penalty, so the agent learns to avoid it) and the fallback acts instead.
//
// Every applied RL action therefore leaves the plant in a state from which the fallback is
// predicted to stay inside the limits (set inside the hard range: the margin absorbs the model
// mismatch). A hard violation then needs the plant to depart from the model by more than that
// margin within the horizon; it no longer depends on the exploration or the learnt policy.
// `actuation_delay` (0 or 1 sample) replays the plant's input delay in the prediction.
// recoverable() never allocates or throws.
#pragma once

#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/control/input_range.hpp"
#include "rlmpc/control/rl_policy_types.hpp"
#include "rlmpc/control/rlmpc_observation.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/rk4.hpp"
#include "rlmpc/nn/mlp.hpp"

namespace rlmpc {

// The arm's reference of the fallback `elapsed` seconds into a recovery that started with the
// arm at `start`: moves towards 0 at `rate` [rad/s]; an infinite rate gives 0 at once (the
// paper's reset to the origin, which from 1.3 rad is a 1.3 rad step the NNMPC answers violently).
template <typename Scalar>
[[nodiscard]] Scalar recovery_reference(Scalar start, Scalar rate, Scalar elapsed) noexcept {
  if (!(rate < std::numeric_limits<Scalar>::infinity())) return Scalar(0);
  const Scalar travelled = rate * elapsed;
  if (start > travelled) return start - travelled;
  if (start < -travelled) return start + travelled;
  return Scalar(0);
}

template <typename Scalar = double>
struct RecoveryShieldSettings {
  bool enabled = false;                 // off: the paper's supervisor only
  int horizon = 50;                     // predicted fallback steps (0.5 s at Ts = 0.01 s)
  // Limits the predicted fallback trajectory must respect [rad]; between the soft (0.4, 1.5) and
  // the hard (0.5, 2.0) range, so that the margin to the hard range absorbs the mismatch.
  Scalar alpha_limit = Scalar(0.45);
  Scalar theta_limit = Scalar(1.8);
  int actuation_delay = 0;              // samples between writing u and the plant applying it (0 or 1)
  // The prediction model: nonlinear (QubeServo2 with these parameters, one RK4 step per
  // sample_time) or the discrete linear model (a, b).
  bool nonlinear = false;
  QubeServo2Parameters<Scalar> parameters{};
  Scalar sample_time = Scalar(0.01);
  Eigen::Matrix<Scalar, 4, 4> a = Eigen::Matrix<Scalar, 4, 4>::Identity();
  Eigen::Matrix<Scalar, 4, 1> b = Eigen::Matrix<Scalar, 4, 1>::Zero();
  // Validity range of the state in the fallback's normalised units (control/input_range.hpp):
  // a state outside it is not recoverable (the network's prediction means nothing there).
  double input_range = kDefaultInputRange;
};

// Throws std::invalid_argument if enabled and a setting is out of range; hard_alpha and
// hard_theta are the supervisor's hard limits (the shield's limits may not exceed them).
template <typename Scalar>
void validate(const RecoveryShieldSettings<Scalar>& s, Scalar hard_alpha, Scalar hard_theta) {
  if (!s.enabled) return;
  validate_input_range(s.input_range, "RecoveryShieldSettings");
  if (s.horizon < 1 || s.horizon > 10000)
    RLMPC_THROW(std::invalid_argument, "RecoveryShieldSettings: horizon must lie in [1, 10000]");
  if (!(s.alpha_limit > 0 && s.alpha_limit <= hard_alpha) || !(s.theta_limit > 0 && s.theta_limit <= hard_theta)) {
    RLMPC_THROW(std::invalid_argument, "RecoveryShieldSettings: limits must lie in (0, hard limit]");
  }
  if (s.actuation_delay < 0 || s.actuation_delay > 1) {
    RLMPC_THROW(std::invalid_argument, "RecoveryShieldSettings: actuation_delay must be 0 or 1");
  }
  if (s.nonlinear) {
    if (!(s.sample_time > 0) || !std::isfinite(s.sample_time)) {
      RLMPC_THROW(std::invalid_argument, "RecoveryShieldSettings: sample_time must be finite and > 0");
    }
  } else if (!s.a.allFinite() || !s.b.allFinite() || s.b.isZero()) {
    RLMPC_THROW(std::invalid_argument, "RecoveryShieldSettings: the model (a, b) must be finite with b != 0");
  }
}

// Fallback: the NNMPC's rlmpc::Mlp on the RLMPC observation [x; C points] (N, Factor as the
// trainer's).
template <typename Fallback, int N = 50, int Factor = 10>
  requires MlpNetwork<Fallback>
class RecoveryShield : public RlPolicyTypes<Fallback, N, Factor> {
 public:
  // Scalar, Obs, State, Points (and the rest of the shared names) are RlPolicyTypes<Fallback,
  // N, Factor>'s (control/rl_policy_types.hpp).
  using Types = RlPolicyTypes<Fallback, N, Factor>;
  using typename Types::Obs;
  using typename Types::Points;
  using typename Types::Scalar;
  using typename Types::State;
  using Settings = RecoveryShieldSettings<Scalar>;

  RecoveryShield() = default;
  // reference_rate, sample_time: the trainer's recovery reference (recovery_reference) and Ts.
  RecoveryShield(const Settings& settings, Scalar reference_rate, Scalar sample_time)
      : settings_(settings), model_(settings.parameters), reference_rate_(reference_rate), sample_time_(sample_time) {}

  // The fallback's C reference points when its arm reference is `reference` now.
  static void recovery_points(Scalar reference, Scalar rate, Scalar sample_time, Points& points) noexcept {
    for (int j = 0; j < Obs::kPoints; ++j) {
      points(j) = recovery_reference(reference, rate, Scalar(j * Factor) * sample_time);
    }
  }

  // True if applying `u` now (with `applied_now` the voltage the plant applies during this step
  // when actuation_delay = 1) and then the fallback keeps the predicted state inside the limits
  // for the horizon. Non-finite inputs and a state outside the fallback's validity range
  // (settings().input_range) are not recoverable. Always true when disabled.
  [[nodiscard]] bool recoverable(const Fallback& fallback, const State& x, Scalar u,
                                 Scalar applied_now = Scalar(0)) const noexcept {
    if (!settings_.enabled) return true;
    if (!x.allFinite() || !std::isfinite(u) || !std::isfinite(applied_now)) return false;
    typename Obs::Vector s;
    Points points;
    // The observation the fallback would see taking over at x (its reference starting there).
    recovery_points(x(0), reference_rate_, sample_time_, points);
    Obs::from_points(x, points, s);
    if (!within_input_range(fallback, s, settings_.input_range)) return false;
    State xp = x;
    Scalar command = u;               // issued at this predicted step
    Scalar queued = applied_now;      // issued one step earlier (used when delayed)
    Scalar reference = 0;             // the fallback's arm reference
    for (int i = 0; i < settings_.horizon; ++i) {
      const Scalar applied = settings_.actuation_delay == 1 ? queued : command;
      queued = command;
      if (settings_.nonlinear) {
        xp = rk4_integrate(model_, xp, Eigen::Matrix<Scalar, 1, 1>(applied), settings_.sample_time);
      } else {
        xp = settings_.a * xp + settings_.b * applied;
      }
      if (!(std::abs(xp(0)) < settings_.theta_limit && std::abs(xp(1)) < settings_.alpha_limit)) return false;
      // The fallback takes over at the first predicted state, its reference starting there.
      reference = i == 0 ? xp(0) : recovery_reference(reference, reference_rate_, sample_time_);
      recovery_points(reference, reference_rate_, sample_time_, points);
      Obs::from_points(xp, points, s);
      command = fallback.forward(s)(0);
      if (!std::isfinite(command)) return false;
    }
    return true;
  }

  [[nodiscard]] const Settings& settings() const noexcept { return settings_; }

 private:
  Settings settings_{};
  QubeServo2<Scalar> model_{};
  Scalar reference_rate_ = std::numeric_limits<Scalar>::infinity();
  Scalar sample_time_ = Scalar(0.01);
};

}  // namespace rlmpc
