// Policies for the io tests: a discrete LQR (a stabilizing state feedback independent of the
// MPC module, from a Riccati iteration on the ZOH-discretized linear model) and policies that
// misbehave on purpose.
#pragma once

#include <chrono>
#include <thread>

#include <Eigen/Core>
#include <Eigen/LU>

#include "rlmpc/core/policy.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"

namespace rlmpc::test {

inline constexpr double kTs = 0.01;  // the paper's sample time [s], shared by the io tests

// K of u = -K x for x(k+1) = A x + B u minimising sum x'Qx + u'Ru, by iterating the Riccati
// difference equation to its fixed point. Q = diag(5, 5, 0, 0), R = 0.5 (the paper's weights).
inline Eigen::Matrix<double, 1, 4> qube_lqr_gain(const QubeServo2Parameters<double>& p = {},
                                                  double ts = 0.01) {
  const auto d = discretize_zoh(QubeServo2<double>(p).linearized(), ts);
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q(0, 0) = 5;
  q(1, 1) = 5;
  const double r = 0.5;
  Eigen::Matrix4d s = q;
  Eigen::Matrix<double, 1, 4> k = Eigen::Matrix<double, 1, 4>::Zero();
  for (int i = 0; i < 20000; ++i) {
    const double denominator = r + (d.B.transpose() * s * d.B)(0, 0);
    k = (d.B.transpose() * s * d.A) / denominator;
    const Eigen::Matrix4d next = q + d.A.transpose() * s * (d.A - d.B * k);
    const double change = (next - s).cwiseAbs().maxCoeff();
    s = next;
    if (change < 1e-12 * s.cwiseAbs().maxCoeff()) break;
  }
  return k;
}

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
