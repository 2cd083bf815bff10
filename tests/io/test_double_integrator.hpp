// The double integrator (a cart on a rail: p' = v, v' = a) for the io tests of the generic
// FixedRateLoop: the simulated plant, its loop shape and settings, and a PD policy.
#pragma once

#include <Eigen/Core>

#include "rlmpc/core/policy.hpp"
#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/loop_plant_shape.hpp"
#include "rlmpc/io/simulated_lti_plant.hpp"

namespace rlmpc::test {

inline constexpr double kCartTs = 0.02;  // examples/double_integrator.cpp's sample time [s]

using CartPlant = SimulatedLtiPlant<2, 1, 1, double>;  // y = p
using CartShape = CartPlant::Shape;                    // MeasuredPositionsShape<1, 1>

inline CartPlant::Settings cart_plant_settings() {
  CartPlant::Settings s;
  s.model.A << 0, 1,
               0, 0;
  s.model.B << 0, 1;
  return s;
}

// Ts = 20 ms, |p| < 2 m, a position jump of more than 0.2 m per sample is a glitch, J_ac over
// the first 5 s with the example's weights (10 (p - r)^2 + 0.1 a^2).
inline LoopSettings<double, CartShape> cart_loop_settings() {
  LoopSettings<double, CartShape> s;
  s.sample_time = kCartTs;
  s.deadline = kCartTs;
  s.output_limit(0) = 2.0;
  s.max_output_step(0) = 0.2;
  s.estimator.sample_time = kCartTs;
  s.estimator.bandwidth = 50.0;  // below pi / Ts = 157 rad/s
  s.voltage_limit = 2.0;         // |a| <= 2 m/s^2
  s.cost_window_start = 0.0;
  s.cost_window_end = 5.0;
  s.cost_weights = {10.0, 0.0, 0.1, /*tracked_state=*/0, /*regulated_state=*/1};
  return s;
}

// u = kp (w_p - p) - kd v + bias, for NY independent axes (each a double integrator):
// x = [p_1..p_NY, v_1..v_NY].
template <int NY = 1, int N = 10>
struct AxesPdPolicy {
  using Scalar = double;
  static constexpr int kStates = 2 * NY;
  static constexpr int kInputs = NY;
  static constexpr int kHorizon = N;
  using State = Eigen::Matrix<double, kStates, 1>;
  using ReferenceWindow = Eigen::Matrix<double, kStates, N + 1>;

  double kp = 16.0;  // s^2 + 5 s + 16: w_n = 4 rad/s, zeta = 0.63
  double kd = 5.0;
  double bias = 0.0;
  int resets = 0;

  PolicyAction<double, NY> act(const State& x, const ReferenceWindow& window) {
    PolicyAction<double, NY> a;
    for (int i = 0; i < NY; ++i) a.u(i) = kp * (window(i, 0) - x(i)) - kd * x(NY + i) + bias;
    return a;
  }
  void reset() { ++resets; }
};

using CartPd = AxesPdPolicy<1>;

}  // namespace rlmpc::test
