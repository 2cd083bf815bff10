// Settings of the dense active-set QP solver (qp/active_set_solver.hpp). Plain aggregate; the
// defaults are for double and are loosened for float, whose epsilon is 1e-7.
#pragma once

#include <type_traits>

namespace rlmpc {
namespace detail {

template <typename Scalar>
[[nodiscard]] constexpr Scalar qp_default(double for_double, double for_float) {
  return static_cast<Scalar>(std::is_same_v<Scalar, float> ? for_float : for_double);
}

}  // namespace detail

template <typename Scalar = double>
struct QpSettings {
  // Cap on working-set changes (additions plus removals) per solve. 0 (the default): automatic,
  // kIterationsPerItem (NV + NC), so that the cap grows with the problem (docs/qp.md "Iteration
  // cap": cold solves of dense 50-variable problems with 25-40 active constraints at cond(H) up
  // to 1e8 took at most 5.8 (NV + NC) changes, so 10 leaves a margin of 1.7). Negative:
  // InvalidInput. Checked between additions, so a solve makes at most cap + 2 NV changes (one
  // addition drops at most NV members, the final multiplier re-solve at most NV more): the
  // solve's work is bounded by construction (ActiveSetSolver::max_changes()).
  int max_iterations = 0;
  static constexpr int kIterationsPerItem = 10;
  // A constraint l <= a'z is violated when (l - a'z) / ||a|| > tol * (1 + |l| / ||a||) (and
  // likewise for upper bounds): relative to the size of the bound, invariant to row scaling.
  Scalar feasibility_tolerance = detail::qp_default<Scalar>(1e-9, 1e-5);
  // A dual step direction component r_j counts as blocking only when r_j > dual_tolerance
  // (r is dimensionless: the change of multiplier j per unit of the entering multiplier).
  Scalar dual_tolerance = detail::qp_default<Scalar>(1e-12, 1e-6);
  // A constraint is linearly dependent on the working set when its squared distance from the
  // working set's span in the H^{-1} metric is below this fraction of its squared H^{-1} norm.
  Scalar dependency_tolerance = detail::qp_default<Scalar>(1e-12, 1e-6);
  // Iterative-refinement steps on the final working set's KKT system, with the original H and
  // A (each O(NV^2 + q NV), skipped when the working set is empty). They remove the rounding
  // that a poorly conditioned H leaves in z, so the KKT conditions hold to rounding of the data.
  int refinement_steps = 1;
  // Verification of the final working set: at the (refined) solution, every bound and row is
  // evaluated from the data (x and A x, O(NC NV)); a constraint outside the working set that is
  // violated beyond verification_tolerance (relative like feasibility_tolerance, and never
  // looser than it) re-enters the iteration. Up to verification_rounds such re-entries per
  // solve; if a violation beyond feasibility_tolerance remains after them the solve is not
  // Optimal (NumericalFailure). The scan inside the iteration reads constraint values from the
  // Gram matrix, z = z0 + H^{-1} N_W u, which cancels large terms when H is poorly conditioned:
  // in float that alone returned "optimal" points violating rows by O(1) (docs/qp.md).
  Scalar verification_tolerance = detail::qp_default<Scalar>(1e-9, 1e-6);
  int verification_rounds = 8;
};

}  // namespace rlmpc
