// ActiveSetSolver with no general rows (NC = 0, static and Dynamic): bounds-only problems
// against their closed form and the KKT checker, and the condensed MPC without state
// constraints (NS = 0, so its QP has only the input bounds) against its unconstrained solution.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>

#include "qp_solve_helpers.hpp"
#include "qp_test_support.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/qp/active_set_solver.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

using test::kInf;
using test::MatrixX;
using test::QpData;
using test::VectorX;

using test::kKktTolerance;

QpData bounds_only(MatrixX H, VectorX f, VectorX lb, VectorX ub) {
  QpData qp;
  qp.H = std::move(H);
  qp.f = std::move(f);
  qp.A.resize(0, qp.H.rows());
  qp.lb = std::move(lb);
  qp.ub = std::move(ub);
  qp.lbA.resize(0);
  qp.ubA.resize(0);
  return qp;
}

// Diagonal H separates the problem: z_i = clamp(-f_i / h_i, lb_i, ub_i), y_i = -(h_i z_i + f_i).
template <int NV, int NC>
void expect_clamped_solutions(ActiveSetSolver<NV, NC>& solver, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2, 2);
  std::uniform_real_distribution<double> pos(0.1, 10);
  std::bernoulli_distribution infinite(0.2);
  for (int trial = 0; trial < 100; ++trial) {
    VectorX h(n), f(n), lb(n), ub(n);
    for (int i = 0; i < n; ++i) {
      h(i) = pos(rng);
      f(i) = 5 * u(rng);
      lb(i) = infinite(rng) ? -kInf : u(rng) - 1;
      ub(i) = infinite(rng) ? kInf : std::max(lb(i), u(rng) - 1) + pos(rng) / 5;
    }
    const QpData qp = bounds_only(h.asDiagonal(), f, lb, ub);
    test::load(solver, qp);
    const test::Solved s = test::solve(solver, qp);
    ASSERT_EQ(s.result.status, QpStatus::Optimal);
    EXPECT_EQ(s.result.active_constraints, 0);
    EXPECT_EQ(s.yc.size(), 0);
    for (int i = 0; i < n; ++i) {
      const double expected = std::clamp(-f(i) / h(i), lb(i), ub(i));
      EXPECT_NEAR(s.z(i), expected, 1e-13 * (1 + std::abs(expected)));
      EXPECT_NEAR(s.yb(i), -(h(i) * expected + f(i)), 1e-12 * (1 + std::abs(f(i))));
      // The working set reports the clamped side.
      const ConstraintState state = solver.bound_states()[static_cast<std::size_t>(i)];
      if (expected == lb(i)) {
        EXPECT_EQ(state, ConstraintState::AtLower);
      } else if (expected == ub(i)) {
        EXPECT_EQ(state, ConstraintState::AtUpper);
      } else {
        EXPECT_EQ(state, ConstraintState::Inactive);
      }
    }
    EXPECT_LE(test::kkt_residuals(qp, s.z, s.yb, s.yc).max(), kKktTolerance);
  }
}

// 12 x 0 as in RandomDenseProblemsSatisfyKkt: one static bounds-only instantiation for both.
TEST(BoundsOnly, StaticDiagonalProblemsMatchClamping) {
  ActiveSetSolver<12, 0> solver;
  expect_clamped_solutions(solver, 12, 21);
}

TEST(BoundsOnly, DynamicDiagonalProblemsMatchClamping) {
  ActiveSetSolver<Eigen::Dynamic, 0> fixed_rows(8, 0);
  expect_clamped_solutions(fixed_rows, 8, 22);
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> dynamic(8, 0);
  expect_clamped_solutions(dynamic, 8, 23);
}

