// The plant side of a closed-loop simulation: anything with `next(x, u)` advancing the state by
// one sample period. DiscreteLtiModel (the paper's linear plant, equation (1)) satisfies it as
// is; RungeKuttaPlant wraps a continuous nonlinear system (the QUBE-Servo 2 of "Dynamic Model")
// integrated by RK4 with sub-steps under a zero-order hold.
#pragma once

#include <concepts>

#include "rlmpc/model/rk4.hpp"

namespace rlmpc {

template <typename P>
concept Plant = requires(const P& plant, const typename P::State& x, const typename P::Input& u) {
  typename P::State;
  typename P::Input;
  { plant.next(x, u) } -> std::convertible_to<typename P::State>;
};

// x(k+1) = RK4 over one sample period of the continuous system with u held, `substeps` equal
// RK4 steps (default 10: 1 ms steps at Ts = 0.01 s, far below the pendulum's time constants).
template <typename System>
class RungeKuttaPlant {
 public:
  using State = typename System::State;
  using Input = typename System::Input;
  using Scalar = typename State::Scalar;

  RungeKuttaPlant(const System& system, Scalar sample_time, int substeps = 10)
      : system_(system), sample_time_(sample_time), substeps_(substeps) {}

  [[nodiscard]] State next(const State& x, const Input& u) const {
    return rk4_integrate(system_, x, u, sample_time_, substeps_);
  }
  [[nodiscard]] const System& system() const { return system_; }
  [[nodiscard]] Scalar sample_time() const { return sample_time_; }

 private:
  System system_;
  Scalar sample_time_;
  int substeps_;
};

}  // namespace rlmpc
