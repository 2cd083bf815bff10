// Proves that Mpc::step/act, Drmpc::step/act/act_from_points and a closed-loop run allocate
// nothing: a counting global operator new (tests/support/allocation_counter.hpp) plus
// EIGEN_RUNTIME_NO_MALLOC, live in every build type (rlmpc_count_allocations in
// tests/CMakeLists.txt).
#include "support/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "qube_fixture.hpp"
#include "rlmpc/eval/closed_loop.hpp"
#include "rlmpc/eval/plant.hpp"
#include "rlmpc/mpc/drmpc.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

using test::kN;
using test::PaperMpc;
using test::PaperDrmpc;

// Square wave (state rows active) then a kicked sine (input bound active), driven through
// `step`; returns the allocations counted.
template <typename Controller, typename StepFn>
std::size_t run_scenarios(Controller& controller, StepFn step) {
  const auto model = test::qube_discrete_model();
  PaperMpc::ReferenceWindow w;
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  int active_rows = 0;
  int at_bound = 0;
  test::ScopedNoAllocation guard;
  const SquareReference<double> square{1.9, 2.0, 0.0, 0.0};
  for (int k = 0; k < 300; ++k) {
    fill_horizon_window(square, k * 0.01, 0.01, w);
    const auto s = step(controller, x, w);
    active_rows += s.active_constraints > 0;
    x = model.next(x, s.u);
  }
  controller.reset();
  x.setZero();
  const SineReference<double> sine{0.5, 1.0, 0.0, 0.0};
  for (int k = 0; k < 300; ++k) {
    fill_horizon_window(sine, k * 0.01, 0.01, w);
    const auto s = step(controller, x, w);
    at_bound += std::abs(s.u(0)) >= 12.0 - 1e-12;
    if (k % 100 == 50) x(3) += 8.0;
    x = model.next(x, s.u);
  }
  const std::size_t count = guard.allocations();
  EXPECT_GT(active_rows, 0);
  EXPECT_GT(at_bound, 0);
  return count;
}

// A cap of 2 changes: the capped steps (IterationLimit) build their feasible fallback plan
// (clipped iterate vs shifted previous plan) without allocating either.
TEST(MpcAllocation, CappedStepsAllocateNothing) {
  const auto model = test::qube_discrete_model();
  auto settings = qube_paper_mpc_settings<double>();
  settings.max_iterations = 2;
  auto mpc = std::make_unique<PaperMpc>(model, settings);
  int capped = 0;
  EXPECT_EQ(run_scenarios(*mpc,
                          [&capped](auto& c, const auto& x, const auto& w) {
                            const auto s = c.step(x, w);
                            capped += s.status == MpcStatus::IterationLimit;
                            return s;
                          }),
            0u);
  EXPECT_GT(capped, 0);
}

TEST(MpcAllocation, StepAndActAllocateNothing) {
  const auto model = test::qube_discrete_model();
  auto mpc = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  EXPECT_EQ(run_scenarios(*mpc, [](auto& c, const auto& x, const auto& w) { return c.step(x, w); }),
            0u);
  EXPECT_EQ(run_scenarios(*mpc,
                          [](auto& c, const auto& x, const auto& w) {
                            const auto a = c.act(x, w);
                            MpcStep<double, 1> s;
                            s.u = a.u;
                            s.active_constraints = 1;
                            return s;
                          }),
            0u);
  PaperMpc::Trajectory predicted;
  test::ScopedNoAllocation guard;
  mpc->predicted_trajectory(predicted);
  EXPECT_EQ(guard.allocations(), 0u);
}

TEST(MpcAllocation, DrmpcStepActAndActFromPointsAllocateNothing) {
  const auto model = test::qube_discrete_model();
  auto drmpc = std::make_unique<PaperDrmpc>(model, qube_paper_mpc_settings<double>());
  EXPECT_EQ(
      run_scenarios(*drmpc, [](auto& c, const auto& x, const auto& w) { return c.step(x, w); }),
      0u);
  EXPECT_EQ(run_scenarios(*drmpc,
                          [](auto& c, const auto& x, const auto& w) {
                            PaperDrmpc::Points points;
                            Downsampler<kN, 10>::downsample_row(w, 0, points);
                            return c.step_from_points(x, points);
                          }),
            0u);
  PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Zero();
  PaperDrmpc::Points points = PaperDrmpc::Points::Constant(0.3);
  test::ScopedNoAllocation guard;
  const auto a = drmpc->act(Eigen::Vector4d::Zero(), w);
  const auto b = drmpc->act_from_points(Eigen::Vector4d::Zero(), points);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(a.status, PolicyStatus::Ok);
  EXPECT_EQ(b.status, PolicyStatus::Ok);
}

TEST(MpcAllocation, ClosedLoopRunAllocatesNothing) {
  const auto model = test::qube_discrete_model();
  auto mpc = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  ClosedLoopSimulator<4, 1> sim(ClosedLoopSettings<double>{});
  const RungeKuttaPlant nonlinear(QubeServo2<double>{}, 0.01, 10);
  test::ScopedNoAllocation guard;
  const auto a = sim.run(model, *mpc, SineReference<double>{}, Eigen::Vector4d::Zero());
  const auto b = sim.run(nonlinear, *mpc, SineReference<double>{}, Eigen::Vector4d::Zero());
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(a.failed_steps + b.failed_steps, 0);
}

}  // namespace
}  // namespace rlmpc
