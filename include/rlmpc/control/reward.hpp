// The RL environment's reward and the constraint table of the paper ("RLMPC Design", equation
// "Reward function" and Table "Defined Constraints and Penalty"):
//   reward r = -5 (x1 - c1)^2 - 5 x2^2 - 0.5 u^2   (= -stage_cost, eval/average_cost.hpp)
//   reset range |alpha| < 0.1, |theta| < 0.2; soft |alpha| < 0.4, |theta| < 1.5;
//   hard |alpha| < 0.5, |theta| < 2 rad; a soft violation gives -1000 and ends the episode.
// Angles: theta = x1 (arm), alpha = x2 (pendulum). Allocation-free, noexcept.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/eval/average_cost.hpp"

namespace rlmpc {

// The paper's constraint table. A state is inside a range when both |alpha| < alpha_* and
// |theta| < theta_* (strict, as the table's "|x2| < |alpha_1|").
template <typename Scalar = double>
struct RlmpcConstraints {
  Scalar reset_alpha = Scalar(0.1);   // alpha_1 [rad]
  Scalar soft_alpha = Scalar(0.4);    // alpha_2 [rad]
  Scalar hard_alpha = Scalar(0.5);    // alpha_3 [rad]
  Scalar reset_theta = Scalar(0.2);   // beta_1 [rad]
  Scalar soft_theta = Scalar(1.5);    // beta_2 [rad]
  Scalar hard_theta = Scalar(2.0);    // beta_3 [rad]
  Scalar penalty = Scalar(1000);      // the reward of a soft violation is -penalty
  // Beyond the paper (its Figure 2 suggests velocity-based constraints "to make the training
  // safer"): if > 0 [s], the soft range also applies to the angles extrapolated by
  // x + soft_lookahead * x_dot, so that a fast motion ends the episode while the fallback can
  // still catch it. 0 = the paper's table.
  Scalar soft_lookahead = Scalar(0);
};

// Throws std::invalid_argument unless every field is finite, 0 < reset < soft <= hard for
// both angles and the penalty
// exceeds the worst stage cost at the soft boundary (the paper's Penalty > |-5(alpha_2 - c1)^2
// - 5 beta_2^2|, taken with c1 = 0).
template <typename Scalar>
void validate(const RlmpcConstraints<Scalar>& c) {
  const bool finite = std::isfinite(c.reset_alpha) && std::isfinite(c.soft_alpha) &&
                      std::isfinite(c.hard_alpha) && std::isfinite(c.reset_theta) &&
                      std::isfinite(c.soft_theta) && std::isfinite(c.hard_theta) &&
                      std::isfinite(c.penalty) && std::isfinite(c.soft_lookahead);
  if (!finite) {
    RLMPC_THROW(std::invalid_argument,
        "RlmpcConstraints: every limit, the penalty and soft_lookahead must be finite");
  }
  if (!(c.reset_alpha > 0 && c.reset_alpha < c.soft_alpha && c.soft_alpha <= c.hard_alpha) ||
      !(c.reset_theta > 0 && c.reset_theta < c.soft_theta && c.soft_theta <= c.hard_theta)) {
    RLMPC_THROW(std::invalid_argument, "RlmpcConstraints: need 0 < reset < soft <= hard for alpha and theta");
  }
  if (!(c.soft_lookahead >= 0)) RLMPC_THROW(std::invalid_argument, "RlmpcConstraints: soft_lookahead must be >= 0");
  const Scalar boundary = 5 * c.soft_theta * c.soft_theta + 5 * c.soft_alpha * c.soft_alpha;
  if (!(c.penalty > boundary)) {
    RLMPC_THROW(std::invalid_argument, "RlmpcConstraints: penalty must exceed the stage cost at the soft boundary");
  }
}

// Where a state lies in the nested ranges (each level includes the ones before it failing).
enum class ConstraintZone : std::uint8_t {
  Reset,          // inside the reset range
  Soft,           // outside the reset range, inside the soft range
  SoftViolation,  // outside the soft range, inside the hard range
  HardViolation,  // outside the hard range
  NonFinite,      // a NaN/Inf angle or velocity
  WrongSize,      // a run-time sized observation that is not the 4 states (nothing read)
};

[[nodiscard]] constexpr const char* to_string(ConstraintZone zone) {
  switch (zone) {
    case ConstraintZone::Reset: return "reset range";
    case ConstraintZone::Soft: return "soft range";
    case ConstraintZone::SoftViolation: return "soft violation";
    case ConstraintZone::HardViolation: return "hard violation";
    case ConstraintZone::NonFinite: return "non-finite";
    case ConstraintZone::WrongSize: return "wrong size";
  }
  return "unknown";
}

// Classifies x = [theta, alpha, theta_dot, alpha_dot]. Any non-finite entry is NonFinite. A
// fixed-size x must have 4 entries (compile-time check); a run-time sized one of another size
// is WrongSize, and none of it is read.
template <typename Scalar, typename StateVector>
[[nodiscard]] ConstraintZone classify(const StateVector& x, const RlmpcConstraints<Scalar>& c) noexcept {
  static_assert(StateVector::SizeAtCompileTime == Eigen::Dynamic || StateVector::SizeAtCompileTime == 4,
                "classify: the observation is the 4 states [theta, alpha, theta_dot, alpha_dot]");
  if (x.size() != 4) return ConstraintZone::WrongSize;
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(x(i))) return ConstraintZone::NonFinite;
  }
  const Scalar theta = std::abs(static_cast<Scalar>(x(0)));
  const Scalar alpha = std::abs(static_cast<Scalar>(x(1)));
  if (theta >= c.hard_theta || alpha >= c.hard_alpha) return ConstraintZone::HardViolation;
  if (theta >= c.soft_theta || alpha >= c.soft_alpha) return ConstraintZone::SoftViolation;
  if (c.soft_lookahead > 0) {
    const Scalar theta_ahead = std::abs(static_cast<Scalar>(x(0)) + c.soft_lookahead * static_cast<Scalar>(x(2)));
    const Scalar alpha_ahead = std::abs(static_cast<Scalar>(x(1)) + c.soft_lookahead * static_cast<Scalar>(x(3)));
    if (theta_ahead >= c.soft_theta || alpha_ahead >= c.soft_alpha) return ConstraintZone::SoftViolation;
  }
  if (theta >= c.reset_theta || alpha >= c.reset_alpha) return ConstraintZone::Soft;
  return ConstraintZone::Reset;
}

// The reward of one transition and whether it ends the episode.
template <typename Scalar>
struct RlmpcReward {
  Scalar reward = Scalar(0);
  bool terminal = false;  // a soft (or worse) violation: reward = -penalty, episode over
};

// Reward of reaching x (with the reference c1 of x1 at that time) after applying u:
// -stage_cost(x, u, c1) inside the soft range, -penalty and terminal outside it.
template <typename Scalar, typename StateVector, typename InputVector>
[[nodiscard]] RlmpcReward<Scalar> rlmpc_reward(const StateVector& x, const InputVector& u, Scalar c1,
                                               const RlmpcConstraints<Scalar>& c = {}) noexcept {
  const ConstraintZone zone = classify(x, c);
  if (zone == ConstraintZone::Reset || zone == ConstraintZone::Soft) {
    return {-stage_cost(x, u, c1), false};
  }
  return {-c.penalty, true};
}

}  // namespace rlmpc
