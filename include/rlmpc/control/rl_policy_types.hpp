// The types every RLMPC architecture shares, defined once: the RL observation s = [x; C points]
// (control/rlmpc_observation.hpp) of the QUBE's 4 states and the policy shape (4 states, one
// voltage, horizon N) that WarmStartRl, RlPlusMpc, RecoveryShield and RlmpcTrainer expose as
// their nested names (WarmStartRl<Actor>::State is RlPolicyTypes<Actor>::State).
//
//   RlPolicyTypes<Net, N, Factor>             the names, for a network Net (its ScalarType)
//   RlObservationPolicy<Derived, Net, N, F>   RlPolicyTypes plus the Policy concept's act(x,
//                                             window) and act_from_points(x, points), both
//                                             building s and forwarding to the derived class's
//                                             act_from_observation(s) (CRTP, static dispatch)
//
// A class template deriving from them names a type in its own body with one using-declaration
// each (using typename Types::Action;): members of a dependent base are not found unqualified.
#pragma once

#include <Eigen/Core>

#include "rlmpc/control/rlmpc_observation.hpp"
#include "rlmpc/core/policy.hpp"

namespace rlmpc {

template <typename Net, int N = 50, int Factor = 10>
struct RlPolicyTypes {
  using Scalar = typename Net::ScalarType;
  using Obs = RlmpcObservation<Scalar, N, Factor, 4>;
  static constexpr int kStates = 4;
  static constexpr int kInputs = 1;
  static constexpr int kHorizon = N;
  using State = typename Obs::State;            // Eigen::Matrix<Scalar, 4, 1>
  using ReferenceWindow = typename Obs::Window;  // Eigen::Matrix<Scalar, 4, N + 1>
  using Points = typename Obs::Points;
  using Observation = typename Obs::Vector;
  using Action = PolicyAction<Scalar, kInputs>;
  using Input = Eigen::Matrix<Scalar, kInputs, 1>;
};

// Derived provides `Action act_from_observation(const Observation&) const noexcept`.
template <typename Derived, typename Net, int N = 50, int Factor = 10>
struct RlObservationPolicy : RlPolicyTypes<Net, N, Factor> {
  using Types = RlPolicyTypes<Net, N, Factor>;

  // u from s = [x; the downsampled tracked row of the window] (RlmpcObservation::from_window).
  [[nodiscard]] typename Types::Action act(const typename Types::State& x,
                                           const typename Types::ReferenceWindow& window) noexcept {
    typename Types::Observation s;
    Types::Obs::from_window(x, window, s);
    return static_cast<const Derived&>(*this).act_from_observation(s);
  }
  // u from s = [x; points] (the trainer's path: the C points directly).
  [[nodiscard]] typename Types::Action act_from_points(const typename Types::State& x,
                                                       const typename Types::Points& points) noexcept {
    typename Types::Observation s;
    Types::Obs::from_points(x, points, s);
    return static_cast<const Derived&>(*this).act_from_observation(s);
  }
};

}  // namespace rlmpc