// Random dense H and random box bounds: Optimal, KKT to 1e-8, the static, Dynamic-rows and fully
// Dynamic solvers agree, and a warm re-solve from the final working set takes no change.
TEST(BoundsOnly, RandomDenseProblemsSatisfyKkt) {
  constexpr int kN = 12;
  std::mt19937 rng(24);
  ActiveSetSolver<kN, 0> fixed;
  ActiveSetSolver<Eigen::Dynamic, 0> dynamic_n(kN, 0);
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> dynamic(kN, 0);
  int with_active = 0;
  for (int trial = 0; trial < 200; ++trial) {
    test::RandomQpOptions o;
    o.condition = std::pow(10.0, std::uniform_real_distribution<double>(0, 5)(rng));
    o.active_bounds = std::uniform_int_distribution<int>(0, kN)(rng);
    o.weakly_active = std::uniform_int_distribution<int>(0, 2)(rng);
    o.equalities = std::uniform_int_distribution<int>(0, 2)(rng);
    const test::KnownQp k = test::random_known_qp(rng, kN, 0, o);
    test::load(fixed, k.qp);
    test::load(dynamic_n, k.qp);
    test::load(dynamic, k.qp);
    const test::Solved a = test::solve(fixed, k.qp);
    const test::Solved b = test::solve(dynamic_n, k.qp);
    const test::Solved c = test::solve(dynamic, k.qp);
    ASSERT_EQ(a.result.status, QpStatus::Optimal) << "trial " << trial;
    ASSERT_EQ(b.result.status, QpStatus::Optimal) << "trial " << trial;
    ASSERT_EQ(c.result.status, QpStatus::Optimal) << "trial " << trial;
    EXPECT_LE(test::kkt_residuals(k.qp, a.z, a.yb, a.yc).max(), kKktTolerance) << "trial " << trial;
    EXPECT_LE(test::kkt_residuals(k.qp, b.z, b.yb, b.yc).max(), kKktTolerance) << "trial " << trial;
    EXPECT_LE(test::kkt_residuals(k.qp, c.z, c.yb, c.yc).max(), kKktTolerance) << "trial " << trial;
    const double scale = 1e-9 * o.condition * (1 + k.z_star.norm());
    EXPECT_LE((a.z - k.z_star).norm(), scale) << "trial " << trial;
    EXPECT_LE((b.z - a.z).norm(), scale) << "trial " << trial;
    EXPECT_LE((c.z - a.z).norm(), scale) << "trial " << trial;
    if (a.result.active_bounds > 0) ++with_active;
    const test::Solved again = test::solve(fixed, k.qp);
    // No change, but for dropping a weakly active member (o.weakly_active: multiplier 0 in
    // exact arithmetic): the re-solve forms its multipliers from scratch in another order, and
    // a rounding-level negative one (e.g. -4e-18 next to O(1) ones) is dropped, which costs one
    // change and leaves z as it was (checked below). Which trials have that depends on the
    // rounding of H^{-1} (the Gram matrix's set-up), not on the warm start.
    int zero_to_rounding = 0;
    const double y_scale = 1e-12 * (1.0 + a.yb.cwiseAbs().maxCoeff());
    for (int i = 0; i < kN; ++i) {
      if (a.yb(i) != 0.0 && std::abs(a.yb(i)) <= y_scale) ++zero_to_rounding;
    }
    EXPECT_LE(again.result.iterations, zero_to_rounding) << "trial " << trial;
    EXPECT_LE((again.z - a.z).norm(), scale) << "trial " << trial;
  }
  EXPECT_GT(with_active, 150);
}

// The condensed MPC without state constraints: NS = 0 gives no slack and no general rows, so
// its solver is ActiveSetSolver<50, 0>. The paper's settings minus the state bounds.
using InputBoundedMpc = Mpc<4, 1, 50, double, 0>;
static_assert(InputBoundedMpc::kRows == 0);
static_assert(InputBoundedMpc::kVariables == 50);

MpcSettings<4, 1, double, 0> input_bounded_settings() {
  const MpcSettings<4, 1, double, 1> paper = qube_paper_mpc_settings<double>();
  MpcSettings<4, 1, double, 0> s;
  s.state_weight = paper.state_weight;
  s.input_weight = paper.input_weight;
  s.terminal_weight = paper.terminal_weight;
  s.alignment = paper.alignment;
  s.input_lower = paper.input_lower;
  s.input_upper = paper.input_upper;
  s.max_iterations = paper.max_iterations;
  s.warm_start = paper.warm_start;
  return s;
}

