// ActiveSetSolver on small problems with closed-form solutions, status reporting (invalid
// input, not positive definite, infeasible, iteration limit) and the API's bookkeeping.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <algorithm>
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

using test::kKktTolerance;

TEST(ActiveSetSolver, UnconstrainedMinimumTakesNoIteration) {
  std::mt19937 rng(1);
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(6, 3);
  QpData qp;
  qp.H = test::random_spd(rng, 6, 1e3);
  qp.f = VectorX::Random(6);
  qp.A = MatrixX::Random(3, 6);
  qp.lb = VectorX::Constant(6, -1e6);
  qp.ub = VectorX::Constant(6, kInf);
  qp.lbA = VectorX::Constant(3, -kInf);
  qp.ubA = VectorX::Constant(3, 1e6);
  test::load(solver, qp);
  const test::Solved s = test::solve(solver, qp);
  EXPECT_EQ(s.result.status, QpStatus::Optimal);
  EXPECT_EQ(s.result.iterations, 0);
  EXPECT_EQ(s.result.active_bounds + s.result.active_constraints, 0);
  EXPECT_TRUE(s.result.primal_feasible);
  // Closed form z = -H^{-1} f, computed independently by an LU solve.
  const VectorX expected = qp.H.partialPivLu().solve(-qp.f);
  EXPECT_LE((s.z - expected).lpNorm<Eigen::Infinity>(), 1e-12 * (1 + expected.norm()) * 1e3);
  EXPECT_NEAR(s.result.objective, test::objective(qp, s.z), 1e-12 * test::objective_scale(qp, s.z));
  EXPECT_TRUE(s.yb.isZero(0.0));
  EXPECT_TRUE(s.yc.isZero(0.0));
}

TEST(ActiveSetSolver, EqualityConstrainedLeastDistanceMatchesClosedForm) {
  // min 1/2 |z|^2 + f'z s.t. a'z = b  =>  z = -f + a (b + a'f) / |a|^2.
  std::mt19937 rng(3);
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(5, 1);
  for (int trial = 0; trial < 50; ++trial) {
    QpData qp;
    qp.H = MatrixX::Identity(5, 5);
    qp.f = VectorX::Random(5);
    qp.A = MatrixX::Random(1, 5);
    qp.lb = VectorX::Constant(5, -kInf);
    qp.ub = VectorX::Constant(5, kInf);
    const double b = VectorX::Random(1)(0);
    qp.lbA = qp.ubA = VectorX::Constant(1, b);
    test::load(solver, qp);
    const test::Solved s = test::solve(solver, qp);
    ASSERT_EQ(s.result.status, QpStatus::Optimal);
    const VectorX a = qp.A.row(0).transpose();
    const VectorX expected = -qp.f + a * (b + a.dot(qp.f)) / a.squaredNorm();
    EXPECT_LE((s.z - expected).lpNorm<Eigen::Infinity>(), 1e-13);
    EXPECT_EQ(solver.constraint_states()[0], ConstraintState::AtLower);
    EXPECT_LE(test::kkt_residuals(qp, s.z, s.yb, s.yc).max(), kKktTolerance);
  }
}

TEST(ActiveSetSolver, Hs21MatchesKnownOptimum) {
  // Hock-Schittkowski 21: min 0.01 z1^2 + z2^2 - 100, 10 z1 - z2 >= 10, 2 <= z1 <= 50,
  // -50 <= z2 <= 50. Optimum z = (2, 0), objective -99.96 (here without the constant -100).
  ActiveSetSolver<2, 1> solver;
  QpData qp;
  qp.H = (MatrixX(2, 2) << 0.02, 0, 0, 2).finished();
  qp.f = VectorX::Zero(2);
  qp.A = (MatrixX(1, 2) << 10, -1).finished();
  qp.lb = (VectorX(2) << 2, -50).finished();
  qp.ub = (VectorX(2) << 50, 50).finished();
  qp.lbA = VectorX::Constant(1, 10);
  qp.ubA = VectorX::Constant(1, kInf);
  test::load(solver, qp);
  const test::Solved s = test::solve(solver, qp);
  ASSERT_EQ(s.result.status, QpStatus::Optimal);
  EXPECT_NEAR(s.z(0), 2.0, 1e-14);
  EXPECT_NEAR(s.z(1), 0.0, 1e-14);
  EXPECT_NEAR(s.result.objective, 0.04, 1e-14);
  EXPECT_LE(test::kkt_residuals(qp, s.z, s.yb, s.yc).max(), kKktTolerance);
}

