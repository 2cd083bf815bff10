// DRMPC: the MPC fed by the regenerated window. Equal to the MPC when the regeneration is exact
// (linear references for linear regeneration, cubic ones for cubic), act_from_points equal to
// act, the regeneration error within the interpolation bound, and the paper's claim that DRMPC
// costs about what MPC does on sin(t).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "qube_fixture.hpp"
#include "rlmpc/eval/closed_loop.hpp"
#include "rlmpc/mpc/drmpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

using test::kN;
using test::PaperMpc;
using test::PaperDrmpc;
static_assert(Policy<PaperDrmpc>);
static_assert(PaperDrmpc::kPoints == 6);

// r(t) = c0 + c1 t + c2 t^2 + c3 t^3.
struct PolynomialReference {
  double c[4] = {0, 0, 0, 0};
  [[nodiscard]] double value(double t) const { return c[0] + t * (c[1] + t * (c[2] + t * c[3])); }
};

void expect_same_as_mpc(const PolynomialReference& reference, ExtrapolationMethod method) {
  const auto model = test::qube_discrete_model();
  const auto settings = qube_paper_mpc_settings<double>();
  auto mpc = std::make_unique<PaperMpc>(model, settings);
  auto drmpc = std::make_unique<PaperDrmpc>(model, settings, DrmpcSettings{method, 0});
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  PaperMpc::ReferenceWindow w;
  for (int k = 0; k < 150; ++k) {
    fill_horizon_window(reference, k * 0.01, 0.01, w);
    const auto a = mpc->step(x, w);
    const auto b = drmpc->step(x, w);
    ASSERT_EQ(a.status, MpcStatus::Optimal);
    ASSERT_EQ(b.status, MpcStatus::Optimal);
    EXPECT_NEAR(a.u(0), b.u(0), 1e-9 * (1 + std::abs(a.u(0)))) << "step " << k;
    x = model.next(x, a.u);
  }
}

TEST(Drmpc, EqualsMpcOnALinearReference) {
  expect_same_as_mpc({{0.1, 0.4, 0, 0}}, ExtrapolationMethod::Linear);
}

TEST(Drmpc, CubicEqualsMpcOnACubicReference) {
  expect_same_as_mpc({{0.0, 0.8, -0.6, 0.12}}, ExtrapolationMethod::Cubic);
}

TEST(Drmpc, ActFromPointsEqualsAct) {
  const auto model = test::qube_discrete_model();
  auto a = std::make_unique<PaperDrmpc>(model, qube_paper_mpc_settings<double>());
  auto b = std::make_unique<PaperDrmpc>(model, qube_paper_mpc_settings<double>());
  const SineReference<double> sine{1.0, 2.0, 0.0, 0.0};
  Eigen::Vector4d x(0.1, -0.02, 0.3, 0.05);
  PaperDrmpc::ReferenceWindow w;
  for (int k = 0; k < 50; ++k) {
    const double t = k * 0.01;
    fill_horizon_window(sine, t, 0.01, w);
    PaperDrmpc::Points points;
    // C(1,:) directly, at the times fill_horizon_window uses: t + (10 j) Ts.
    for (int j = 0; j < 6; ++j) points(j) = sine.value(t + static_cast<double>(10 * j) * 0.01);
    const auto u1 = a->act(x, w);
    const auto u2 = b->act_from_points(x, points);
    ASSERT_EQ(u1.status, PolicyStatus::Ok);
    ASSERT_EQ(u2.status, PolicyStatus::Ok);
    // Same data, possibly different vectorized summation order: equal to rounding.
    EXPECT_NEAR(u1.u(0), u2.u(0), 1e-12);
    EXPECT_LT((a->regenerated_window() - b->regenerated_window()).cwiseAbs().maxCoeff(), 1e-15);
    x = model.next(x, u1.u);
  }
}

TEST(Drmpc, RegeneratedWindowIsWithinTheInterpolationBound) {
  // Linear interpolation of f with spacing h errs by at most h^2 / 8 max|f''|; sin(2t): 4.
  const auto model = test::qube_discrete_model();
  auto drmpc = std::make_unique<PaperDrmpc>(model, qube_paper_mpc_settings<double>());
  PaperDrmpc::ReferenceWindow w;
  fill_horizon_window(SineReference<double>{1.0, 2.0, 0.0, 0.0}, 0.37, 0.01, w);
  ASSERT_EQ(drmpc->act(Eigen::Vector4d::Zero(), w).status, PolicyStatus::Ok);
  const double bound = 0.1 * 0.1 / 8 * 4;
  const double error = (drmpc->regenerated_window() - w).cwiseAbs().maxCoeff();
  EXPECT_LE(error, bound);
  EXPECT_GT(error, 0.1 * bound);  // the window really was regenerated, not passed through
}

TEST(Drmpc, AverageCostOnSineIsWithinHalfAPercentOfMpc) {
  const auto model = test::qube_discrete_model();
  const auto settings = qube_paper_mpc_settings<double>();
  auto mpc = std::make_unique<PaperMpc>(model, settings);
  auto drmpc = std::make_unique<PaperDrmpc>(model, settings);
  ClosedLoopSimulator<4, 1> sim(ClosedLoopSettings<double>{});
  const SineReference<double> sine{};
  const auto a = sim.run(model, *mpc, sine, Eigen::Vector4d::Zero());
  const auto b = sim.run(model, *drmpc, sine, Eigen::Vector4d::Zero());
  ASSERT_EQ(a.failed_steps, 0);
  ASSERT_EQ(b.failed_steps, 0);
  EXPECT_LT(std::abs(b.average_cost - a.average_cost) / a.average_cost, 0.005);
}

TEST(Drmpc, RejectsABadTrackedState) {
  const auto model = test::qube_discrete_model();
  EXPECT_THROW(PaperDrmpc(model, qube_paper_mpc_settings<double>(),
                          DrmpcSettings{ExtrapolationMethod::Linear, 4}),
               std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
