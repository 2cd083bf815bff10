// Tiny policies for the eval tests: a constant input, a state feedback, and one that fails.
#pragma once

#include <Eigen/Core>

#include "rlmpc/core/policy.hpp"

namespace rlmpc::test {

template <int NX, int N = 5>
struct FeedbackPolicy {
  using Scalar = double;
  static constexpr int kStates = NX;
  static constexpr int kInputs = 1;
  static constexpr int kHorizon = N;
  using State = Eigen::Matrix<double, NX, 1>;
  using ReferenceWindow = Eigen::Matrix<double, NX, N + 1>;

  Eigen::Matrix<double, 1, NX> gain = Eigen::Matrix<double, 1, NX>::Zero();
  double offset = 0.0;
  int fail_every = 0;  // every fail_every-th call reports SolverFailure (0: never)
  int calls = 0;
  int resets = 0;

  PolicyAction<double, 1> act(const State& x, const ReferenceWindow& /*window*/) {
    PolicyAction<double, 1> a;
    a.u(0) = offset - gain.dot(x);
    ++calls;
    if (fail_every > 0 && calls % fail_every == 0) a.status = PolicyStatus::SolverFailure;
    return a;
  }
  void reset() { ++resets; }
};

// x(k+1) = x(k): a plant that stays where it is.
template <int NX>
struct StaticPlant {
  using State = Eigen::Matrix<double, NX, 1>;
  using Input = Eigen::Matrix<double, 1, 1>;
  [[nodiscard]] State next(const State& x, const Input& /*u*/) const { return x; }
};

}  // namespace rlmpc::test
