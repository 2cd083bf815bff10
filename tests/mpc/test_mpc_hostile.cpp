// Hostile inputs to the MPC and the DRMPC (docs/reliability.md): states and references far
// outside the validity range, NaN limits, numerical breakdown of an overflowing plan, and
// models that are not stabilisable. Every refused step must report its status AND command
// exactly 0 V.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "qube_fixture.hpp"
#include "rlmpc/model/stabilizability.hpp"
#include "rlmpc/mpc/drmpc.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

using test::kN;
using test::PaperDrmpc;
using test::PaperMpc;

struct HostileMpcPair {
  std::unique_ptr<PaperMpc> mpc;
  std::unique_ptr<PaperDrmpc> drmpc;
};

HostileMpcPair hostile_pair(const MpcSettings<4, 1, double, 1>& s = qube_paper_mpc_settings<double>()) {
  const auto model = test::qube_discrete_model();
  return {std::make_unique<PaperMpc>(model, s), std::make_unique<PaperDrmpc>(model, s)};
}

PaperMpc::ReferenceWindow hostile_sine_window(double t) {
  PaperMpc::ReferenceWindow w;
  fill_horizon_window(SineReference<double>{}, t, 0.01, w);
  return w;
}

// A warm-started controller first (a previous good step), so a refusal cannot pass by luck.
void hostile_warm_up(HostileMpcPair& p) {
  const PaperMpc::State x(0.1, 0.0, 0.0, 0.0);
  ASSERT_EQ(p.mpc->step(x, hostile_sine_window(0.0)).status, MpcStatus::Optimal);
  ASSERT_EQ(p.drmpc->step(x, hostile_sine_window(0.0)).status, MpcStatus::Optimal);
}

TEST(HostileMpc, StateOf1e300IsRefusedWithZeroVolts) {
  auto p = hostile_pair();
  hostile_warm_up(p);
  for (int i = 0; i < 4; ++i) {
    PaperMpc::State x = PaperMpc::State::Zero();
    x(i) = 1e300;
    const auto a = p.mpc->step(x, hostile_sine_window(0.0));
    EXPECT_EQ(a.status, MpcStatus::InvalidInput) << "state " << i;
    EXPECT_EQ(a.u(0), 0.0) << "state " << i;
    const auto b = p.drmpc->step(x, hostile_sine_window(0.0));
    EXPECT_EQ(b.status, MpcStatus::InvalidInput) << "state " << i;
    EXPECT_EQ(b.u(0), 0.0) << "state " << i;
    const auto c = p.drmpc->act_from_points(x, PaperDrmpc::Points::Zero());
    EXPECT_EQ(c.status, PolicyStatus::InvalidInput) << "state " << i;
    EXPECT_EQ(c.u(0), 0.0) << "state " << i;
  }
}

TEST(HostileMpc, ReferenceOf1e150IsRefusedByMpcAndDrmpcAlike) {
  auto p = hostile_pair();
  hostile_warm_up(p);
  const PaperMpc::State x = PaperMpc::State::Zero();
  PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Zero();
  w.row(0).setConstant(1e150);
  const auto a = p.mpc->step(x, w);
  const auto b = p.drmpc->step(x, w);
  EXPECT_EQ(a.status, MpcStatus::InvalidInput);
  EXPECT_EQ(a.u(0), 0.0);
  EXPECT_EQ(b.status, MpcStatus::InvalidInput);
  EXPECT_EQ(b.u(0), 0.0);
  const auto c = p.drmpc->step_from_points(x, PaperDrmpc::Points::Constant(1e150));
  EXPECT_EQ(c.status, MpcStatus::InvalidInput);
  EXPECT_EQ(c.u(0), 0.0);
  // One absurd entry in a row the cost ignores (alpha_dot) is refused as well.
  PaperMpc::ReferenceWindow v = hostile_sine_window(0.0);
  v(3, 17) = 1e150;
  EXPECT_EQ(p.mpc->step(x, v).status, MpcStatus::InvalidInput);
  EXPECT_EQ(p.mpc->step(x, v).u(0), 0.0);
  EXPECT_EQ(p.drmpc->step(x, v).status, MpcStatus::InvalidInput);
  EXPECT_EQ(p.drmpc->step(x, v).u(0), 0.0);
}