TEST(ActiveSetSolver, DetectsInfeasibleProblems) {
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(2, 2);
  ASSERT_EQ(solver.set_hessian(Eigen::Matrix2d::Identity()), QpStatus::Optimal);
  // Dynamic like the solver: a fixed 2 x 2 here made g++ 12 (-O3, AVX-512, inlined into the
  // unity build of qp_tests) report a false -Warray-bounds on a 512-bit load it never executes.
  MatrixX A(2, 2);
  A << 1, 1, 1, 1;
  ASSERT_EQ(solver.set_constraints(A), QpStatus::Optimal);
  const Eigen::Vector2d f(0.3, -0.2);
  const Eigen::Vector2d free_lb = Eigen::Vector2d::Constant(-kInf);
  const Eigen::Vector2d free_ub = Eigen::Vector2d::Constant(kInf);
  // Parallel rows: z1 + z2 >= 2 and z1 + z2 <= 1.
  auto r = solver.solve(f, free_lb, free_ub, Eigen::Vector2d(2, -kInf), Eigen::Vector2d(kInf, 1));
  EXPECT_EQ(r.status, QpStatus::Infeasible);
  EXPECT_FALSE(r.primal_feasible);
  EXPECT_GT(r.max_violation, 0.0);
  // Box [0, 1]^2 against z1 + z2 >= 3.
  r = solver.solve(f, Eigen::Vector2d::Zero(), Eigen::Vector2d::Ones(), Eigen::Vector2d(3, -kInf),
                   Eigen::Vector2d(kInf, kInf));
  EXPECT_EQ(r.status, QpStatus::Infeasible);
  // Two inconsistent equalities on the same row.
  r = solver.solve(f, free_lb, free_ub, Eigen::Vector2d(1, 2), Eigen::Vector2d(1, 2));
  EXPECT_EQ(r.status, QpStatus::Infeasible);
  // A feasible problem afterwards is solved normally (the failed solves leave a usable state).
  r = solver.solve(f, free_lb, free_ub, Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1));
  EXPECT_EQ(r.status, QpStatus::Optimal);
  EXPECT_NEAR(solver.solution().sum(), 1.0, 1e-14);
}

TEST(ActiveSetSolver, DetectsInfeasibilityOnRandomProblems) {
  // Feasible random box and rows, plus one row c'z >= d with d above the maximum of c'z over
  // the box (computed independently: sum of max(c_i lb_i, c_i ub_i)).
  std::mt19937 rng(4);
  std::normal_distribution<double> normal;
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(10, 6);
  for (int trial = 0; trial < 100; ++trial) {
    test::RandomQpOptions options;
    options.active_bounds = 3;
    options.active_rows = 2;
    test::KnownQp k = test::random_known_qp(rng, 10, 6, options);
    QpData& qp = k.qp;
    qp.lb = qp.lb.cwiseMax(-3.0);
    qp.ub = qp.ub.cwiseMin(3.0);
    double max_value = 0;
    for (int i = 0; i < 10; ++i) max_value += std::max(qp.A(5, i) * qp.lb(i), qp.A(5, i) * qp.ub(i));
    qp.lbA(5) = max_value + 0.01 + std::abs(normal(rng));
    qp.ubA(5) = kInf;
    test::load(solver, qp);
    const test::Solved s = test::solve(solver, qp);
    EXPECT_EQ(s.result.status, QpStatus::Infeasible) << "trial " << trial;
  }
}

