// Closed-loop simulator: J_ac against closed forms, the log against an independent recursion,
// failed actions replaced by 0, disturbances, and the RK4 plant wrapper.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "rlmpc/eval/closed_loop.hpp"
#include "rlmpc/eval/plant.hpp"
#include "rlmpc/model/lti_model.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "test_policies.hpp"

namespace rlmpc {
namespace {

TEST(ClosedLoop, ConstantErrorGivesTheStageCost) {
  // x = [a, b, 0, 0] never moves, u = c, reference r: J_ac = 5 (a - r)^2 + 5 b^2 + 0.5 c^2.
  const double a = 0.3, b = -0.2, c = 1.5, r = -0.4;
  test::FeedbackPolicy<4> policy;
  policy.offset = c;
  for (auto [ts_window, tf_window] : {std::pair{0.0, 7.0}, std::pair{2.0, 5.0}}) {
    ClosedLoopSettings<double> s;
    s.steps = 700;
    s.cost_window_start = ts_window;
    s.cost_window_end = tf_window;
    ClosedLoopSimulator<4, 1> sim(s);
    const auto result = sim.run(test::StaticPlant<4>{}, policy, ConstantReference<double>{r},
                                Eigen::Vector4d(a, b, 0, 0));
    const double expected = 5 * (a - r) * (a - r) + 5 * b * b + 0.5 * c * c;
    EXPECT_NEAR(result.average_cost, expected, 1e-12);
    EXPECT_EQ(result.cost_samples, static_cast<int>(std::lround((tf_window - ts_window) / 0.01)));
    EXPECT_NEAR(result.paper_scale_cost, expected / 0.01, 1e-9);
    EXPECT_EQ(result.failed_steps, 0);
  }
}

TEST(ClosedLoop, SineErrorOverAFullPeriod) {
  // x = 0, reference sin(t), M samples over one period: sum sin^2(2 pi k / M) = M / 2, so
  // J_ac = 5 * (M / 2) * Ts / (2 pi) = 2.5 exactly.
  const int m = 628;
  ClosedLoopSettings<double> s;
  s.sample_time = 2 * std::numbers::pi / m;
  s.steps = m;
  s.cost_window_start = 0;
  s.cost_window_end = 2 * std::numbers::pi;
  ClosedLoopSimulator<4, 1> sim(s);
  test::FeedbackPolicy<4> policy;
  const auto result =
      sim.run(test::StaticPlant<4>{}, policy, SineReference<double>{}, Eigen::Vector4d::Zero());
  EXPECT_EQ(result.cost_samples, m);
  EXPECT_NEAR(result.average_cost, 2.5, 1e-12);
}

TEST(ClosedLoop, LogMatchesTheRecursion) {
  DiscreteLtiModel<2, 1> plant;
  plant.A << 1.0, 0.1, 0.0, 1.0;
  plant.B << 0.005, 0.1;
  plant.sample_time = 0.1;
  test::FeedbackPolicy<2> policy;
  policy.gain << 2.0, 3.0;
  policy.fail_every = 7;
  ClosedLoopSettings<double> s;
  s.sample_time = 0.1;
  s.steps = 40;
  s.cost_window_end = 4.0;
  ClosedLoopSimulator<2, 1> sim(s);
  const Eigen::Vector2d x0(1.0, -0.5);
  const auto result = sim.run(plant, policy, SineReference<double>{}, x0);
  EXPECT_EQ(policy.resets, 1);
  EXPECT_EQ(result.failed_steps, 40 / 7);
  EXPECT_EQ(result.first_failure, PolicyStatus::SolverFailure);
  Eigen::Vector2d x = x0;
  double sum = 0;
  for (int k = 0; k < 40; ++k) {
    const bool failed = (k + 1) % 7 == 0;
    const double u = failed ? 0.0 : -policy.gain.dot(x);
    EXPECT_DOUBLE_EQ(sim.log().time(k), k * 0.1);
    EXPECT_NEAR((sim.log().state.col(k) - x).norm(), 0.0, 1e-12);
    EXPECT_NEAR(sim.log().input(0, k), u, 1e-12);
    EXPECT_DOUBLE_EQ(sim.log().reference(k), std::sin(k * 0.1));
    EXPECT_EQ(sim.log().status[k], failed ? PolicyStatus::SolverFailure : PolicyStatus::Ok);
    const double e = x(0) - std::sin(k * 0.1);
    sum += 5 * e * e + 5 * x(1) * x(1) + 0.5 * u * u;
    x = plant.A * x + plant.B * u;
  }
  EXPECT_NEAR((sim.log().state.col(40) - x).norm(), 0.0, 1e-12);
  EXPECT_NEAR(result.average_cost, sum * 0.1 / 4.0, 1e-12);
}

TEST(ClosedLoop, DisturbanceKicksTheState) {
  ClosedLoopSettings<double> s;
  s.steps = 300;
  s.cost_window_end = 3.0;
  ClosedLoopSimulator<4, 1> sim(s);
  test::FeedbackPolicy<4> policy;
  auto kick = [](int k, double /*t*/, Eigen::Vector4d& x) {
    if (k > 0 && k % 100 == 0) x(3) += (k / 100) % 2 == 1 ? 8.0 : -8.0;
  };
  sim.run(test::StaticPlant<4>{}, policy, ConstantReference<double>{}, Eigen::Vector4d::Zero(),
          kick);
  EXPECT_EQ(sim.log().state(3, 100), 0.0);   // recorded before the kick
  EXPECT_EQ(sim.log().state(3, 101), 8.0);   // the static plant keeps it
  EXPECT_EQ(sim.log().state(3, 201), 0.0);   // and the next kick takes it back
}

TEST(RungeKuttaPlant, IsOneRk4PeriodWithSubsteps) {
  const QubeServo2<double> qube;
  const RungeKuttaPlant plant(qube, 0.01, 10);
  static_assert(Plant<RungeKuttaPlant<QubeServo2<double>>>);
  static_assert(Plant<DiscreteLtiModel<4, 1, double>>);
  const Eigen::Vector4d x(0.1, 0.2, -0.3, 0.4);
  const Eigen::Matrix<double, 1, 1> u(2.0);
  EXPECT_EQ(plant.next(x, u), rk4_integrate(qube, x, u, 0.01, 10));
}

TEST(ClosedLoopSimulator, RejectsBadSettings) {
  ClosedLoopSettings<double> s;
  s.steps = 0;
  EXPECT_THROW((ClosedLoopSimulator<4, 1>(s)), std::invalid_argument);
  s = {};
  s.cost_window_end = s.cost_window_start;
  EXPECT_THROW((ClosedLoopSimulator<4, 1>(s)), std::invalid_argument);
  s = {};
  s.tracked_state = 4;
  EXPECT_THROW((ClosedLoopSimulator<4, 1>(s)), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
