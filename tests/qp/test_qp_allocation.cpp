// solve() allocates nothing (every call of the C allocator counted: tests/support/
// allocation_counter.hpp), for static and Dynamic sizes, cold, warm and constrained solves.
#include "support/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "qp_test_support.hpp"
#include "rlmpc/qp/active_set_solver.hpp"

namespace rlmpc {
namespace {

template <int NV, int NC>
void expect_allocation_free(ActiveSetSolver<NV, NC>& solver, int n, int m) {
  using S = ActiveSetSolver<NV, NC>;
  std::mt19937 rng(21);
  test::RandomQpOptions o;
  o.active_bounds = n / 4;
  o.active_rows = n / 4;
  const test::KnownQp k = test::random_known_qp(rng, n, m, o);
  ASSERT_EQ(solver.set_hessian(typename S::Hessian(k.qp.H)), QpStatus::Optimal);
  ASSERT_EQ(solver.set_constraints(typename S::ConstraintMatrix(k.qp.A)), QpStatus::Optimal);
  const typename S::Vector f = k.qp.f, lb = k.qp.lb, ub = k.qp.ub;
  const typename S::RowVector lbA = k.qp.lbA, ubA = k.qp.ubA;
  const typename S::Vector free_lb = S::Vector::Constant(n, -test::kInf);
  const typename S::Vector free_ub = S::Vector::Constant(n, test::kInf);
  const typename S::RowVector free_lo = S::RowVector::Constant(m, -test::kInf);
  const typename S::RowVector free_up = S::RowVector::Constant(m, test::kInf);
  const typename S::Vector crossed_ub = lb.array() - 1.0;  // lb > ub, built outside the guard
  QpResult<double> cold, warm, unconstrained, infeasible;
  {
    test::ScopedNoAllocation guard;
    cold = solver.solve(f, lb, ub, lbA, ubA);
    warm = solver.solve(f, lb, ub, lbA, ubA);
    solver.reset_working_set();
    unconstrained = solver.solve(f, free_lb, free_ub, free_lo, free_up);
    infeasible = solver.solve(f, lb, crossed_ub, lbA, ubA);  // rejected
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_EQ(cold.status, QpStatus::Optimal);
  EXPECT_GT(cold.iterations, 0);
  EXPECT_EQ(warm.status, QpStatus::Optimal);
  EXPECT_EQ(unconstrained.status, QpStatus::Optimal);
  EXPECT_EQ(infeasible.status, QpStatus::InvalidInput);
}

TEST(QpAllocation, StaticSolveAllocatesNothing) {
  ActiveSetSolver<20, 30> solver;
  expect_allocation_free(solver, 20, 30);
}

TEST(QpAllocation, StaticSolveWithHeapGramAllocatesNothing) {
  // (50 + 100)^2 doubles exceed Eigen's fixed-size limit: the Gram matrix lives on the heap,
  // allocated by the constructor.
  auto solver = std::make_unique<ActiveSetSolver<50, 100>>();
  expect_allocation_free(*solver, 50, 100);
}

TEST(QpAllocation, DynamicSolveAllocatesNothing) {
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(17, 23);
  expect_allocation_free(solver, 17, 23);
}

}  // namespace
}  // namespace rlmpc