// Every entry of the window against its own row's limit: the limit itself is accepted, the next
// value beyond it and NaN are refused, in every row and in the first, a middle and the last column.
TEST(HostileMpc, EachWindowEntryIsCheckedAgainstItsRowsLimit) {
  auto s = qube_paper_mpc_settings<double>();
  s.reference_limit = PaperMpc::State(1.5, 2.5, 3.5, 4.5);  // a different limit per row
  auto p = hostile_pair(s);
  hostile_warm_up(p);
  const PaperMpc::State x = PaperMpc::State::Zero();
  for (int row = 0; row < 4; ++row) {
    for (const int col : {0, 23, kN}) {
      const double limit = s.reference_limit(row);
      PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Zero();
      w(row, col) = -limit;
      EXPECT_NE(p.mpc->step(x, w).status, MpcStatus::InvalidInput) << row << ", " << col;
      w(row, col) = std::nextafter(limit, std::numeric_limits<double>::infinity());
      const auto over = p.mpc->step(x, w);
      EXPECT_EQ(over.status, MpcStatus::InvalidInput) << row << ", " << col;
      EXPECT_EQ(over.u(0), 0.0) << row << ", " << col;
      w(row, col) = std::numeric_limits<double>::quiet_NaN();
      const auto nan = p.mpc->step(x, w);
      EXPECT_EQ(nan.status, MpcStatus::InvalidInput) << row << ", " << col;
      EXPECT_EQ(nan.u(0), 0.0) << row << ", " << col;
    }
  }
}

// The default range: 1e3 times the soft box of x1 (|x1| <= 2 rad), 1e6 for the states without
// a box; the boundary is accepted, the next representable value beyond it refused.
TEST(HostileMpc, DefaultRangeIsDerivedFromTheConstraintBox) {
  const auto settings = qube_paper_mpc_settings<double>();
  auto p = hostile_pair(settings);
  const auto& limits = p.mpc->settings().state_limit;
  using PaperSettings = MpcSettings<4, 1, double, 1>;
  EXPECT_EQ(limits(0), PaperSettings::kPlausibilityFactor * settings.state_upper(0));
  for (int i = 1; i < 4; ++i) EXPECT_EQ(limits(i), PaperSettings::kDefaultPlausibleMagnitude);
  EXPECT_EQ(p.mpc->settings().reference_limit, limits);
  for (int i = 0; i < 4; ++i) {
    PaperMpc::State x = PaperMpc::State::Zero();
    x(i) = -limits(i);
    EXPECT_NE(p.mpc->step(x, hostile_sine_window(0.0)).status, MpcStatus::InvalidInput) << i;
    x(i) = std::nextafter(-limits(i), -std::numeric_limits<double>::infinity());
    const auto s = p.mpc->step(x, hostile_sine_window(0.0));
    EXPECT_EQ(s.status, MpcStatus::InvalidInput) << i;
    EXPECT_EQ(s.u(0), 0.0) << i;
  }
}

