// The paper's MPC design for the QUBE-Servo 2 ("MPC design and NNMPC training"): q = (5, 5, 0,
// 0), r = 0.5, |u| <= 12 V, |x1| <= 2 rad (soft), N = 50, Ts = 0.01 s; and the same design in
// the MATLAB toolbox's weight semantics that reproduces the absolute numbers of Table II
// ("paper scale": Q = diag(25, 25, 0, 0), R = 0.25, cost on x(1..N)). See docs/mpc.md.
#pragma once

#include "rlmpc/mpc/mpc_settings.hpp"

namespace rlmpc {

inline constexpr double kQubePaperSampleTime = 0.01;  // Ts [s]
inline constexpr int kQubePaperHorizon = 50;          // N

// Equation (2) read literally: Q = diag(5, 5, 0, 0), R = 0.5, cost on x(0..N-1).
template <typename Scalar = double>
[[nodiscard]] MpcSettings<4, 1, Scalar, 1> qube_paper_mpc_settings() {
  MpcSettings<4, 1, Scalar, 1> s;
  s.state_weight.setZero();
  s.state_weight.diagonal() << 5, 5, 0, 0;
  s.input_weight(0, 0) = Scalar(0.5);
  s.alignment = CostAlignment::PaperEquation;
  s.input_lower(0) = Scalar(-12);
  s.input_upper(0) = Scalar(12);
  s.constrained_states = {0};
  s.state_lower(0) = Scalar(-2);
  s.state_upper(0) = Scalar(2);
  return s;
}

// The MATLAB toolbox semantics of the same tuning (weights enter squared, cost on x(1..N)).
template <typename Scalar = double>
[[nodiscard]] MpcSettings<4, 1, Scalar, 1> qube_paper_scale_mpc_settings() {
  MpcSettings<4, 1, Scalar, 1> s = qube_paper_mpc_settings<Scalar>();
  s.state_weight.diagonal() << 25, 25, 0, 0;
  s.input_weight(0, 0) = Scalar(0.25);
  s.alignment = CostAlignment::MatlabToolbox;
  return s;
}

}  // namespace rlmpc
