// The MPC controller: unconstrained first move vs an independent Riccati recursion; closed
// loops with active constraints checked through the QP's KKT conditions at every step; the
// soft constraint's slack; NaN/Inf rejection; warm start vs cold start.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "mpc_kkt.hpp"
#include "qube_fixture.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

using test::kN;
using test::PaperMpc;
static_assert(Policy<PaperMpc>);

using test::Kkt;
using test::kkt_residuals;

TEST(Mpc, UnconstrainedFirstMoveEqualsRiccati) {
  std::mt19937 rng(11);
  const auto model = test::qube_discrete_model();
  for (auto alignment : {CostAlignment::PaperEquation, CostAlignment::MatlabToolbox}) {
    auto s = alignment == CostAlignment::PaperEquation ? qube_paper_mpc_settings<double>()
                                                       : qube_paper_scale_mpc_settings<double>();
    s.terminal_weight.diagonal() << 10, 1, 0.1, 0.1;
    auto mpc = std::make_unique<PaperMpc>(model, s);
    for (int trial = 0; trial < 10; ++trial) {
      // Small states and references: no bound becomes active.
      const auto x = test::random_matrix<Eigen::Vector4d>(rng, 0.02);
      const auto w = test::random_matrix<PaperMpc::ReferenceWindow>(rng, 0.05);
      const auto step = mpc->step(x, w);
      ASSERT_EQ(step.status, MpcStatus::Optimal);
      EXPECT_TRUE(step.unconstrained);
      EXPECT_EQ(step.active_bounds + step.active_constraints, 1);  // only eps >= 0
      EXPECT_NEAR(step.slack, 0.0, 1e-12);  // eps >= 0 active, to rounding
      const double expected = test::riccati_first_move<kN>(model, s, x, w)(0);
      EXPECT_NEAR(step.u(0), expected, 1e-8 * (1 + std::abs(expected)));
    }
  }
}

// A closed loop on the linear plant; every step checked through the QP's KKT conditions.
template <typename Signal, typename Disturbance>
void closed_loop_kkt(const Signal& signal, Disturbance disturb, int steps, bool expect_rows,
                     bool expect_input_bound) {
  const auto model = test::qube_discrete_model();
  const auto settings = qube_paper_mpc_settings<double>();
  auto mpc = std::make_unique<PaperMpc>(model, settings);
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  PaperMpc::ReferenceWindow w;
  int with_rows = 0;
  int at_input_bound = 0;
  int fast = 0;
  for (int k = 0; k < steps; ++k) {
    fill_horizon_window(signal, k * 0.01, 0.01, w);
    const auto step = mpc->step(x, w);
    ASSERT_EQ(step.status, MpcStatus::Optimal) << "step " << k;
    EXPECT_LE(std::abs(step.u(0)), 12.0) << "step " << k;
    const Kkt kkt = kkt_residuals(*mpc, x, w);
    EXPECT_LT(kkt.stationarity, 1e-9) << "step " << k;
    EXPECT_LT(kkt.primal, 1e-8) << "step " << k;
    EXPECT_EQ(kkt.dual, 0.0) << "step " << k;
    EXPECT_LT(kkt.complementarity, 1e-8) << "step " << k;
    if (step.active_constraints > 0) ++with_rows;
    fast += step.unconstrained;
    if (std::abs(std::abs(step.u(0)) - 12.0) < 1e-12) ++at_input_bound;
    disturb(k, x);
    x = model.next(x, step.u);
  }
  EXPECT_GT(fast, 0);  // both the fast path and the solver path were checked
  EXPECT_LT(fast, steps);
  if (expect_rows) {
    EXPECT_GT(with_rows, 0);
  }
  if (expect_input_bound) {
    EXPECT_GT(at_input_bound, 0);
  }
}

TEST(Mpc, SquareWaveClosedLoopSatisfiesKktEveryStep) {
  closed_loop_kkt(SquareReference<double>{1.9, 2.0, 0.0, 0.0}, [](int, Eigen::Vector4d&) {}, 600,
                  true, false);
}

TEST(Mpc, KickedSineClosedLoopSatisfiesKktEveryStep) {
  auto kick = [](int k, Eigen::Vector4d& x) {
    if (k > 0 && k % 100 == 0) x(3) += (k / 100) % 2 == 1 ? 8.0 : -8.0;
  };
  closed_loop_kkt(SineReference<double>{0.5, 1.0, 0.0, 0.0}, kick, 600, false, true);
}

TEST(Mpc, SlackIsZeroWhileTheStateBoundCanBeMet) {
  const auto model = test::qube_discrete_model();
  auto mpc = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  PaperMpc::ReferenceWindow w;
  PaperMpc::Trajectory predicted;
  int active = 0;
  const SquareReference<double> square{1.9, 2.0, 0.0, 0.0};
  for (int k = 0; k < 600; ++k) {
    fill_horizon_window(square, k * 0.01, 0.01, w);
    const auto step = mpc->step(x, w);
    ASSERT_EQ(step.status, MpcStatus::Optimal);
    EXPECT_NEAR(step.slack, 0.0, 1e-12) << "step " << k;
    mpc->predicted_trajectory(predicted);
    EXPECT_LE(predicted.row(0).tail<kN>().cwiseAbs().maxCoeff(), 2.0 + 1e-8) << "step " << k;
    EXPECT_NEAR((predicted.col(0) - x).norm(), 0.0, 0.0);
    active += step.active_constraints > 0;
    x = model.next(x, step.u);
  }
  EXPECT_GT(active, 50);  // the bound was really in play
}