TEST(HostileMpc, ConfiguredRangeIsUsedAndNonFiniteLimitsAreRefused) {
  auto s = qube_paper_mpc_settings<double>();
  s.state_limit(1) = 0.5;      // |alpha| beyond the supervisor's hard limit
  s.reference_limit(0) = 1.5;  // a reference the arm may follow
  auto p = hostile_pair(s);
  EXPECT_EQ(p.mpc->settings().state_limit(1), 0.5);
  const PaperMpc::State tilted(0.0, 0.6, 0.0, 0.0);
  EXPECT_EQ(p.mpc->step(tilted, hostile_sine_window(0.0)).status, MpcStatus::InvalidInput);
  EXPECT_EQ(p.drmpc->step(tilted, hostile_sine_window(0.0)).u(0), 0.0);
  PaperMpc::ReferenceWindow w = PaperMpc::ReferenceWindow::Zero();
  w.row(0).setConstant(1.6);
  const auto r = p.drmpc->step(PaperMpc::State::Zero(), w);
  EXPECT_EQ(r.status, MpcStatus::InvalidInput);
  EXPECT_EQ(r.u(0), 0.0);

  const auto model = test::qube_discrete_model();
  auto bad = qube_paper_mpc_settings<double>();
  bad.state_limit(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(PaperMpc(model, bad), std::invalid_argument);
  bad = qube_paper_mpc_settings<double>();
  bad.reference_limit(0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(PaperMpc(model, bad), std::invalid_argument);
}

// Limits configured near the top of the floating-point range let a state through whose plan
// overflows: a numerical breakdown, reported as SolverFailure / NumericalFailure, never Optimal.
TEST(HostileMpc, OverflowingPlanIsASolverFailureNotOptimal) {
  auto s = qube_paper_mpc_settings<double>();
  s.state_limit.setConstant(std::numeric_limits<double>::max());
  auto p = hostile_pair(s);
  hostile_warm_up(p);
  const PaperMpc::State x = PaperMpc::State::Constant(1e307);
  // Precondition of the scenario: the plan's stored rows K_x x (with the default layout also
  // S_x x) do overflow.
  const Eigen::Matrix<double, PaperMpc::Problem::kPlanRows, 1> plan =
      p.mpc->problem().unconstrained_state_map() * x;
  ASSERT_FALSE(plan.allFinite());
  const auto a = p.mpc->step(x, hostile_sine_window(0.0));
  EXPECT_EQ(a.status, MpcStatus::SolverFailure);
  EXPECT_EQ(a.qp_status, QpStatus::NumericalFailure);
  EXPECT_EQ(a.u(0), 0.0);
  const auto b = p.drmpc->step(x, hostile_sine_window(0.0));
  EXPECT_EQ(b.status, MpcStatus::SolverFailure);
  EXPECT_EQ(b.u(0), 0.0);
  EXPECT_EQ(p.mpc->act(x, hostile_sine_window(0.0)).status, PolicyStatus::SolverFailure);
}

// x(k+1) = A x + B u with an unstable mode (1.05) the input cannot reach, and the same with
// the mode stable (0.95): the first is refused at construction, the second accepted.
DiscreteLtiModel<2, 1> hostile_two_mode_model(double uncontrolled) {
  DiscreteLtiModel<2, 1> m;
  m.A << uncontrolled, 0.0, 0.0, 0.9;
  m.B << 0.0, 0.1;
  m.sample_time = 0.01;
  return m;
}

TEST(HostileMpc, NonStabilisableModelIsRefusedAtConstruction) {
  using Small = Mpc<2, 1, 10, double, 0>;
  MpcSettings<2, 1, double, 0> s;
  s.input_lower(0) = -1;
  s.input_upper(0) = 1;
  try {
    Small mpc(hostile_two_mode_model(1.05), s);
    FAIL() << "an uncontrollable unstable mode was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not stabilisable"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1.05"), std::string::npos) << e.what();
  }
  // A marginal uncontrollable mode (an integrator the input cannot move) is not stabilisable.
  EXPECT_THROW(Small(hostile_two_mode_model(1.0), s), std::invalid_argument);
  EXPECT_NO_THROW(Small(hostile_two_mode_model(0.95), s));
  s.require_stabilizable = false;  // documented opt-out
  EXPECT_NO_THROW(Small(hostile_two_mode_model(1.05), s));
  // The paper's model is stabilisable (its pendulum pole is unstable but controllable).
  EXPECT_TRUE(is_stabilizable(test::qube_discrete_model()));
}

// A negative QP cap is refused at construction, naming the setting; 0 is the automatic cap.
TEST(HostileMpc, NegativeIterationCapIsRefusedAtConstruction) {
  auto s = qube_paper_mpc_settings<double>();
  s.max_iterations = -1;
  try {
    PaperMpc mpc(test::qube_discrete_model(), s);
    FAIL() << "a negative max_iterations was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_iterations"), std::string::npos) << e.what();
  }
  s.max_iterations = 0;
  const auto mpc = std::make_unique<PaperMpc>(test::qube_discrete_model(), s);
  EXPECT_EQ(mpc->solver().iteration_cap(), 10 * (PaperMpc::kVariables + PaperMpc::kRows));
}

// CondensedQp::referenced_state(c) outside [0, referenced_states()) reads nothing: -1.
TEST(HostileMpc, ReferencedStateIndexOutOfRangeIsMinusOne) {
  auto p = hostile_pair();
  const auto& problem = p.mpc->problem();
  ASSERT_EQ(problem.referenced_states(), 2);  // theta and alpha carry weight (Q = diag(5, 5, 0, 0))
  EXPECT_EQ(problem.referenced_state(0), 0);
  EXPECT_EQ(problem.referenced_state(1), 1);
  for (const int c : {2, 3, 4, -1, 1000}) EXPECT_EQ(problem.referenced_state(c), -1) << c;
}

}  // namespace
}  // namespace rlmpc
