// Condensing against independent references: the model recursion (prediction matrices, cost,
// constraint rows) and a backward Riccati recursion (unconstrained minimizer).
#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "qube_fixture.hpp"
#include "rlmpc/mpc/condensed_qp.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"

namespace rlmpc {
namespace {

using test::kN;
using Qp = CondensedQp<4, 1, kN, double, 1>;

Qp::Settings settings_for(CostAlignment alignment, bool terminal) {
  Qp::Settings s = alignment == CostAlignment::PaperEquation ? qube_paper_mpc_settings<double>()
                                                             : qube_paper_scale_mpc_settings<double>();
  if (terminal) s.terminal_weight.diagonal() << 30, 3, 0.2, 0.1;
  return s;
}

TEST(CondensedQp, PredictionMatricesMatchTheRecursion) {
  std::mt19937 rng(1);
  const auto model = test::qube_discrete_model();
  const Qp qp(model, qube_paper_mpc_settings<double>());
  for (int trial = 0; trial < 5; ++trial) {
    const auto x0 = test::random_matrix<Qp::State>(rng, 0.5);
    const auto z = test::random_matrix<Qp::Vector>(rng, 5.0);
    Eigen::Matrix<double, 4, kN + 1> x;
    qp.predict(x0, z, x);
    const Eigen::VectorXd stacked =
        qp.free_response() * x0 + qp.forced_response() * z.head<Qp::kInputVariables>();
    for (int i = 1; i <= kN; ++i) {
      EXPECT_LT((stacked.segment<4>((i - 1) * 4) - x.col(i)).norm(), 1e-9 * (1 + x.col(i).norm()));
    }
  }
}

TEST(CondensedQp, QuadraticFormEqualsTheSimulatedCost) {
  std::mt19937 rng(2);
  const auto model = test::qube_discrete_model();
  for (auto alignment : {CostAlignment::PaperEquation, CostAlignment::MatlabToolbox}) {
    for (bool terminal : {false, true}) {
      Qp qp(model, settings_for(alignment, terminal));
      for (int trial = 0; trial < 5; ++trial) {
        const auto x0 = test::random_matrix<Qp::State>(rng, 0.5);
        const auto window = test::random_matrix<Qp::ReferenceWindow>(rng, 1.5);
        auto z = test::random_matrix<Qp::Vector>(rng, 3.0);
        z(Qp::kInputVariables) = 0.7;  // slack
        Qp::Vector f;
        qp.linear_term(x0, window, f);
        const double quadratic = 0.5 * z.dot(qp.hessian() * z) + f.dot(z);
        const double direct = qp.cost(x0, z, window) - qp.cost(x0, Qp::Vector::Zero(), window);
        EXPECT_NEAR(quadratic, direct, 1e-9 * (1 + std::abs(direct)));
      }
    }
  }
}

TEST(CondensedQp, ConstraintRowsAreTheSoftStateBounds) {
  std::mt19937 rng(3);
  const auto model = test::qube_discrete_model();
  Qp qp(model, qube_paper_mpc_settings<double>());
  const auto x0 = test::random_matrix<Qp::State>(rng, 0.5);
  auto z = test::random_matrix<Qp::Vector>(rng, 3.0);
  z(Qp::kInputVariables) = 0.25;
  Qp::RowVector lower;
  Qp::RowVector upper;
  qp.row_bounds(x0, lower, upper);
  Eigen::Matrix<double, 4, kN + 1> x;
  qp.predict(x0, z, x);
  const Qp::RowVector az = qp.constraint_matrix() * z;
  for (int i = 1; i <= kN; ++i) {
    const int r = 2 * (i - 1);
    // Row r:   x1(i) - eps <= 2  <=>  A_r z <= upper_r;  row r+1: x1(i) + eps >= -2.
    EXPECT_NEAR(az(r) - upper(r), (x(0, i) - 0.25) - 2.0, 1e-9);
    EXPECT_NEAR(az(r + 1) - lower(r + 1), (x(0, i) + 0.25) + 2.0, 1e-9);
    EXPECT_EQ(lower(r), -std::numeric_limits<double>::infinity());
    EXPECT_EQ(upper(r + 1), std::numeric_limits<double>::infinity());
  }
  EXPECT_EQ(qp.lower_bounds()(0), -12.0);
  EXPECT_EQ(qp.upper_bounds()(kN - 1), 12.0);
  EXPECT_EQ(qp.lower_bounds()(kN), 0.0);
}

TEST(CondensedQp, UnconstrainedMinimizerFirstMoveEqualsRiccati) {
  std::mt19937 rng(4);
  const auto model = test::qube_discrete_model();
  for (auto alignment : {CostAlignment::PaperEquation, CostAlignment::MatlabToolbox}) {
    for (bool terminal : {false, true}) {
      const auto s = settings_for(alignment, terminal);
      Qp qp(model, s);
      const Eigen::LLT<Eigen::MatrixXd> llt(
          qp.hessian().topLeftCorner<Qp::kInputVariables, Qp::kInputVariables>());
      for (int trial = 0; trial < 5; ++trial) {
        const auto x0 = test::random_matrix<Qp::State>(rng, 0.3);
        const auto window = test::random_matrix<Qp::ReferenceWindow>(rng, 1.0);
        Qp::Vector f;
        qp.linear_term(x0, window, f);
        const Eigen::VectorXd u = -llt.solve(f.head<Qp::kInputVariables>());
        const double expected = test::riccati_first_move<kN>(model, s, x0, window)(0);
        EXPECT_NEAR(u(0), expected, 1e-7 * (1 + std::abs(expected)));
      }
    }
  }
}

TEST(CondensedQp, ReferencesOfUnweightedStatesAreIgnored) {
  // Q = diag(5, 5, 0, 0): only x1 and x2 references enter f.
  const auto model = test::qube_discrete_model();
  Qp qp(model, qube_paper_mpc_settings<double>());
  EXPECT_EQ(qp.referenced_states(), 2);
  std::mt19937 rng(5);
  const auto x0 = test::random_matrix<Qp::State>(rng, 0.3);
  auto window = test::random_matrix<Qp::ReferenceWindow>(rng, 1.0);
  // Both into the same vector: Eigen's matrix-vector product splits its work by the
  // destination's address, so two vectors at different addresses may differ in the last bit
  // (seen on aarch64, where fixed-size vectors are only 16-byte aligned).
  Qp::Vector f;
  qp.linear_term(x0, window, f);
  const Qp::Vector f1 = f;
  window.bottomRows<2>().setConstant(100.0);
  qp.linear_term(x0, window, f);
  EXPECT_EQ(f1, f);
}

TEST(CondensedQp, RejectsInvalidSettings) {
  const auto model = test::qube_discrete_model();
  auto s = qube_paper_mpc_settings<double>();
  s.input_weight(0, 0) = 0.0;
  EXPECT_THROW(Qp(model, s), std::invalid_argument);
  s = qube_paper_mpc_settings<double>();
  s.state_weight(0, 0) = -1.0;
  EXPECT_THROW(Qp(model, s), std::invalid_argument);
  s = qube_paper_mpc_settings<double>();
  s.input_lower(0) = 13.0;
  EXPECT_THROW(Qp(model, s), std::invalid_argument);
  s = qube_paper_mpc_settings<double>();
  s.constrained_states = {4};
  EXPECT_THROW(Qp(model, s), std::invalid_argument);
  s = qube_paper_mpc_settings<double>();
  s.slack_quadratic_weight = 0.0;
  EXPECT_THROW(Qp(model, s), std::invalid_argument);
  s = qube_paper_mpc_settings<double>();
  s.state_weight(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Qp(model, s), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
