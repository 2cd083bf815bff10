// The paper's performance measure. Stage cost (also the negated RL reward, equation
// "Reward function"):  l(x, u, w) = 5 (x1 - w1)^2 + 5 x2^2 + 0.5 u^2,
// and the average cost (equation AverageCost)  J_ac = 1/(t_f - t_s) int_{t_s}^{t_f} l dt.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"

namespace rlmpc {

// Weights of the stage cost; defaults are the paper's (arm-angle tracking error, pendulum
// angle, voltage). `tracked_state` and `regulated_state` index x (x1 = theta, x2 = alpha).
template <typename Scalar = double>
struct StageCostWeights {
  Scalar tracking = Scalar(5);
  Scalar regulation = Scalar(5);
  Scalar input = Scalar(0.5);
  int tracked_state = 0;
  int regulated_state = 1;
};

// l(x, u, w1) for a state x, input u (first component used) and the tracked state's reference.
// An index of w outside x (or an empty u) reads nothing and gives NaN.
template <typename Scalar, typename StateVector, typename InputVector>
[[nodiscard]] Scalar stage_cost(const StateVector& x, const InputVector& u, Scalar reference,
                                const StageCostWeights<Scalar>& w = {}) noexcept {
  if (w.tracked_state < 0 || w.tracked_state >= x.size() || w.regulated_state < 0 ||
      w.regulated_state >= x.size() || u.size() < 1) {
    return std::numeric_limits<Scalar>::quiet_NaN();
  }
  const Scalar e = x(w.tracked_state) - reference;
  const Scalar a = x(w.regulated_state);
  const Scalar v = u(0);
  return w.tracking * e * e + w.regulation * a * a + w.input * v * v;
}

// Accumulates J_ac over the samples t_k in [t_s, t_f): each sample holds l(x_k, u_k, w_k) for
// one sample period (u is held by the ZOH, x sampled at its start), so
//   J_ac = (sum over t_s <= t_k < t_f of l_k Ts) / (t_f - t_s).
// Allocation-free; add() ignores samples outside the window. covered() says whether every
// sample t_k = k Ts (k >= 0) of the window was added: a run that stopped (or was configured
// to end) before t_f has a J_ac over part of the window only, or 0 with no sample at all.
template <typename Scalar = double>
class AverageCost {
 public:
  // Throws std::invalid_argument unless the window and the sample time are finite, t_s < t_f,
  // Ts > 0, the window holds fewer than 2^31 samples, and the weights are finite, >= 0, with
  // non-negative indices.
  AverageCost(Scalar window_start, Scalar window_end, Scalar sample_time,
              StageCostWeights<Scalar> weights = {})
      : start_(window_start), end_(window_end), sample_time_(sample_time), weights_(weights) {
    if (!std::isfinite(window_start) || !std::isfinite(window_end) || !(window_start < window_end)) {
      RLMPC_THROW(std::invalid_argument, "AverageCost: the cost window must be finite with t_s < t_f");
    }
    if (!(sample_time > 0) || !std::isfinite(sample_time)) {
      RLMPC_THROW(std::invalid_argument, "AverageCost: the sample time must be finite and > 0");
    }
    if (!std::isfinite(weights.tracking) || !std::isfinite(weights.regulation) ||
        !std::isfinite(weights.input) || weights.tracking < 0 || weights.regulation < 0 ||
        weights.input < 0 || weights.tracked_state < 0 || weights.regulated_state < 0) {
      RLMPC_THROW(std::invalid_argument, "AverageCost: weights must be finite and >= 0, indices >= 0");
    }
    // Samples k Ts with t_s - Ts/2 <= k Ts < t_f - Ts/2, k >= 0 (the classification of add()).
    const double half = static_cast<double>(sample_time) / 2;
    const double first = std::max(0.0, std::ceil((static_cast<double>(window_start) - half) /
                                                 static_cast<double>(sample_time)));
    const double end = std::ceil((static_cast<double>(window_end) - half) / static_cast<double>(sample_time));
    if (!(end < 2147483647.0))
      RLMPC_THROW(std::invalid_argument, "AverageCost: the cost window holds too many samples");
    window_samples_ = end > first ? static_cast<int>(end - first) : 0;
  }

  template <typename StateVector, typename InputVector>
  void add(Scalar t, const StateVector& x, const InputVector& u, Scalar reference) {
    // Half a sample of slack so that t_k computed as k * Ts in floating point is classified
    // by the sample it is meant to be.
    const Scalar half = sample_time_ / 2;
    if (t < start_ - half || t >= end_ - half) return;
    sum_ += stage_cost(x, u, reference, weights_);
    ++samples_;
  }

  // J_ac over the window; 0 if no sample fell inside it.
  [[nodiscard]] Scalar value() const {
    return samples_ == 0 ? Scalar(0) : sum_ * sample_time_ / (end_ - start_);
  }
  [[nodiscard]] Scalar sum() const { return sum_; }  // sum of l_k, without Ts (paper scale)
  [[nodiscard]] int samples() const { return samples_; }
  // The samples t_k = k Ts, k >= 0, inside the window, and whether add() saw all of them.
  [[nodiscard]] int window_samples() const { return window_samples_; }
  [[nodiscard]] bool covered() const { return samples_ >= window_samples_; }

 private:
  Scalar start_;
  Scalar end_;
  Scalar sample_time_;
  StageCostWeights<Scalar> weights_;
  Scalar sum_ = Scalar(0);
  int samples_ = 0;
  int window_samples_ = 0;
};

}  // namespace rlmpc
