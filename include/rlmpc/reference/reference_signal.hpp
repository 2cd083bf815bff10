// Reference trajectories f_ref(t) for the tracked output(s): sinusoids (the paper's sin(t),
// 0.8 sin(t), sin(2t), ...), square waves, steps, and a constant. Each maps a time in seconds to
// a scalar; a ReferenceSignal concept lets the evaluator and training loops take any of them.
#pragma once

#include <cmath>
#include <concepts>
#include <numbers>

namespace rlmpc {

// Anything with `value(t)` returning the reference at time t [s].
template <typename R, typename Scalar>
concept ReferenceSignal = requires(const R& r, Scalar t) {
  { r.value(t) } -> std::convertible_to<Scalar>;
};

// amplitude * sin(angular_frequency * t + phase) + offset.
template <typename Scalar = double>
struct SineReference {
  Scalar amplitude = Scalar(1);
  Scalar angular_frequency = Scalar(1);  // [rad/s]; the paper's sin(t) has 1, sin(2t) has 2
  Scalar phase = Scalar(0);              // [rad]
  Scalar offset = Scalar(0);
  [[nodiscard]] Scalar value(Scalar t) const {
    return amplitude * std::sin(angular_frequency * t + phase) + offset;
  }
};

// A square wave of the given amplitude and period: +amplitude for the first half of each
// period (starting at t = delay), -amplitude for the second half, 0 before `delay`.
template <typename Scalar = double>
struct SquareReference {
  Scalar amplitude = Scalar(1);
  Scalar period = Scalar(2);  // [s]
  Scalar delay = Scalar(0);   // [s]
  Scalar offset = Scalar(0);
  [[nodiscard]] Scalar value(Scalar t) const {
    if (t < delay) return offset;
    const Scalar phase = std::fmod(t - delay, period);
    return (phase < period / 2 ? amplitude : -amplitude) + offset;
  }
};

// 0 before `time`, `amplitude` from `time` on.
template <typename Scalar = double>
struct StepReference {
  Scalar amplitude = Scalar(1);
  Scalar time = Scalar(0);
  [[nodiscard]] Scalar value(Scalar t) const { return t >= time ? amplitude : Scalar(0); }
};

template <typename Scalar = double>
struct ConstantReference {
  Scalar level = Scalar(0);
  [[nodiscard]] Scalar value(Scalar /*t*/) const { return level; }
};

}  // namespace rlmpc