TEST(Mpc, StateOutsideTheBoundStillGetsASolution) {
  const auto model = test::qube_discrete_model();
  auto mpc = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Zero();
  w.row(0).setConstant(2.0);
  // Arm at 2.3 rad moving outwards at 3 rad/s: x1(1) > 2 cannot be avoided.
  const Eigen::Vector4d x(2.3, 0.0, 3.0, 0.0);
  const auto step = mpc->step(x, w);
  ASSERT_EQ(step.status, MpcStatus::Optimal);
  EXPECT_GT(step.slack, 0.0);
  const Kkt kkt = kkt_residuals(*mpc, x, w);
  EXPECT_LT(kkt.stationarity, 1e-9);
  EXPECT_LT(kkt.primal, 1e-8);
  // eps is the predicted excess: max_i x1(i) - 2.
  PaperMpc::Trajectory predicted;
  mpc->predicted_trajectory(predicted);
  EXPECT_NEAR(step.slack, predicted.row(0).tail<kN>().maxCoeff() - 2.0, 1e-8);
}

TEST(Mpc, RejectsNanAndInf) {
  const auto model = test::qube_discrete_model();
  auto mpc = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Zero();
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  x(2) = std::numeric_limits<double>::quiet_NaN();
  auto step = mpc->step(x, w);
  EXPECT_EQ(step.status, MpcStatus::InvalidInput);
  EXPECT_EQ(step.u(0), 0.0);
  EXPECT_EQ(mpc->act(x, w).status, PolicyStatus::InvalidInput);
  x.setZero();
  w(0, 17) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(mpc->step(x, w).status, MpcStatus::InvalidInput);
  w(0, 17) = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(mpc->act(x, w).status, PolicyStatus::InvalidInput);
  w.setZero();
  w(0, 3) = 0.1;
  step = mpc->step(x, w);
  EXPECT_EQ(step.status, MpcStatus::Optimal);
  EXPECT_TRUE(step.u.allFinite());
}

TEST(Mpc, WarmStartGivesTheColdSolutionInFewerIterations) {
  const auto model = test::qube_discrete_model();
  auto warm_settings = qube_paper_mpc_settings<double>();
  auto cold_settings = warm_settings;
  cold_settings.warm_start = false;
  auto warm = std::make_unique<PaperMpc>(model, warm_settings);
  auto cold = std::make_unique<PaperMpc>(model, cold_settings);
  const SquareReference<double> square{1.9, 2.0, 0.0, 0.0};
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  PaperMpc::ReferenceWindow w;
  long warm_iterations = 0;
  long cold_iterations = 0;
  for (int k = 0; k < 600; ++k) {
    fill_horizon_window(square, k * 0.01, 0.01, w);
    const auto a = warm->step(x, w);
    const auto b = cold->step(x, w);
    ASSERT_EQ(a.status, MpcStatus::Optimal);
    ASSERT_EQ(b.status, MpcStatus::Optimal);
    EXPECT_NEAR(a.u(0), b.u(0), 1e-9 * (1 + std::abs(b.u(0)))) << "step " << k;
    warm_iterations += a.iterations;
    cold_iterations += b.iterations;
    x = model.next(x, a.u);
  }
  EXPECT_LT(warm_iterations, cold_iterations);
}

TEST(Mpc, ResetForgetsTheWarmStart) {
  const auto model = test::qube_discrete_model();
  auto mpc = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Zero();
  w.row(0).setConstant(1.99);
  const Eigen::Vector4d x(1.9, 0.0, 2.0, 0.0);
  const auto first = mpc->step(x, w);
  mpc->reset();
  const auto again = mpc->step(x, w);
  EXPECT_EQ(first.iterations, again.iterations);
  EXPECT_EQ(first.u(0), again.u(0));
}

