// Status and result of one QP solve (qp/active_set_solver.hpp). Paper: the MPC's online QP,
// section "Model Predictive Control and Suboptimal Performance".
#pragma once

#include <cstdint>

namespace rlmpc {

// Outcome of ActiveSetSolver::solve (and of its set-up calls).
enum class QpStatus : std::uint8_t {
  Optimal,              // KKT conditions hold to the settings' tolerances
  IterationLimit,       // stopped after QpSettings::max_iterations working-set changes
  Infeasible,           // no point satisfies the constraints (a violated constraint cannot enter)
  InvalidInput,         // NaN/Inf data, lb > ub, lbA > ubA, wrong sizes, or set-up missing
  NotPositiveDefinite,  // H is not symmetric positive definite (set_hessian)
  NumericalFailure,     // the data were finite but the solve overflowed: a non-finite
                        // unconstrained minimum, iterate or objective (data too large for
                        // the floating-point range); solution() must not be used
};

[[nodiscard]] constexpr const char* to_string(QpStatus status) {
  switch (status) {
    case QpStatus::Optimal: return "optimal";
    case QpStatus::IterationLimit: return "iteration limit";
    case QpStatus::Infeasible: return "infeasible";
    case QpStatus::InvalidInput: return "invalid input";
    case QpStatus::NotPositiveDefinite: return "not positive definite";
    case QpStatus::NumericalFailure: return "numerical failure";
  }
  return "unknown";
}

// Summary of one solve; the solution, multipliers and working set are read from the solver.
template <typename Scalar = double>
struct QpResult {
  QpStatus status = QpStatus::InvalidInput;
  int iterations = 0;            // working-set changes (constraints added or dropped)
  Scalar objective = Scalar(0);  // 1/2 z'Hz + f'z at the returned z
  int active_bounds = 0;         // size of the final working set among the bounds
  int active_constraints = 0;    // ... and among the general rows
  // Whether the returned z satisfies every constraint to the feasibility tolerance. Always true
  // when Optimal. The dual method's iterates are dual feasible and become primal feasible only
  // at the optimum, so on IterationLimit or Infeasible it is normally false.
  bool primal_feasible = false;
  // Largest violation of a constraint by z, each row scaled by 1/||a_i|| (0 when feasible).
  Scalar max_violation = Scalar(0);
};

}  // namespace rlmpc
