// Settings of the condensed linear MPC (paper, "Model Predictive Control and Suboptimal
// Performance", equations (2)-(5), and "MPC design and NNMPC training"): weights, the cost
// alignment convention, hard input bounds, soft state bounds and the solver's iteration cap.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

namespace rlmpc {

// Which predicted states enter the cost and which reference column each is compared with.
// Window column i is the reference at t_k + i Ts (reference/horizon_window.hpp).
enum class CostAlignment : std::uint8_t {
  // Equation (2) of the paper: sum_{i=0}^{N-1} ||x(i) - r(i)||_Q^2 + ||u(i)||_R^2, x(i) against
  // window column i. x(0) is the measured state, so its term is a constant; the terminal
  // weight, if any, adds ||x(N) - r(N)||_P^2.
  PaperEquation,
  // The MATLAB MPC toolbox's convention: sum_{i=1}^{N} ||x(i) - r(i)||_Q^2 (column i, i.e. the
  // reference at t_k + i Ts) + sum_{i=0}^{N-1} ||u(i)||_R^2; the terminal weight adds to x(N).
  // With the toolbox's tuning weights w the matrices are Q = diag(w^2), R = w_u^2.
  MatlabToolbox,
};

// NX states, NU inputs, NS soft-constrained state components (NS = 0: no state constraints and
// no slack variable). Defaults are neutral (identity weights, no bounds); the paper's design is
// in mpc/qube_paper_settings.hpp.
template <int NX, int NU, typename Scalar = double, int NS = 1>
struct MpcSettings {
  using StateMatrix = Eigen::Matrix<Scalar, NX, NX>;
  using InputMatrix = Eigen::Matrix<Scalar, NU, NU>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using SoftBounds = Eigen::Matrix<Scalar, NS, 1>;
  static constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();

  StateMatrix state_weight = StateMatrix::Identity();     // Q, symmetric positive semidefinite
  InputMatrix input_weight = InputMatrix::Identity();     // R, symmetric positive definite
  StateMatrix terminal_weight = StateMatrix::Zero();      // P on x(N) vs column N, PSD
  CostAlignment alignment = CostAlignment::PaperEquation;

  // Hard bounds u_min <= u(i) <= u_max, i = 0..N-1 (+-inf: none).
  Input input_lower = Input::Constant(-kInf);
  Input input_upper = Input::Constant(kInf);

  // Soft bounds x_min <= x_c(i) <= x_max on the components c = constrained_states[s],
  // i = 1..N (equation (4)). One slack eps >= 0 relaxes all of them,
  //   x_min - eps <= x_c(i) <= x_max + eps,
  // and costs rho_1 eps + rho_2 eps^2. The L1 term makes the penalty exact: when the bounds
  // can be met, eps = 0 and the solution equals that of the hard-constrained MPC as long as
  // rho_1 exceeds the sum of that problem's state-constraint multipliers. The quadratic term
  // (rho_2 > 0) keeps the QP strictly convex.
  std::array<int, NS> constrained_states{};
  SoftBounds state_lower = SoftBounds::Constant(-kInf);
  SoftBounds state_upper = SoftBounds::Constant(kInf);
  Scalar slack_linear_weight = Scalar(1e3);    // rho_1
  Scalar slack_quadratic_weight = Scalar(1e2);  // rho_2

  // Input-rate terms (docs/mpc.md, "Input-rate terms"), du(i) = u(i) - u(i-1), i = 0..N-1,
  // with u(-1) the last applied input (Mpc::last_input(): the Mpc remembers the u of its last
  // Ok step, 0 V otherwise; a caller that applies something else says so with
  // Mpc::set_last_input). The weight adds sum_i du(i)' S du(i) to the cost (S symmetric PSD;
  // the default 0 leaves the QP exactly as without it). The hard bounds
  //   input_rate_lower <= du(i) <= input_rate_upper   (lower <= 0 <= upper; +-inf: none)
  // become N NU general rows of the QP; they exist only in an Mpc<..., RateBounds = true>
  // (a compile-time size): the default Mpc has no such rows and refuses finite rate bounds.
  InputMatrix input_rate_weight = InputMatrix::Zero();  // S
  Input input_rate_lower = Input::Constant(-kInf);
  Input input_rate_upper = Input::Constant(kInf);

  // QP cap on working-set changes per control step; 0: the solver's automatic cap,
  // QpSettings::kIterationsPerItem (NV + NC) (1510 for the paper's MPC; docs/qp.md "Worst case").
  int max_iterations = 0;
  bool warm_start = true;    // start each solve from the previous, shifted working set

  // Validity range of a step's inputs (docs/mpc.md, "Plausibility"): a step whose state has
  // |x_i| > state_limit(i), or whose reference window has an entry of row i above
  // reference_limit(i) in magnitude (or any NaN/Inf), returns InvalidInput and u = 0 without
  // touching the QP. An entry <= 0 (the default) is derived at construction:
  //   kPlausibilityFactor (1e3) times the larger magnitude of the soft bounds of state i when
  //   both are finite and not both zero, otherwise kDefaultPlausibleMagnitude (1e6), a finite
  //   default for a state without a box. The reference of state i gets the same limit.
  // Set entries must be finite; Mpc::settings() shows the limits in force.
  using StateVector = Eigen::Matrix<Scalar, NX, 1>;
  static constexpr Scalar kPlausibilityFactor = Scalar(1e3);
  static constexpr Scalar kDefaultPlausibleMagnitude = Scalar(1e6);
  StateVector state_limit = StateVector::Zero();
  StateVector reference_limit = StateVector::Zero();

  // The MPC's constructor refuses a model (A, B) that is not stabilisable (an eigenvalue with
  // |lambda| >= 1 that the input cannot move: rank [A - lambda I, B] < NX, the PBH test,
  // model/stabilizability.hpp). false skips the check (e.g. a model augmented with a constant
  // disturbance state, which is uncontrollable by design).
  bool require_stabilizable = true;
};

}  // namespace rlmpc
