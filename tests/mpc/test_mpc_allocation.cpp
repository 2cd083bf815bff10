// Proves that Mpc::step/act (also with input-rate terms, capped or not), OffsetFreeMpc::step/act,
// Drmpc::step/act/act_from_points and a closed-loop run allocate nothing: every call of the C
// allocator is counted, Eigen's included (tests/support/allocation_counter.hpp).
#include "support/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "qube_fixture.hpp"
#include "rlmpc/eval/closed_loop.hpp"
#include "rlmpc/eval/plant.hpp"
#include "rlmpc/mpc/drmpc.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/offset_free_mpc.hpp"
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

// The host's default storage layout is heap-free too (core/storage_layout.hpp; the compact one
// is proven by tests/freestanding and the Cortex-M run): constructed in place, the paper's MPC
// and DRMPC allocate nothing, and they are the real controllers (the same first step as
// heap-placed ones).
TEST(MpcAllocation, ConstructionAllocatesNothing) {
  const auto model = test::qube_discrete_model();
  const auto settings = qube_paper_mpc_settings<double>();
  const Eigen::Vector4d x(0.3, -0.1, 0.5, 0.2);
  const PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Constant(1.0);
  {
    test::ConstructedInPlace<PaperMpc> mpc(model, settings);
    EXPECT_EQ(mpc.allocations(), 0u);
    const auto reference = std::make_unique<PaperMpc>(model, settings);
    EXPECT_EQ(mpc->step(x, w).u, reference->step(x, w).u);
  }
  test::ConstructedInPlace<PaperDrmpc> drmpc(model, settings);
  EXPECT_EQ(drmpc.allocations(), 0u);
  const auto reference = std::make_unique<PaperDrmpc>(model, settings);
  EXPECT_EQ(drmpc->step(x, w).u, reference->step(x, w).u);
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

// A double integrator with input-rate weight and bounds (rows active), alone and inside the
// offset-free MPC (shifted bounds, the estimator, the target) under a constant input
// disturbance; with a cap of 1 change the IterationLimit fallback projects onto the rate rows.
using RateDiMpc = Mpc<2, 1, 8, double, 0, true>;
using RateDiOffsetFree = OffsetFreeMpc<2, 1, 8, 1, double, 0, true>;

DiscreteLtiModel<2, 1, double> rate_double_integrator() {
  DiscreteLtiModel<2, 1, double> m;
  m.A << 1, 0.1, 0, 1;
  m.B << 0.005, 0.1;
  m.sample_time = 0.1;
  return m;
}

MpcSettings<2, 1, double, 0> rate_di_settings(int max_iterations) {
  MpcSettings<2, 1, double, 0> s;
  s.state_weight.diagonal() << 1, 0.1;
  s.terminal_weight.diagonal() << 100, 50;
  s.alignment = CostAlignment::MatlabToolbox;
  s.input_weight << 0.01;
  s.input_rate_weight << 0.5;
  s.input_lower << -1;
  s.input_upper << 1;
  s.input_rate_lower << -0.15;
  s.input_rate_upper << 0.15;
  s.max_iterations = max_iterations;
  return s;
}

template <typename Controller>
std::size_t run_rate_loop(Controller& controller, int& rate_active, int& capped, int& ok) {
  const auto m = rate_double_integrator();
  typename Controller::ReferenceWindow w;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  test::ScopedNoAllocation guard;
  for (int k = 0; k < 300; ++k) {
    w.setZero();
    for (int i = 0; i < w.cols(); ++i) w(0, i) = ((k + i) / 80) % 2 == 0 ? 0.5 : -0.5;
    double u = 0;
    if (k % 2 == 0) {
      const auto s = controller.step(x, w);
      rate_active += s.active_constraints > 0;
      capped += s.status == MpcStatus::IterationLimit;
      u = s.u(0);
    } else {
      const auto a = controller.act(x, w);
      ok += a.status == PolicyStatus::Ok;
      u = a.u(0);
    }
    x = m.A * x + m.B * (u + 0.3);
  }
  return guard.allocations();
}

TEST(MpcAllocation, RateTermStepsAllocateNothing) {
  for (int cap : {0, 1}) {
    auto mpc = std::make_unique<RateDiMpc>(rate_double_integrator(), rate_di_settings(cap));
    int rate_active = 0;
    int capped = 0;
    int ok = 0;
    EXPECT_EQ(run_rate_loop(*mpc, rate_active, capped, ok), 0u);
    EXPECT_GT(rate_active, 0);
    EXPECT_GT(ok, 0);
    if (cap == 1) {
      EXPECT_GT(capped, 0);
    }
  }
}

TEST(MpcAllocation, OffsetFreeStepsAllocateNothing) {
  for (int cap : {0, 1}) {
    OffsetFreeSettings<2, 1, 1, double> of;
    of.tracked_states = {0};
    auto mpc = std::make_unique<RateDiOffsetFree>(input_disturbance_model(rate_double_integrator()),
                                                  rate_di_settings(cap), of);
    int rate_active = 0;
    int capped = 0;
    int ok = 0;
    EXPECT_EQ(run_rate_loop(*mpc, rate_active, capped, ok), 0u);
    EXPECT_GT(rate_active, 0);
    if (cap == 0) {
      EXPECT_GT(ok, 0);
    } else {
      // Capped at one change, this loop's steps end at IterationLimit (150 of 150 measured): a
      // capped step remembers u(-1) = 0 (what the loop applies on a non-Ok status), so the rate
      // rows are active again at the next step. The capped path is what this pass proves.
      EXPECT_GT(capped, 0);
    }
  }
}

}  // namespace
}  // namespace rlmpc