DiscreteLtiModel<4, 1, double> qube_model() {
  return discretize_zoh(QubeServo2<double>{}.linearized(), kQubePaperSampleTime);
}

TEST(BoundsOnly, InputBoundedMpcFirstMoveEqualsTheUnconstrainedSolution) {
  const auto settings = input_bounded_settings();
  auto mpc = std::make_unique<InputBoundedMpc>(qube_model(), settings);
  const SineReference<double> reference{0.5, 1.0};
  InputBoundedMpc::ReferenceWindow window;
  const InputBoundedMpc::State x(0.1, -0.05, 0.2, 0.0);
  fill_horizon_window(reference, 0.3, kQubePaperSampleTime, window);
  const InputBoundedMpc::Step step = mpc->step(x, window);
  ASSERT_EQ(step.status, MpcStatus::Optimal);

  auto problem = std::make_unique<InputBoundedMpc::Problem>(mpc->problem());
  InputBoundedMpc::Vector f;
  problem->linear_term(x, window, f);
  const VectorX unconstrained = MatrixX(problem->hessian()).llt().solve(-VectorX(f));
  ASSERT_LT(unconstrained.cwiseAbs().maxCoeff(), 12.0) << "the test needs no active bound";
  EXPECT_EQ(step.active_bounds, 0);
  EXPECT_NEAR(step.u(0), unconstrained(0), 1e-9 * (1 + std::abs(unconstrained(0))));

  // The same QP through the solver itself (the MPC took its unconstrained fast path).
  auto solver = std::make_unique<InputBoundedMpc::Solver>();
  ASSERT_EQ(solver->set_hessian(problem->hessian()), QpStatus::Optimal);
  const Eigen::Matrix<double, 0, 1> none;
  const QpResult<double> r =
      solver->solve(f, problem->lower_bounds(), problem->upper_bounds(), none, none);
  ASSERT_EQ(r.status, QpStatus::Optimal);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.active_bounds, 0);
  EXPECT_LE((VectorX(solver->solution()) - unconstrained).cwiseAbs().maxCoeff(),
            1e-9 * (1 + unconstrained.norm()));
}

// Kicks of +-8 rad/s on alphadot saturate the input (the bench's kicked sine): the first move
// stays within |u| <= 12 and every step's QP satisfies its KKT conditions.
TEST(BoundsOnly, InputBoundedMpcSaturatesWithKktEveryStep) {
  const auto settings = input_bounded_settings();
  const auto model = qube_model();
  auto mpc = std::make_unique<InputBoundedMpc>(model, settings);
  auto problem = std::make_unique<InputBoundedMpc::Problem>(mpc->problem());
  const SineReference<double> reference{0.5, 1.0};
  InputBoundedMpc::ReferenceWindow window;
  InputBoundedMpc::State x = InputBoundedMpc::State::Zero();
  int saturated = 0;
  for (int k = 0; k < 300; ++k) {
    const double t = k * kQubePaperSampleTime;
    if (k % 50 == 25) x(3) += (k / 50) % 2 == 0 ? 8.0 : -8.0;  // six kicks
    fill_horizon_window(reference, t, kQubePaperSampleTime, window);
    const InputBoundedMpc::Step step = mpc->step(x, window);
    ASSERT_EQ(step.status, MpcStatus::Optimal) << "step " << k;
    EXPECT_LE(std::abs(step.u(0)), 12.0);
    if (step.active_bounds > 0) ++saturated;
    InputBoundedMpc::Vector f;
    problem->linear_term(x, window, f);
    QpData qp = bounds_only(problem->hessian(), f, problem->lower_bounds(), problem->upper_bounds());
    EXPECT_LE(test::kkt_residuals(qp, mpc->solution(), mpc->bound_multipliers(), VectorX(0)).max(),
              kKktTolerance)
        << "step " << k;
    x = model.next(x, step.u);
  }
  EXPECT_GE(saturated, 6);  // at least one saturated step per kick
}

}  // namespace
}  // namespace rlmpc