TEST(ActiveSetSolver, RejectsInvalidInput) {
  ActiveSetSolver<2, 1> solver;
  const Eigen::Vector2d f(1, 1), lb(-1, -1), ub(1, 1);
  const Eigen::Matrix<double, 1, 1> lo(-1), up(1);
  // Solve before set-up.
  EXPECT_EQ(solver.solve(f, lb, ub, lo, up).status, QpStatus::InvalidInput);
  ASSERT_EQ(solver.set_hessian(Eigen::Matrix2d::Identity()), QpStatus::Optimal);
  EXPECT_EQ(solver.solve(f, lb, ub, lo, up).status, QpStatus::InvalidInput);  // no A yet
  ASSERT_EQ(solver.set_constraints(Eigen::Matrix<double, 1, 2>(1, 1)), QpStatus::Optimal);
  ASSERT_EQ(solver.solve(f, lb, ub, lo, up).status, QpStatus::Optimal);
  const Eigen::Vector2d solved = solver.solution();
  const double nan = std::nan("");
  EXPECT_EQ(solver.solve(Eigen::Vector2d(nan, 0), lb, ub, lo, up).status, QpStatus::InvalidInput);
  EXPECT_EQ(solver.solve(Eigen::Vector2d(kInf, 0), lb, ub, lo, up).status, QpStatus::InvalidInput);
  EXPECT_EQ(solver.solve(f, Eigen::Vector2d(2, -1), ub, lo, up).status, QpStatus::InvalidInput);
  EXPECT_EQ(solver.solve(f, Eigen::Vector2d(nan, -1), ub, lo, up).status, QpStatus::InvalidInput);
  EXPECT_EQ(solver.solve(f, Eigen::Vector2d(kInf, -1), Eigen::Vector2d(kInf, 1), lo, up).status,
            QpStatus::InvalidInput);
  EXPECT_EQ(solver.solve(f, lb, ub, Eigen::Matrix<double, 1, 1>(2), up).status, QpStatus::InvalidInput);
  EXPECT_EQ(solver.solve(f, lb, ub, lo, Eigen::Matrix<double, 1, 1>(-kInf)).status, QpStatus::InvalidInput);
  EXPECT_EQ(solver.solve(f, lb, ub, lo, Eigen::Matrix<double, 1, 1>(nan)).status, QpStatus::InvalidInput);
  EXPECT_EQ(solver.solution(), solved);  // untouched by rejected calls
  EXPECT_EQ(solver.set_constraints(Eigen::Matrix<double, 1, 2>(nan, 1)), QpStatus::InvalidInput);
  EXPECT_EQ(solver.solve(f, lb, ub, lo, up).status, QpStatus::InvalidInput);
  Eigen::Matrix2d bad = Eigen::Matrix2d::Identity();
  bad(0, 1) = nan;
  EXPECT_EQ(solver.set_hessian(bad), QpStatus::InvalidInput);
  // Wrong run-time sizes.
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> dynamic(3, 2);
  EXPECT_EQ(dynamic.set_hessian(MatrixX::Identity(2, 2)), QpStatus::InvalidInput);
  ASSERT_EQ(dynamic.set_hessian(MatrixX::Identity(3, 3)), QpStatus::Optimal);
  ASSERT_EQ(dynamic.set_constraints(MatrixX::Ones(2, 3)), QpStatus::Optimal);
  EXPECT_EQ(dynamic.solve(VectorX::Zero(2), VectorX::Zero(3), VectorX::Ones(3), VectorX::Zero(2),
                          VectorX::Ones(2)).status,
            QpStatus::InvalidInput);
  EXPECT_THROW((ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic>(0, 1)), std::invalid_argument);
  EXPECT_THROW((ActiveSetSolver<3, Eigen::Dynamic>(4, 1)), std::invalid_argument);
}

TEST(ActiveSetSolver, DetectsHessiansThatAreNotPositiveDefinite) {
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(3, 0);
  MatrixX indefinite = Eigen::Vector3d(1, -0.5, 2).asDiagonal();
  EXPECT_EQ(solver.set_hessian(indefinite), QpStatus::NotPositiveDefinite);
  const VectorX f = VectorX::Ones(3);
  const Eigen::Matrix<double, 0, 1> none;
  EXPECT_EQ(solver.solve(f, -f, f, none, none).status, QpStatus::NotPositiveDefinite);
  MatrixX singular(3, 3);
  singular << 1, 1, 0, 1, 1, 0, 0, 0, 1;
  EXPECT_EQ(solver.set_hessian(singular), QpStatus::NotPositiveDefinite);
  EXPECT_EQ(solver.set_hessian(MatrixX::Zero(3, 3)), QpStatus::NotPositiveDefinite);
  MatrixX asymmetric = MatrixX::Identity(3, 3);
  asymmetric(0, 2) = 0.1;
  EXPECT_EQ(solver.set_hessian(asymmetric), QpStatus::NotPositiveDefinite);
  // Positive definite but poorly conditioned (1e8) is accepted.
  EXPECT_EQ(solver.set_hessian(MatrixX(Eigen::Vector3d(1, 1e-4, 1e-8).asDiagonal())), QpStatus::Optimal);
  EXPECT_EQ(solver.solve(f, -f, f, none, none).status, QpStatus::Optimal);
}

