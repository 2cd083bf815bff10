// Classical fourth-order Runge-Kutta integration of x' = f(x, u) with u held constant over the
// step (zero-order hold, as a DAC does), split into equal sub-steps. Used for the nonlinear
// plants (simulated QUBE-Servo 2) and for checking the exact discretization.
#pragma once

#include <concepts>

#include <Eigen/Core>

namespace rlmpc {

// A continuous-time system: `derivative(x, u)` returns x' as an object convertible to State.
template <typename System, typename State, typename Input>
concept ContinuousDynamics = requires(const System& s, const State& x, const Input& u) {
  { s.derivative(x, u) } -> std::convertible_to<State>;
};

// Integrates `system` from x over `duration` with `substeps` RK4 steps (>= 1) and constant u.
// Allocation-free for fixed-size State/Input.
template <typename System, typename State, typename Input>
  requires ContinuousDynamics<System, State, Input>
[[nodiscard]] State rk4_integrate(const System& system, const State& x, const Input& u,
                                  typename State::Scalar duration, int substeps = 1) {
  using Scalar = typename State::Scalar;
  const Scalar h = duration / static_cast<Scalar>(substeps < 1 ? 1 : substeps);
  State state = x;
  for (int i = 0; i < (substeps < 1 ? 1 : substeps); ++i) {
    const State k1 = system.derivative(state, u);
    const State k2 = system.derivative(State(state + (h / 2) * k1), u);
    const State k3 = system.derivative(State(state + (h / 2) * k2), u);
    const State k4 = system.derivative(State(state + h * k3), u);
    state += (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return state;
}

}  // namespace rlmpc