// Issue 17 item 4: the first step after construction or reset() (a cold solve, no warm start)
// from constrained starts reaches Optimal with the default (automatic) cap and satisfies KKT.
// Starts: near and beyond the soft bound |x1| <= 2, large velocities, reference jumps.
TEST(MpcColdStart, ConstrainedFirstStepsAreOptimalWithDefaults) {
  const auto model = test::qube_discrete_model();
  auto mpc = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> theta(-2.2, 2.2);
  std::uniform_real_distribution<double> velocity(-12.0, 12.0);
  std::uniform_real_distribution<double> level(-1.95, 1.95);
  int solver_steps = 0;
  int with_rows = 0;
  int max_iterations = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const Eigen::Vector4d x(theta(rng), 0.2 * theta(rng), velocity(rng), 2.0 * velocity(rng));
    PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Zero();
    w.row(0).setConstant(level(rng));
    if (trial % 2 == 1) w.row(0).tail(kN / 2).setConstant(-w(0, 0));  // a jump in the window
    mpc->reset();
    const auto step = mpc->step(x, w);
    ASSERT_EQ(step.status, MpcStatus::Optimal) << "trial " << trial;
    const Kkt kkt = kkt_residuals(*mpc, x, w);
    EXPECT_LT(kkt.stationarity, 1e-9) << "trial " << trial;
    EXPECT_LT(kkt.primal, 1e-8) << "trial " << trial;
    EXPECT_EQ(kkt.dual, 0.0) << "trial " << trial;
    EXPECT_LT(kkt.complementarity, 1e-8) << "trial " << trial;
    EXPECT_LE(step.iterations, mpc->solver().max_changes());
    solver_steps += !step.unconstrained;
    with_rows += step.active_constraints > 0;
    max_iterations = std::max(max_iterations, step.iterations);
  }
  // The starts really are constrained: most need the solver, many with state rows active.
  EXPECT_GT(solver_steps, 90);
  EXPECT_GT(with_rows, 30);
  EXPECT_EQ(mpc->solver().iteration_cap(),
            QpSettings<double>::kIterationsPerItem * (PaperMpc::kVariables + PaperMpc::kRows));
  RecordProperty("max_cold_iterations", max_iterations);
}

// The feasible plan a capped step returns, computed here independently: inputs clipped to
// their bounds, the least slack meeting every soft row; its cost 1/2 z'Hz + f'z.
double feasible_plan_cost(const PaperMpc& mpc, const Eigen::Vector4d& x, const PaperMpc::ReferenceWindow& w,
                          PaperMpc::Vector z) {
  using Problem = PaperMpc::Problem;
  Problem problem = mpc.problem();
  Problem::Vector f;
  Problem::RowVector lbA;
  Problem::RowVector ubA;
  problem.linear_term(x, w, f);
  problem.row_bounds(x, lbA, ubA);
  const auto& s = mpc.settings();
  for (int i = 0; i < kN; ++i) z(i) = std::clamp(z(i), s.input_lower(0), s.input_upper(0));
  z(kN) = 0.0;
  const Problem::RowVector az = problem.constraint_matrix() * z;
  double eps = 0.0;
  for (int r = 0; r < PaperMpc::kRows; ++r) eps = std::max({eps, az(r) - ubA(r), lbA(r) - az(r)});
  z(kN) = eps;
  return 0.5 * z.dot(problem.hessian() * z) + f.dot(z);
}

// Issue 17 item 3: a step that hits the cap returns IterationLimit with the cheaper of the
// clipped last iterate and the shifted previous plan, both feasible; never a wait beyond the
// bound max_changes().
TEST(MpcIterationLimit, CappedStepReturnsTheCheaperFeasiblePlan) {
  const auto model = test::qube_discrete_model();
  auto settings = qube_paper_mpc_settings<double>();
  settings.max_iterations = 1;
  auto mpc = std::make_unique<PaperMpc>(model, settings);
  EXPECT_EQ(mpc->solver().iteration_cap(), 1);
  PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Zero();
  w.row(0).setConstant(1.9);
  Eigen::Vector4d x(-1.5, 0.1, 9.0, -5.0);
  PaperMpc::Vector previous = PaperMpc::Vector::Zero();
  bool have_previous = false;
  int capped = 0;
  int shifted = 0;
  for (int k = 0; k < 40; ++k) {
    const auto step = mpc->step(x, w);
    ASSERT_TRUE(step.status == MpcStatus::Optimal || step.status == MpcStatus::IterationLimit) << k;
    EXPECT_LE(step.iterations, mpc->solver().max_changes());
    EXPECT_LE(std::abs(step.u(0)), 12.0);
    if (step.status == MpcStatus::IterationLimit) {
      ++capped;
      const auto& z = mpc->solution();
      EXPECT_EQ(step.u(0), z(0));
      // Feasible: inputs within bounds, the slack meets every soft row.
      EXPECT_LE(z.head<kN>().cwiseAbs().maxCoeff(), 12.0);
      EXPECT_GE(z(kN), 0.0);
      const double from_iterate = feasible_plan_cost(*mpc, x, w, mpc->solver().solution());
      double best = from_iterate;
      if (have_previous) {
        PaperMpc::Vector moved = previous;
        moved.head<kN - 1>() = previous.segment<kN - 1>(1);
        best = std::min(best, feasible_plan_cost(*mpc, x, w, moved));
      }
      EXPECT_NEAR(step.objective, best, 1e-9 * (1 + std::abs(best))) << "step " << k;
      EXPECT_NEAR(feasible_plan_cost(*mpc, x, w, z), step.objective, 1e-9 * (1 + std::abs(best)));
      shifted += step.shifted_plan;
      if (!have_previous) {
        EXPECT_FALSE(step.shifted_plan);
      }
    }
    previous = mpc->solution();
    have_previous = true;
    x = model.next(x, step.u);
  }
  EXPECT_GT(capped, 5);
  EXPECT_GT(shifted, 0);  // both candidates were taken at some step
  EXPECT_LT(shifted, capped);
}

}  // namespace
}  // namespace rlmpc
