// Loads a QpData problem into an ActiveSetSolver of any (static or Dynamic) size and returns
// the solution in dynamic vectors for the KKT checker.
#pragma once

#include <gtest/gtest.h>

#include "qp_test_support.hpp"
#include "rlmpc/qp/active_set_solver.hpp"

namespace rlmpc::test {

struct Solved {
  QpResult<double> result;
  VectorX z, yb, yc;
};

template <int NV, int NC>
void load(ActiveSetSolver<NV, NC>& solver, const QpData& qp) {
  using S = ActiveSetSolver<NV, NC>;
  ASSERT_EQ(solver.set_hessian(typename S::Hessian(qp.H)), QpStatus::Optimal);
  ASSERT_EQ(solver.set_constraints(typename S::ConstraintMatrix(qp.A)), QpStatus::Optimal);
}

template <int NV, int NC>
Solved solve(ActiveSetSolver<NV, NC>& solver, const QpData& qp) {
  using S = ActiveSetSolver<NV, NC>;
  Solved s;
  s.result = solver.solve(typename S::Vector(qp.f), typename S::Vector(qp.lb), typename S::Vector(qp.ub),
                          typename S::RowVector(qp.lbA), typename S::RowVector(qp.ubA));
  s.z = solver.solution();
  s.yb = solver.bound_multipliers();
  s.yc = solver.constraint_multipliers();
  return s;
}

// Scale of the objective's terms, for relative objective comparisons.
inline double objective_scale(const QpData& qp, const VectorX& z) {
  return 1.0 + std::abs(0.5 * z.dot(qp.H * z)) + std::abs(qp.f.dot(z));
}

}  // namespace rlmpc::test
