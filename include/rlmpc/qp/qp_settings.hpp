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
  // Cap on working-set changes (additions plus removals) per solve. Checked between additions,
  // so one solve can exceed it by at most the number of removals one addition needs.
  int max_iterations = 200;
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
};

}  // namespace rlmpc
