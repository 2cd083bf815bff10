// Warm starts (same solution as a cold start in fewer iterations; bad warm sets are repaired)
// and degenerate problems: duplicate and redundant rows, lb == ub, weakly active constraints,
// more active constraints than variables, and badly conditioned H (1e8).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "qp_solve_helpers.hpp"
#include "qp_test_support.hpp"
#include "rlmpc/qp/active_set_solver.hpp"

namespace rlmpc {
namespace {

using test::kInf;
using test::MatrixX;
using test::QpData;
using test::VectorX;
using Solver = ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic>;

using test::kKktTolerance;

void expect_kkt(const QpData& qp, const test::Solved& s) {
  ASSERT_EQ(s.result.status, QpStatus::Optimal);
  const test::KktResiduals r = test::kkt_residuals(qp, s.z, s.yb, s.yc);
  EXPECT_LE(r.max(), kKktTolerance) << "st " << r.stationarity << " pr " << r.primal << " du " << r.dual
                                    << " co " << r.complementarity;
}

TEST(WarmStart, SlowlyChangingLinearTermMatchesColdStartInFewerIterations) {
  std::mt19937 rng(31);
  test::RandomQpOptions o;
  o.active_bounds = 8;
  o.active_rows = 10;
  test::KnownQp k = test::random_known_qp(rng, 30, 40, o);
  const VectorX f0 = k.qp.f;
  const VectorX direction = VectorX::Random(30) * f0.lpNorm<Eigen::Infinity>();
  Solver warm(30, 40), cold(30, 40);
  test::load(warm, k.qp);
  test::load(cold, k.qp);
  int warm_iterations = 0, cold_iterations = 0;
  for (int step = 0; step < 50; ++step) {
    k.qp.f = f0 + 0.002 * step * direction;
    const test::Solved w = test::solve(warm, k.qp);
    cold.reset_working_set();
    const test::Solved c = test::solve(cold, k.qp);
    expect_kkt(k.qp, w);
    expect_kkt(k.qp, c);
    EXPECT_LE((w.z - c.z).lpNorm<Eigen::Infinity>(), 1e-10 * (1 + c.z.lpNorm<Eigen::Infinity>()));
    if (step > 0) {
      warm_iterations += w.result.iterations;
      cold_iterations += c.result.iterations;
    }
  }
  EXPECT_LT(warm_iterations * 4, cold_iterations);
  std::printf("49 warm solves: %d iterations, cold: %d\n", warm_iterations, cold_iterations);
}

TEST(WarmStart, ExplicitOptimalWorkingSetNeedsNoChange) {
  std::mt19937 rng(32);
  test::RandomQpOptions o;
  o.active_bounds = 5;
  o.active_rows = 6;
  const test::KnownQp k = test::random_known_qp(rng, 15, 20, o);
  Solver a(15, 20), b(15, 20);
  test::load(a, k.qp);
  test::load(b, k.qp);
  const test::Solved first = test::solve(a, k.qp);
  ASSERT_GT(first.result.iterations, 0);
  ASSERT_TRUE(b.set_working_set(a.bound_states(), a.constraint_states()));
  const test::Solved second = test::solve(b, k.qp);
  expect_kkt(k.qp, second);
  EXPECT_EQ(second.result.iterations, 0);
  EXPECT_LE((second.z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-10);
}

TEST(WarmStart, WrongWarmSetsAreRepaired) {
  std::mt19937 rng(33);
  std::uniform_int_distribution<int> pick(0, 2);
  for (int trial = 0; trial < 100; ++trial) {
    test::RandomQpOptions o;
    o.active_bounds = 4;
    o.active_rows = 4;
    o.infinite_fraction = 0.3;
    const test::KnownQp k = test::random_known_qp(rng, 12, 16, o);
    Solver solver(12, 16);
    test::load(solver, k.qp);
    // Random states, including members at infinite bounds and of the wrong side.
    std::vector<ConstraintState> bounds(12), rows(16);
    for (auto& s : bounds) s = static_cast<ConstraintState>(pick(rng));
    for (auto& s : rows) s = static_cast<ConstraintState>(pick(rng));
    ASSERT_TRUE(solver.set_working_set(bounds, rows));
    const test::Solved s = test::solve(solver, k.qp);
    expect_kkt(k.qp, s);
    EXPECT_LE((s.z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-10) << trial;
  }
}

TEST(Degenerate, DuplicateAndRedundantRows) {
  std::mt19937 rng(34);
  for (int trial = 0; trial < 200; ++trial) {
    test::RandomQpOptions o;
    o.active_bounds = 2;
    o.active_rows = 4;
    test::KnownQp k = test::random_known_qp(rng, 8, 6, o);
    QpData qp = k.qp;
    // Append duplicates of every row (same bounds), a tighter-or-equal copy, and a redundant
    // row that is the sum of rows 0 and 1 with bounds that hold at z* (active if both are).
    const int m = 6;
    qp.A.conservativeResize(2 * m + 1, Eigen::NoChange);
    qp.lbA.conservativeResize(2 * m + 1);
    qp.ubA.conservativeResize(2 * m + 1);
    qp.A.middleRows(m, m) = k.qp.A;
    qp.lbA.segment(m, m) = k.qp.lbA;
    qp.ubA.segment(m, m) = k.qp.ubA;
    qp.A.row(2 * m) = k.qp.A.row(0) + k.qp.A.row(1);
    const double value = qp.A.row(2 * m).dot(k.z_star);
    qp.lbA(2 * m) = (std::isfinite(k.qp.lbA(0)) && std::isfinite(k.qp.lbA(1))) ? k.qp.lbA(0) + k.qp.lbA(1) : value - 1;
    qp.ubA(2 * m) = (std::isfinite(k.qp.ubA(0)) && std::isfinite(k.qp.ubA(1))) ? k.qp.ubA(0) + k.qp.ubA(1) : value + 1;
    qp.lbA(2 * m) = std::min(qp.lbA(2 * m), value);
    qp.ubA(2 * m) = std::max(qp.ubA(2 * m), value);
    Solver solver(8, 2 * m + 1);
    test::load(solver, qp);
    const test::Solved s = test::solve(solver, qp);
    expect_kkt(qp, s);
    EXPECT_LE((s.z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-9) << trial;
    // Warm start from a set that holds both copies of every row: dependent members are dropped.
    std::vector<ConstraintState> rows(2 * m + 1, ConstraintState::AtLower);
    std::vector<ConstraintState> bounds(8, ConstraintState::Inactive);
    solver.set_working_set(bounds, rows);
    const test::Solved w = test::solve(solver, qp);
    expect_kkt(qp, w);
    EXPECT_LE((w.z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-9) << trial;
  }
}

TEST(Degenerate, EqualitiesWeaklyActiveAndOverdeterminedVertices) {
  std::mt19937 rng(35);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 10, m = 12;
    test::RandomQpOptions o;
    o.active_bounds = 3 + trial % 4;
    o.active_rows = 6;             // with the bounds: up to 12 constraints through z* (n = 10)
    o.weakly_active = 1 + trial % 3;  // zero multipliers: degenerate (also makes it solvable)
    o.equalities = 2;
    const test::KnownQp k = test::random_known_qp(rng, n, m, o);
    Solver solver(n, m);
    test::load(solver, k.qp);
    const test::Solved s = test::solve(solver, k.qp);
    expect_kkt(k.qp, s);
    EXPECT_LE((s.z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-9) << trial;
  }
}

TEST(Degenerate, FixedVariablesAndDuplicateEqualities) {
  // lb == ub on some variables, and the same equality row twice (consistent).
  std::mt19937 rng(36);
  for (int trial = 0; trial < 100; ++trial) {
    test::RandomQpOptions o;
    o.active_bounds = 3;
    o.active_rows = 2;
    o.equalities = 5;
    test::KnownQp k = test::random_known_qp(rng, 7, 3, o);
    QpData qp = k.qp;
    qp.A.conservativeResize(4, Eigen::NoChange);
    qp.lbA.conservativeResize(4);
    qp.ubA.conservativeResize(4);
    qp.A.row(3) = 2.0 * qp.A.row(0);  // scaled duplicate
    const double value = qp.A.row(3).dot(k.z_star);
    qp.lbA(3) = qp.ubA(3) = value;
    Solver solver(7, 4);
    test::load(solver, qp);
    const test::Solved s = test::solve(solver, qp);
    expect_kkt(qp, s);
    EXPECT_LE((s.z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-9) << trial;
  }
}

TEST(Degenerate, BadlyConditionedHessian) {
  std::mt19937 rng(37);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 5 + trial % 20, m = 3 + trial % 15;
    test::RandomQpOptions o;
    o.condition = 1e8;
    o.active_bounds = trial % (n / 2 + 1);
    o.active_rows = std::min(m, n - o.active_bounds) / 2;
    const test::KnownQp k = test::random_known_qp(rng, n, m, o);
    Solver solver(n, m);
    test::load(solver, k.qp);
    const test::Solved s = test::solve(solver, k.qp);
    expect_kkt(k.qp, s);
    // cond(H) = 1e8 amplifies rounding-level residuals in z: bound 1e-13 * cond.
    EXPECT_LE((s.z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-13 * 1e8 * (1 + k.z_star.lpNorm<Eigen::Infinity>()));
  }
}

}  // namespace
}  // namespace rlmpc