TEST(ActiveSetSolver, IterationLimitReturnsTheCurrentIterate) {
  std::mt19937 rng(5);
  test::RandomQpOptions options;
  options.active_bounds = 4;
  options.active_rows = 4;
  const test::KnownQp k = test::random_known_qp(rng, 12, 8, options);
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(12, 8);
  test::load(solver, k.qp);
  const test::Solved full = test::solve(solver, k.qp);
  ASSERT_EQ(full.result.status, QpStatus::Optimal);
  ASSERT_GE(full.result.iterations, 4);
  solver.settings().max_iterations = 2;
  solver.reset_working_set();
  const test::Solved limited = test::solve(solver, k.qp);
  EXPECT_EQ(limited.result.status, QpStatus::IterationLimit);
  EXPECT_GE(limited.result.iterations, 2);
  EXPECT_FALSE(limited.result.primal_feasible);
  EXPECT_GT(limited.result.max_violation, 0.0);
  // The iterate is dual feasible: stationarity and the multipliers' signs hold.
  const test::KktResiduals r = test::kkt_residuals(k.qp, limited.z, limited.yb, limited.yc);
  EXPECT_LE(r.stationarity, kKktTolerance);
  EXPECT_LE(r.dual, kKktTolerance);
  EXPECT_LE(r.complementarity, kKktTolerance);
  EXPECT_GT(r.primal, 0.0);
  // Continuing from the working set it left reaches the optimum.
  solver.settings().max_iterations = 200;
  const test::Solved resumed = test::solve(solver, k.qp);
  EXPECT_EQ(resumed.result.status, QpStatus::Optimal);
  EXPECT_LE((resumed.z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-9);
}

TEST(ActiveSetSolver, StaticAndDynamicSizesAgree) {
  std::mt19937 rng(6);
  test::RandomQpOptions options;
  options.active_bounds = 3;
  options.active_rows = 5;
  const test::KnownQp k = test::random_known_qp(rng, 9, 7, options);
  ActiveSetSolver<9, 7> fixed;
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> dynamic(9, 7);
  ActiveSetSolver<9, Eigen::Dynamic> mixed(9, 7);
  test::load(fixed, k.qp);
  test::load(dynamic, k.qp);
  test::load(mixed, k.qp);
  const test::Solved a = test::solve(fixed, k.qp);
  const test::Solved b = test::solve(dynamic, k.qp);
  const test::Solved c = test::solve(mixed, k.qp);
  ASSERT_EQ(a.result.status, QpStatus::Optimal);
  EXPECT_EQ(a.result.iterations, b.result.iterations);
  EXPECT_EQ(a.result.iterations, c.result.iterations);
  EXPECT_LE((a.z - b.z).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_LE((a.z - c.z).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_LE((a.z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-10);
  EXPECT_TRUE(std::equal(fixed.bound_states().begin(), fixed.bound_states().end(),
                         dynamic.bound_states().begin()));
  EXPECT_TRUE(std::equal(fixed.constraint_states().begin(), fixed.constraint_states().end(),
                         dynamic.constraint_states().begin()));
}

TEST(ActiveSetSolver, FloatScalarSolvesToSinglePrecision) {
  std::mt19937 rng(7);
  test::RandomQpOptions options;
  options.condition = 10;
  options.active_bounds = 2;
  options.active_rows = 2;
  for (int trial = 0; trial < 20; ++trial) {
    const test::KnownQp k = test::random_known_qp(rng, 6, 4, options);
    ActiveSetSolver<6, 4, float> solver;
    ASSERT_EQ(solver.set_hessian(k.qp.H.cast<float>()), QpStatus::Optimal);
    ASSERT_EQ(solver.set_constraints(k.qp.A.cast<float>()), QpStatus::Optimal);
    const auto r = solver.solve(k.qp.f.cast<float>(), k.qp.lb.cast<float>(), k.qp.ub.cast<float>(),
                                k.qp.lbA.cast<float>(), k.qp.ubA.cast<float>());
    ASSERT_EQ(r.status, QpStatus::Optimal);
    const VectorX z = solver.solution().cast<double>();
    const test::KktResiduals kkt = test::kkt_residuals(
        k.qp, z, solver.bound_multipliers().cast<double>(), solver.constraint_multipliers().cast<double>());
    EXPECT_LE(kkt.max(), 1e-4) << "trial " << trial;
    EXPECT_LE((z - k.z_star).lpNorm<Eigen::Infinity>(), 1e-3);
  }
}

TEST(ActiveSetSolver, WorkingSetApiChecksSizes) {
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(3, 2);
  const std::vector<ConstraintState> three(3, ConstraintState::AtLower);
  const std::vector<ConstraintState> two(2, ConstraintState::AtUpper);
  EXPECT_FALSE(solver.set_working_set(two, two));
  EXPECT_EQ(solver.bound_states()[0], ConstraintState::Inactive);
  EXPECT_TRUE(solver.set_working_set(three, two));
  EXPECT_EQ(solver.bound_states()[2], ConstraintState::AtLower);
  EXPECT_EQ(solver.constraint_states()[1], ConstraintState::AtUpper);
  solver.reset_working_set();
  EXPECT_EQ(solver.bound_states()[2], ConstraintState::Inactive);
  EXPECT_EQ(solver.constraint_states()[1], ConstraintState::Inactive);
  EXPECT_STREQ(to_string(QpStatus::Infeasible), "infeasible");
  EXPECT_STREQ(to_string(ConstraintState::AtUpper), "at upper");
}

}  // namespace
}  // namespace rlmpc
