// Policies for the io tests: a discrete LQR (a stabilizing state feedback independent of the
// MPC module, tests/support/qube_lqr_gain.hpp) and policies that misbehave on purpose.
#pragma once

#include <chrono>
#include <thread>

#include <Eigen/Core>

#include "rlmpc/core/policy.hpp"
#include "support/qube_lqr_gain.hpp"

namespace rlmpc::test {

inline constexpr double kTs = 0.01;  // the paper's sample time [s], shared by the io tests

// u = -K (x - w_0): regulation about the window's first column.
template <typename ScalarT = double, int N = 50>
struct LqrPolicy {
  using Scalar = ScalarT;
  static constexpr int kStates = 4;
  static constexpr int kInputs = 1;
  static constexpr int kHorizon = N;
  using State = Eigen::Matrix<Scalar, 4, 1>;
  using ReferenceWindow = Eigen::Matrix<Scalar, 4, N + 1>;

  Eigen::Matrix<Scalar, 1, 4> gain = qube_lqr_gain().template cast<Scalar>();
  int resets = 0;

  PolicyAction<Scalar, 1> act(const State& x, const ReferenceWindow& window) {
    PolicyAction<Scalar, 1> a;
    a.u(0) = -(gain * (x - window.col(0)))(0, 0);
    return a;
  }
  void reset() { ++resets; }
};

// Wraps a policy; at step `bad_step` returns `status`, or NaN, or blocks for `block` (counted
// from reset()).
template <typename Inner>
struct FaultyPolicy {
  using Scalar = typename Inner::Scalar;
  static constexpr int kStates = Inner::kStates;
  static constexpr int kInputs = Inner::kInputs;
  static constexpr int kHorizon = Inner::kHorizon;
  using State = typename Inner::State;
  using ReferenceWindow = typename Inner::ReferenceWindow;

  Inner inner{};
  int bad_step = 10;
  PolicyStatus status = PolicyStatus::Ok;
  bool return_nan = false;
  std::chrono::milliseconds block{0};
  int step = 0;

  PolicyAction<Scalar, kInputs> act(const State& x, const ReferenceWindow& window) {
    PolicyAction<Scalar, kInputs> a = inner.act(x, window);
    if (step++ == bad_step) {
      if (block.count() > 0) std::this_thread::sleep_for(block);
      a.status = status;
      if (return_nan) a.u.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    }
    return a;
  }
  void reset() {
    inner.reset();
    step = 0;
  }
};

}  // namespace rlmpc::test
