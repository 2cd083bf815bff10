// Hostile data for the QP solver (docs/reliability.md): finite data whose solve overflows must
// be QpStatus::NumericalFailure, never Optimal; run-time sizes that disagree are refused.
#include <gtest/gtest.h>

#include <array>
#include <limits>

#include "rlmpc/qp/active_set_solver.hpp"

namespace rlmpc {
namespace {

constexpr double kHostileInf = std::numeric_limits<double>::infinity();

// H = 1e-3 I, f = +-1e308: every entry is finite, the unconstrained minimum -H^{-1} f is not.
template <typename Solver>
void expect_overflow_is_numerical_failure(Solver& solver) {
  typename Solver::Hessian h = Solver::Hessian::Identity(2, 2) * 1e-3;
  ASSERT_EQ(solver.set_hessian(h), QpStatus::Optimal);
  typename Solver::ConstraintMatrix a = Solver::ConstraintMatrix::Ones(1, 2);
  ASSERT_EQ(solver.set_constraints(a), QpStatus::Optimal);
  typename Solver::Vector f(2);
  f << 1e308, -1e308;
  typename Solver::Vector lb = Solver::Vector::Constant(2, -1.0);
  typename Solver::Vector ub = Solver::Vector::Constant(2, 1.0);
  typename Solver::RowVector lba = Solver::RowVector::Constant(1, -kHostileInf);
  typename Solver::RowVector uba = Solver::RowVector::Constant(1, 1.0);
  ASSERT_TRUE(f.allFinite());
  const QpResult<double> r = solver.solve(f, lb, ub, lba, uba);
  EXPECT_EQ(r.status, QpStatus::NumericalFailure);
  EXPECT_STREQ(to_string(r.status), "numerical failure");
}

TEST(HostileQp, OverflowingUnconstrainedMinimumIsNumericalFailure) {
  ActiveSetSolver<2, 1> fixed;
  expect_overflow_is_numerical_failure(fixed);
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> dynamic(2, 1);
  expect_overflow_is_numerical_failure(dynamic);
}

// H = I, f = 1e200: z = -f is finite, but 1/2 z'Hz + f'z is inf - inf = NaN.
TEST(HostileQp, NonFiniteObjectiveIsNumericalFailureNotOptimal) {
  ActiveSetSolver<2, 0> solver;
  ASSERT_EQ(solver.set_hessian(Eigen::Matrix2d::Identity()), QpStatus::Optimal);
  const Eigen::Vector2d f = Eigen::Vector2d::Constant(1e200);
  const Eigen::Vector2d lb = Eigen::Vector2d::Constant(-kHostileInf);
  const Eigen::Vector2d ub = Eigen::Vector2d::Constant(kHostileInf);
  const Eigen::Matrix<double, 0, 1> none;
  const QpResult<double> r = solver.solve(f, lb, ub, none, none);
  EXPECT_NE(r.status, QpStatus::Optimal);
  EXPECT_EQ(r.status, QpStatus::NumericalFailure);
}

TEST(HostileQp, RunTimeSizesThatDisagreeAreRefused) {
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(3, 1);
  EXPECT_EQ(solver.set_hessian(Eigen::MatrixXd::Identity(2, 2)), QpStatus::InvalidInput);
  ASSERT_EQ(solver.set_hessian(Eigen::MatrixXd::Identity(3, 3)), QpStatus::Optimal);
  EXPECT_EQ(solver.set_constraints(Eigen::MatrixXd::Ones(2, 3)), QpStatus::InvalidInput);
  ASSERT_EQ(solver.set_constraints(Eigen::MatrixXd::Ones(1, 3)), QpStatus::Optimal);
  const Eigen::VectorXd f2 = Eigen::VectorXd::Zero(2);
  const Eigen::VectorXd b3 = Eigen::VectorXd::Ones(3);
  const Eigen::VectorXd r1 = Eigen::VectorXd::Ones(1);
  const Eigen::VectorXd r2 = Eigen::VectorXd::Ones(2);
  EXPECT_EQ(solver.solve(f2, -b3, b3, -r1, r1).status, QpStatus::InvalidInput);
  EXPECT_EQ(solver.solve(Eigen::VectorXd::Zero(3), -b3, b3, -r2, r2).status, QpStatus::InvalidInput);
  const std::array<ConstraintState, 2> two{};
  const std::array<ConstraintState, 1> one{};
  EXPECT_FALSE(solver.set_working_set(two, one));
  EXPECT_THROW((ActiveSetSolver<3, 1>(4, 1)), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
