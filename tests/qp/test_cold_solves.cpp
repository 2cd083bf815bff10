// Issue 17 items 3-5: cold solves finish with the default (automatic) cap, the number of
// working-set changes never exceeds the documented bound, and float solves are verified against
// their data (no "optimal" point that violates a constraint left out of the working set).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "qp_solve_helpers.hpp"
#include "qp_test_support.hpp"
#include "rlmpc/qp/active_set_solver.hpp"

namespace rlmpc::test {
namespace {

using DynamicSolver = ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic>;

// Dense 50-variable problems with 25-40 strictly active constraints (bounds and rows), m = 25,
// 50, 100 rows, cond(H) 1e2 to 1e8, from an empty working set with the default settings.
TEST(ColdSolve, DenseFiftyVariableProblemsReachOptimalWithDefaults) {
  constexpr int n = 50;
  int max_iterations = 0;
  for (int m : {25, 50, 100}) {
    for (double condition : {1e2, 1e4, 1e6, 1e8}) {
      for (int seed = 0; seed < 8; ++seed) {
        const ColdProblem p = cold_dense_problem(n, m, condition, seed);
        const KnownQp& k = p.known;
        const RandomQpOptions& o = p.options;
        DynamicSolver solver(n, m);
        load(solver, k.qp);
        EXPECT_EQ(solver.iteration_cap(), QpSettings<double>::kIterationsPerItem * (n + m));
        const Solved s = solve(solver, k.qp);
        ASSERT_EQ(s.result.status, QpStatus::Optimal) << "m " << m << " cond " << condition << " seed " << seed;
        EXPECT_EQ(s.result.active_bounds + s.result.active_constraints, o.active_bounds + o.active_rows);
        // The refinement leaves the scaled residuals at rounding level, also where it skips
        // H^{-1} rho (stationarity residual within 8 eps of its scale; 100 seeds a case: worst
        // 5.7e-15, docs/qp.md "Refinement"), far inside kKktTolerance.
        EXPECT_LE(kkt_residuals(k.qp, s.z, s.yb, s.yc).max(), 1e-13)
            << "m " << m << " cond " << condition << " seed " << seed;
        EXPECT_LE(s.result.iterations, solver.max_changes());
        max_iterations = std::max(max_iterations, s.result.iterations);
      }
    }
  }
  // The problems are hard cold starts (hundreds of changes), far more than the old fixed 200.
  EXPECT_GT(max_iterations, 200);
  RecordProperty("max_cold_iterations", max_iterations);
}

// Whatever the cap, a solve stops after at most max_changes() = cap + 2 NV working-set changes,
// with IterationLimit (never Optimal unless it is) and resumes from where it stopped.
TEST(ColdSolve, ChangesNeverExceedTheBoundForAnyCap) {
  std::mt19937 rng(4242);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 20 + trial % 21;
    const int m = 10 + (trial * 7) % 31;
    RandomQpOptions o;
    o.condition = 1e4;
    o.active_bounds = n / 4;
    o.active_rows = std::min(m, n / 3);
    const KnownQp k = random_known_qp(rng, n, m, o);
    DynamicSolver solver(n, m);
    load(solver, k.qp);
    const int cap = 1 + trial % 13;
    solver.settings().max_iterations = cap;
    EXPECT_EQ(solver.iteration_cap(), cap);
    EXPECT_EQ(solver.max_changes(), cap + 2 * n);
    const Solved s = solve(solver, k.qp);
    EXPECT_LE(s.result.iterations, solver.max_changes()) << "trial " << trial;
    if (s.result.status == QpStatus::IterationLimit) {
      EXPECT_FALSE(s.result.primal_feasible);
      EXPECT_GE(s.result.iterations, cap);
    } else {
      EXPECT_EQ(s.result.status, QpStatus::Optimal) << "trial " << trial;
    }
  }
}

TEST(HostileQpSettings, NegativeIterationCapIsInvalidInput) {
  std::mt19937 rng(5);
  const KnownQp k = random_known_qp(rng, 6, 4, RandomQpOptions{});
  DynamicSolver solver(6, 4);
  load(solver, k.qp);
  solver.settings().max_iterations = -1;
  EXPECT_EQ(solve(solver, k.qp).result.status, QpStatus::InvalidInput);
  solver.settings().max_iterations = 0;
  solver.settings().verification_rounds = -1;
  EXPECT_EQ(solve(solver, k.qp).result.status, QpStatus::InvalidInput);
  solver.settings().verification_rounds = 8;
  EXPECT_EQ(solve(solver, k.qp).result.status, QpStatus::Optimal);
}

// Float: the iteration reads constraint values from the Gram matrix (z = z0 + H^{-1} N_W u,
// cancelling large terms); without the final verification against the data, float solves at
// cond(H) 1e3 returned Optimal with rows violated by up to 0.4. Every Optimal float solve must
// satisfy the KKT conditions of its own (float-rounded) data to 1e-4 (about 1e3 float
// epsilons, the cond(H) of these problems), and nearly all must be Optimal.
TEST(FloatVerification, OptimalFloatSolvesSatisfyKktOfTheirData) {
  using FloatSolver = ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic, float>;
  int optimal = 0;
  int solves = 0;
  double worst = 0.0;
  for (double condition : {1e2, 1e3}) {
    for (int seed = 0; seed < 120; ++seed) {
      std::mt19937 rng(static_cast<unsigned>(77 * seed + static_cast<int>(condition)));
      const int n = 20 + seed % 31;
      const int m = 10 + (seed * 7) % 41;
      RandomQpOptions o;
      o.condition = condition;
      o.active_rows = std::min(m, n / 3);
      o.active_bounds = n / 3;
      const KnownQp k = random_known_qp(rng, n, m, o);
      // The float problem, and the same numbers in double for the checker.
      QpData d = k.qp;
      d.H = d.H.cast<float>().cast<double>();
      d.H = 0.5 * (d.H + d.H.transpose());
      d.f = d.f.cast<float>().cast<double>();
      d.A = d.A.cast<float>().cast<double>();
      for (VectorX* v : {&d.lb, &d.ub, &d.lbA, &d.ubA}) *v = v->cast<float>().cast<double>();
      FloatSolver solver(n, m);
      ASSERT_EQ(solver.set_hessian(d.H.cast<float>()), QpStatus::Optimal);
      ASSERT_EQ(solver.set_constraints(d.A.cast<float>()), QpStatus::Optimal);
      const auto r = solver.solve(d.f.cast<float>(), d.lb.cast<float>(), d.ub.cast<float>(),
                                  d.lbA.cast<float>(), d.ubA.cast<float>());
      ++solves;
      if (r.status != QpStatus::Optimal) continue;
      ++optimal;
      const double residual =
          kkt_residuals(d, solver.solution().cast<double>(), solver.bound_multipliers().cast<double>(),
                        solver.constraint_multipliers().cast<double>())
              .max();
      EXPECT_LE(residual, 1e-4) << "cond " << condition << " seed " << seed;
      worst = std::max(worst, residual);
    }
  }
  EXPECT_GE(optimal, solves * 9 / 10);
  RecordProperty("worst_float_kkt", std::to_string(worst));
}

// The cap reached while the verification is re-entering violated constraints is IterationLimit
// (a dual feasible, resumable iterate that says it is not primal feasible), as anywhere else the
// cap is reached; it was NumericalFailure (measured before the fix: seed 11 below, caps 144-146,
// where the verification re-enters a row violated by 0.11). The float problems of
// FloatVerification.OptimalFloatSolvesSatisfyKktOfTheirData at cond(H) 1e3, solved cold with
// every cap from 1 to 200 (or the uncapped solve's changes).
TEST(FloatVerification, CapReachedDuringVerificationIsIterationLimit) {
  using FloatSolver = ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic, float>;
  int capped = 0;
  for (int seed = 8; seed < 16; ++seed) {
    std::mt19937 rng(static_cast<unsigned>(77 * seed + 1000));
    const int n = 20 + seed % 31;
    const int m = 10 + (seed * 7) % 41;
    RandomQpOptions o;
    o.condition = 1e3;
    o.active_rows = std::min(m, n / 3);
    o.active_bounds = n / 3;
    const KnownQp k = random_known_qp(rng, n, m, o);
    FloatSolver solver(n, m);
    ASSERT_EQ(solver.set_hessian(k.qp.H.cast<float>()), QpStatus::Optimal);
    ASSERT_EQ(solver.set_constraints(k.qp.A.cast<float>()), QpStatus::Optimal);
    const auto solve_float = [&] {
      return solver.solve(k.qp.f.cast<float>(), k.qp.lb.cast<float>(), k.qp.ub.cast<float>(),
                          k.qp.lbA.cast<float>(), k.qp.ubA.cast<float>());
    };
    const int changes = std::min(solve_float().iterations, 200);
    for (int cap = 1; cap <= changes; ++cap) {
      solver.reset_working_set();
      solver.settings().max_iterations = cap;
      const auto r = solve_float();
      ASSERT_NE(r.status, QpStatus::NumericalFailure) << "seed " << seed << " cap " << cap;
      if (r.status != QpStatus::IterationLimit) {
        EXPECT_EQ(r.status, QpStatus::Optimal) << "seed " << seed << " cap " << cap;
        continue;
      }
      ++capped;
      EXPECT_FALSE(r.primal_feasible) << "seed " << seed << " cap " << cap;
      EXPECT_GT(r.max_violation, 0.0f) << "seed " << seed << " cap " << cap;
      EXPECT_GE(r.iterations, cap) << "seed " << seed << " cap " << cap;
    }
    solver.settings().max_iterations = 0;
  }
  EXPECT_GT(capped, 0);
}

// One verification round enters every item it found violated, not only the most violated:
// items violated between the verification tolerance (1e-6 for float) and the feasibility one
// (1e-5), too little for the iteration's scan, used to cost a round each (refinement, z and A z,
// the scan); the worst MPC step of the Cortex-M closed loop re-entered five times, one row
// each (docs/qp.md "Verification"). H = I, so z0 = -f and the solution is closed form:
// z_i = min(z0_i, 1) for the items violated beyond the verification tolerance, z0 for those
// within it (tolerated: never entered, as before).
TEST(FloatVerification, OneRoundEntersEveryItemItFoundViolated) {
  using FloatSolver = ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic, float>;
  constexpr int n = 16;
  constexpr int m = 4;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  // Variables 0..7: bounds z_i <= 1; 8..11: rows e_i' z <= 1; 12..15: bounds, violated by less
  // than the verification limit 1e-6 (1 + |u|) = 2e-6. The feasibility limit is 2e-5.
  Eigen::VectorXf z0(n);
  for (int i = 0; i < 12; ++i) z0(i) = 1.0f + 3e-6f + 1e-6f * static_cast<float>(i);
  for (int i = 12; i < n; ++i) z0(i) = 1.0f + 0.5e-6f;
  Eigen::MatrixXf A = Eigen::MatrixXf::Zero(m, n);
  for (int j = 0; j < m; ++j) A(j, 8 + j) = 1.0f;
  Eigen::VectorXf lb = Eigen::VectorXf::Constant(n, -10.0f);
  Eigen::VectorXf ub = Eigen::VectorXf::Constant(n, 1.0f);
  ub.segment(8, 4).setConstant(kInf);
  const Eigen::VectorXf lbA = Eigen::VectorXf::Constant(m, -kInf);
  const Eigen::VectorXf ubA = Eigen::VectorXf::Constant(m, 1.0f);

  FloatSolver solver(n, m);
  ASSERT_EQ(solver.set_hessian(Eigen::MatrixXf::Identity(n, n)), QpStatus::Optimal);
  ASSERT_EQ(solver.set_constraints(A), QpStatus::Optimal);
  solver.settings().verification_rounds = 1;
  const auto r = solver.solve(-z0, lb, ub, lbA, ubA);
  ASSERT_EQ(r.status, QpStatus::Optimal);
  EXPECT_EQ(r.active_bounds, 8);
  EXPECT_EQ(r.active_constraints, 4);
  const Eigen::VectorXf& z = solver.solution();
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(z(i), 1.0f, 2.5e-7f) << i;  // two float ulps of 1
  for (int i = 12; i < n; ++i) EXPECT_EQ(z(i), z0(i)) << i;
  EXPECT_LE(r.max_violation, 2e-6f);
  // The multipliers of the closed form: H z + f + y = 0 gives y_i = z0_i - 1 > 0 (upper side).
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(solver.bound_multipliers()(i), z0(i) - 1.0f, 2.5e-7f) << i;
  for (int j = 0; j < m; ++j) {
    EXPECT_NEAR(solver.constraint_multipliers()(j), z0(8 + j) - 1.0f, 2.5e-7f) << j;
  }
}

}  // namespace
}  // namespace rlmpc::test
