// The Policy concept: what every controller in rlmpc (Mpc, Drmpc, Nnmpc, WarmStartRl,
// RlPlusMpc, or a user's own) provides, so that the fixed-rate loop, the closed-loop evaluator
// and the safety supervisor take any of them. Paper: u_k = f(x_k, W_k), equation (5).
// A contract every layer shares, so it lives in the bottom layer (core/), below the modules
// that satisfy it (mpc/, control/) and those that consume it (io/, eval/).
#pragma once

#include <concepts>
#include <cstdint>

#include <Eigen/Core>

namespace rlmpc {

// Why a policy could (or could not) produce an action. Anything but Ok means "do not apply u":
// callers (loop, supervisor) command 0 V instead.
enum class PolicyStatus : std::uint8_t {
  Ok,              // u is valid and within the policy's bounds
  InvalidInput,    // NaN/Inf or out-of-range state or reference
  SolverFailure,   // the optimiser failed (infeasible, not positive definite, ...)
  IterationLimit,  // the optimiser hit its iteration cap; u is its best feasible point
  NotReady,        // e.g. weights not loaded
};

[[nodiscard]] constexpr const char* to_string(PolicyStatus status) {
  switch (status) {
    case PolicyStatus::Ok: return "ok";
    case PolicyStatus::InvalidInput: return "invalid input";
    case PolicyStatus::SolverFailure: return "solver failure";
    case PolicyStatus::IterationLimit: return "iteration limit";
    case PolicyStatus::NotReady: return "not ready";
  }
  return "unknown";
}

// One action: the input vector and the status it was produced with.
template <typename Scalar, int NU>
struct PolicyAction {
  Eigen::Matrix<Scalar, NU, 1> u = Eigen::Matrix<Scalar, NU, 1>::Zero();
  PolicyStatus status = PolicyStatus::Ok;
};

// A policy maps the current state x (NX) and a reference window to an action.
//   P::Scalar, P::kStates (NX), P::kInputs (NU), P::kHorizon (N)
//   P::State            = Eigen::Matrix<Scalar, NX, 1>
//   P::ReferenceWindow  = Eigen::Matrix<Scalar, NX, N + 1>: column i is the reference for the
//                         full state at t_k + i Ts, i = 0..N (see reference/horizon_window.hpp).
//                         A policy that needs fewer points (DRMPC, NNMPC) downsamples it itself.
//   act(x, window)      -> PolicyAction<Scalar, NU>; noexcept in spirit, never allocates.
//   reset()             forgets warm starts and internal state (start of a new run/episode).
template <typename P>
concept Policy = requires(P& policy, const typename P::State& x,
                          const typename P::ReferenceWindow& window) {
  typename P::Scalar;
  { P::kStates } -> std::convertible_to<int>;
  { P::kInputs } -> std::convertible_to<int>;
  { P::kHorizon } -> std::convertible_to<int>;
  requires std::same_as<typename P::State, Eigen::Matrix<typename P::Scalar, P::kStates, 1>>;
  requires std::same_as<typename P::ReferenceWindow,
                        Eigen::Matrix<typename P::Scalar, P::kStates, P::kHorizon + 1>>;
  { policy.act(x, window) } -> std::same_as<PolicyAction<typename P::Scalar, P::kInputs>>;
  policy.reset();
};

}  // namespace rlmpc
