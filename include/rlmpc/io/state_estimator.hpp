// State estimator for the QUBE-Servo 2: turns the two measured encoder angles into the 4-state
// x = [theta, alpha, theta_dot, alpha_dot] the controllers need (paper: "Dynamic Model"; the
// real-world experiments of "Results" only measure angles). The angles are passed through;
// each velocity is a second-order low-pass filtered derivative
//
//   V(s) / Y(s) = w_n^2 s / (s^2 + 2 zeta w_n s + w_n^2),
//
// i.e. s Y(s) seen through a unit-DC-gain second-order low-pass: a ramp's slope is recovered
// exactly in steady state, quantization steps (2 pi / 2048 rad per sample become 0.3 rad/s
// when differenced at 100 Hz) are attenuated at 40 dB/decade above w_n. Discretized with the
// bilinear (Tustin) transform s = (2 / Ts) (z - 1)/(z + 1), not prewarped: prewarping at w_n
// would scale the low-frequency derivative gain by (w_n Ts / 2) / tan(w_n Ts / 2) (-8.5 % at
// the defaults), while plain Tustin keeps it exact and only moves the digital natural
// frequency to (2 / Ts) atan(w_n Ts / 2) (92.7 rad/s for w_n = 100). Defaults: w_n = 100
// rad/s (16 Hz; the pendulum's unstable pole is 13.6 rad/s, where the filter lags ~14
// degrees), zeta = 0.9 (no visible overshoot), Ts = 0.01 s.
#pragma once

#include <cmath>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/io/plant_io.hpp"

namespace rlmpc {

template <typename Scalar = double>
struct DerivativeFilterSettings {
  Scalar bandwidth = Scalar(100);   // w_n [rad/s], below the Nyquist frequency pi / Ts
  Scalar damping = Scalar(0.9);     // zeta
  Scalar sample_time = Scalar(0.01);  // Ts [s]
};

// One filtered differentiator y_k -> v_k (a biquad, direct form I). Allocation-free.
template <typename Scalar = double>
class DerivativeFilter {
 public:
  // Throws std::invalid_argument unless 0 < w_n < pi / Ts, zeta > 0 and Ts > 0, all finite.
  explicit DerivativeFilter(const DerivativeFilterSettings<Scalar>& settings = {}) {
    const double wn = static_cast<double>(settings.bandwidth);
    const double zeta = static_cast<double>(settings.damping);
    const double ts = static_cast<double>(settings.sample_time);
    if (!(ts > 0) || !std::isfinite(ts) || !(wn > 0) || !(wn * ts < 3.141592653589793) ||
        !(zeta > 0) || !std::isfinite(zeta)) {
      RLMPC_THROW(std::invalid_argument,
          "DerivativeFilter: need finite sample_time > 0, 0 < bandwidth < pi / sample_time, "
          "finite damping > 0");
    }
    const double c = 2 / ts;
    const double a0 = c * c + 2 * zeta * wn * c + wn * wn;
    b0_ = static_cast<Scalar>(wn * wn * c / a0);  // b1 = 0, b2 = -b0: no response to a constant
    a1_ = static_cast<Scalar>((2 * wn * wn - 2 * c * c) / a0);
    a2_ = static_cast<Scalar>((c * c - 2 * zeta * wn * c + wn * wn) / a0);
  }

  // Starts from a resting signal at y0 (zero velocity).
  void reset(Scalar y0) noexcept {
    y1_ = y2_ = y0;
    v1_ = v2_ = Scalar(0);
  }

  // Takes y_k, returns v_k.
  Scalar update(Scalar y) noexcept {
    const Scalar v = b0_ * (y - y2_) - a1_ * v1_ - a2_ * v2_;
    y2_ = y1_;
    y1_ = y;
    v2_ = v1_;
    v1_ = v;
    return v;
  }

 private:
  Scalar b0_ = Scalar(0);
  Scalar a1_ = Scalar(0);
  Scalar a2_ = Scalar(0);
  Scalar y1_ = Scalar(0), y2_ = Scalar(0), v1_ = Scalar(0), v2_ = Scalar(0);
};

// The QUBE's 4-state estimate from encoder angles. Usable on its own (e.g. by a trainer that
// steps a SimulatedQube directly) or inside FixedRateLoop.
template <typename Scalar = double>
class StateEstimator {
 public:
  using State = Eigen::Matrix<Scalar, 4, 1>;

  explicit StateEstimator(const DerivativeFilterSettings<Scalar>& settings = {})
      : arm_(settings), pendulum_(settings) {}

  // Restarts both filters at rest at the given angles (first sample of a run).
  void reset(Scalar theta, Scalar alpha) noexcept {
    arm_.reset(theta);
    pendulum_.reset(alpha);
    x_ << theta, alpha, Scalar(0), Scalar(0);
  }
  void reset(const Measurement<Scalar>& m) noexcept { reset(m.theta, m.alpha); }

  // One sample: x = [theta, alpha, filtered d theta/dt, filtered d alpha/dt].
  const State& update(Scalar theta, Scalar alpha) noexcept {
    x_ << theta, alpha, arm_.update(theta), pendulum_.update(alpha);
    return x_;
  }
  const State& update(const Measurement<Scalar>& m) noexcept { return update(m.theta, m.alpha); }

  [[nodiscard]] const State& state() const noexcept { return x_; }

 private:
  DerivativeFilter<Scalar> arm_;
  DerivativeFilter<Scalar> pendulum_;
  State x_ = State::Zero();
};

}  // namespace rlmpc
