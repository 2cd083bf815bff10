// Thousands of seeded random strictly convex QPs with known solutions (chosen solution, active
// set and multipliers), over static and Dynamic sizes and active-set sizes from empty to full:
// every solve must be Optimal, satisfy the KKT conditions to 1e-8 (scaled), find the known
// solution and report the objective at it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Cholesky>

#include "qp_solve_helpers.hpp"
#include "qp_test_support.hpp"
#include "rlmpc/qp/active_set_solver.hpp"

namespace rlmpc {
namespace {

using test::kKktTolerance;

struct Stats {
  int problems = 0;
  int iterations = 0;
  double worst_kkt = 0;
  double worst_solution_error = 0;
};

// Solves `count` random problems of size n x m (active-set sizes drawn uniformly) with the
// given solver type; the known solution must be matched to 1e-9 * cond(H) relative error
// (H's condition number bounds how far a KKT residual of order eps moves the solution).
template <int NV, int NC>
Stats run_random_problems(ActiveSetSolver<NV, NC>& solver, int n, int m, int count, unsigned seed,
                          double condition) {
  std::mt19937 rng(seed);
  Stats stats;
  for (int trial = 0; trial < count; ++trial) {
    test::RandomQpOptions o;
    o.condition = condition;
    o.active_bounds = std::uniform_int_distribution<int>(0, n)(rng);
    o.active_rows = std::uniform_int_distribution<int>(0, std::min(m, n - o.active_bounds))(rng);
    o.infinite_fraction = std::uniform_real_distribution<double>(0.0, 0.5)(rng);
    const test::KnownQp k = test::random_known_qp(rng, n, m, o);
    test::load(solver, k.qp);
    solver.reset_working_set();
    solver.settings().max_iterations = 10 * (n + m);
    const test::Solved s = test::solve(solver, k.qp);
    if (s.result.status != QpStatus::Optimal) {
      ADD_FAILURE() << to_string(s.result.status) << ", seed " << seed << " trial " << trial;
      continue;
    }
    const double kkt = test::kkt_residuals(k.qp, s.z, s.yb, s.yc).max();
    EXPECT_LE(kkt, kKktTolerance) << "seed " << seed << " trial " << trial;
    const double error = (s.z - k.z_star).lpNorm<Eigen::Infinity>() / (1 + k.z_star.lpNorm<Eigen::Infinity>());
    EXPECT_LE(error, 1e-13 * condition + 1e-12) << "seed " << seed << " trial " << trial;
    EXPECT_NEAR(s.result.objective, k.objective_star, 1e-10 * test::objective_scale(k.qp, k.z_star));
    EXPECT_TRUE(s.result.primal_feasible);
    EXPECT_EQ(s.result.active_bounds + s.result.active_constraints,
              static_cast<int>(std::count_if(solver.bound_states().begin(), solver.bound_states().end(),
                                             [](ConstraintState c) { return c != ConstraintState::Inactive; }) +
                               std::count_if(solver.constraint_states().begin(),
                                             solver.constraint_states().end(),
                                             [](ConstraintState c) { return c != ConstraintState::Inactive; })));
    stats.problems++;
    stats.iterations += s.result.iterations;
    stats.worst_kkt = std::max(stats.worst_kkt, kkt);
    stats.worst_solution_error = std::max(stats.worst_solution_error, error);
  }
  return stats;
}

void report(const char* name, const Stats& s) {
  std::printf("%-28s %5d problems, %.1f iterations on average, worst KKT %.2e, worst |z - z*| %.2e\n",
              name, s.problems, static_cast<double>(s.iterations) / std::max(1, s.problems), s.worst_kkt,
              s.worst_solution_error);
}

// Fixed sizes: 10 x 15 (all storage in the object) and 50 x 100 (the MPC's size, Gram matrix on
// the heap); tiny problems through the Dynamic solver (each fixed size is another slow-to-compile
// instantiation, and the 3 x 2 code paths are the Dynamic ones with other loop bounds).
TEST(RandomQps, Tiny) {
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(3, 2);
  report("3 x 2 dynamic", run_random_problems(solver, 3, 2, 1000, 11, 1e2));
}

TEST(RandomQps, SmallStatic) {
  ActiveSetSolver<10, 15> solver;
  report("10 x 15 static", run_random_problems(solver, 10, 15, 800, 12, 1e3));
}

TEST(RandomQps, MpcSizedStatic) {
  ActiveSetSolver<50, 100> solver;
  report("50 x 100 static", run_random_problems(solver, 50, 100, 100, 13, 1e4));
}

TEST(RandomQps, DynamicSizes) {
  std::mt19937 rng(14);
  Stats total;
  for (int round = 0; round < 120; ++round) {
    const int n = std::uniform_int_distribution<int>(1, 30)(rng);
    const int m = std::uniform_int_distribution<int>(0, 40)(rng);
    ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(n, m);
    const Stats s = run_random_problems(solver, n, m, 10, 1000 + round, std::pow(10.0, round % 6));
    total.problems += s.problems;
    total.iterations += s.iterations;
    total.worst_kkt = std::max(total.worst_kkt, s.worst_kkt);
    total.worst_solution_error = std::max(total.worst_solution_error, s.worst_solution_error);
  }
  report("dynamic 1..30 x 0..40", total);
}

// solve_from_unconstrained with [z0; A z0] formed independently of the solver (z0 = -H^{-1} f by
// Eigen's LDLT, not the solver's Gram matrix) reaches the known solution as solve() does; wrong
// sizes are InvalidInput and non-finite values NumericalFailure.
TEST(RandomQps, SolveFromGivenUnconstrainedValues) {
  using Solver = ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic>;
  std::mt19937 rng(15);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = std::uniform_int_distribution<int>(1, 30)(rng);
    const int m = std::uniform_int_distribution<int>(0, 40)(rng);
    test::RandomQpOptions o;
    o.condition = std::pow(10.0, trial % 5);
    o.active_bounds = std::uniform_int_distribution<int>(0, n)(rng);
    o.active_rows = std::uniform_int_distribution<int>(0, std::min(m, n - o.active_bounds))(rng);
    const test::KnownQp k = test::random_known_qp(rng, n, m, o);
    Solver solver(n, m);
    test::load(solver, k.qp);
    const test::VectorX z0 = -k.qp.H.ldlt().solve(k.qp.f);
    Solver::ItemValues values(n + m);
    values.head(n) = z0;
    if (m > 0) values.tail(m) = k.qp.A * z0;
    const auto r = solver.solve_from_unconstrained(values, k.qp.f, k.qp.lb, k.qp.ub, k.qp.lbA, k.qp.ubA);
    ASSERT_EQ(r.status, QpStatus::Optimal) << "trial " << trial;
    const test::VectorX z = solver.solution();
    EXPECT_LE(test::kkt_residuals(k.qp, z, solver.bound_multipliers(), solver.constraint_multipliers()).max(),
              kKktTolerance)
        << "trial " << trial;
    const double error = (z - k.z_star).lpNorm<Eigen::Infinity>() / (1 + k.z_star.lpNorm<Eigen::Infinity>());
    EXPECT_LE(error, 1e-13 * o.condition + 1e-12) << "trial " << trial;
    if (trial == 0) {
      Solver::ItemValues wrong(n + m + 1);
      wrong.setZero();
      EXPECT_EQ(solver.solve_from_unconstrained(wrong, k.qp.f, k.qp.lb, k.qp.ub, k.qp.lbA, k.qp.ubA).status,
                QpStatus::InvalidInput);
      values(0) = std::numeric_limits<double>::quiet_NaN();
      EXPECT_EQ(solver.solve_from_unconstrained(values, k.qp.f, k.qp.lb, k.qp.ub, k.qp.lbA, k.qp.ubA).status,
                QpStatus::NumericalFailure);
    }
  }
}

}  // namespace
}  // namespace rlmpc
