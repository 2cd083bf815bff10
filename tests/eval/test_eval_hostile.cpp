// Hostile settings for the evaluator (docs/reliability.md): a J_ac window the run never
// reaches is reported as not covered, non-finite settings and out-of-range indices are refused
// at set-up, a stage cost never reads outside the state, and write_csv refuses a log whose
// step count exceeds its storage.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "rlmpc/eval/average_cost.hpp"
#include "rlmpc/eval/closed_loop.hpp"
#include "rlmpc/eval/csv_log.hpp"
#include "test_policies.hpp"

namespace rlmpc {
namespace {

constexpr double kEvalNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kEvalInf = std::numeric_limits<double>::infinity();

TEST(HostileClosedLoop, WindowBeyondTheRunIsReportedAsNotCovered) {
  test::FeedbackPolicy<4> policy;
  policy.offset = 1.0;
  ClosedLoopSettings<double> s;
  s.steps = 300;  // 3 s
  s.cost_window_start = 7.0;
  s.cost_window_end = 14.0;
  ClosedLoopSimulator<4, 1> never(s);
  const auto r = never.run(test::StaticPlant<4>{}, policy, ConstantReference<double>{}, Eigen::Vector4d::Zero());
  EXPECT_EQ(r.average_cost, 0.0);
  EXPECT_EQ(r.cost_samples, 0);
  EXPECT_FALSE(r.cost_window_covered);
  s.steps = 1000;  // 10 s: part of the window
  ClosedLoopSimulator<4, 1> part(s);
  const auto p = part.run(test::StaticPlant<4>{}, policy, ConstantReference<double>{}, Eigen::Vector4d::Zero());
  EXPECT_EQ(p.cost_samples, 300);
  EXPECT_FALSE(p.cost_window_covered);
  s.steps = 1400;
  ClosedLoopSimulator<4, 1> whole(s);
  const auto w = whole.run(test::StaticPlant<4>{}, policy, ConstantReference<double>{}, Eigen::Vector4d::Zero());
  EXPECT_EQ(w.cost_samples, 700);
  EXPECT_TRUE(w.cost_window_covered);
}

TEST(HostileClosedLoop, NonFiniteSettingsAndBadIndicesAreRefused) {
  const auto refused = [](void (*mutate)(ClosedLoopSettings<double>&)) {
    ClosedLoopSettings<double> s;
    mutate(s);
    EXPECT_THROW((ClosedLoopSimulator<4, 1>(s)), std::invalid_argument);
  };
  refused([](auto& s) { s.sample_time = kEvalNan; });
  refused([](auto& s) { s.sample_time = kEvalInf; });
  refused([](auto& s) { s.cost_window_start = kEvalNan; });
  refused([](auto& s) { s.cost_window_end = kEvalInf; });
  refused([](auto& s) { s.steps = 0; });
  refused([](auto& s) { s.steps = 2'000'000'000; });  // ~200 GB of log
  refused([](auto& s) { s.tracked_state = 4; });
  refused([](auto& s) { s.weights.tracked_state = 4; });
  refused([](auto& s) { s.weights.regulated_state = -1; });
  refused([](auto& s) { s.weights.tracking = kEvalInf; });
  refused([](auto& s) { s.weights.input = -0.5; });
  EXPECT_NO_THROW((ClosedLoopSimulator<4, 1>(ClosedLoopSettings<double>{})));
}

TEST(HostileAverageCost, BadWindowsAndIndicesAreRefusedAndNothingIsReadOutOfBounds) {
  EXPECT_THROW((void)AverageCost<double>(kEvalNan, 1.0, 0.01), std::invalid_argument);
  EXPECT_THROW((void)AverageCost<double>(0.0, kEvalInf, 0.01), std::invalid_argument);
  EXPECT_THROW((void)AverageCost<double>(1.0, 1.0, 0.01), std::invalid_argument);
  EXPECT_THROW((void)AverageCost<double>(0.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW((void)AverageCost<double>(0.0, 1.0, kEvalInf), std::invalid_argument);
  EXPECT_THROW((void)AverageCost<double>(0.0, 1e300, 0.01), std::invalid_argument);
  StageCostWeights<double> w;
  w.tracked_state = -2;
  EXPECT_THROW((void)AverageCost<double>(0.0, 1.0, 0.01, w), std::invalid_argument);
  // An index beyond x: stage_cost reads nothing and returns NaN.
  w = {};
  w.regulated_state = 4;
  const Eigen::Vector4d x(1.0, 2.0, 3.0, 4.0);
  const Eigen::Matrix<double, 1, 1> u(1.0);
  EXPECT_TRUE(std::isnan(stage_cost(x, u, 0.0, w)));
  w = {};
  EXPECT_FALSE(std::isnan(stage_cost(x, u, 0.0, w)));
  EXPECT_TRUE(std::isnan(stage_cost(x, Eigen::VectorXd(0), 0.0, w)));
  // The window's sample count and coverage.
  AverageCost<double> cost(7.0, 14.0, 0.01);
  EXPECT_EQ(cost.window_samples(), 700);
  EXPECT_FALSE(cost.covered());
  for (int k = 0; k < 1400; ++k) cost.add(k * 0.01, x, u, 0.0);
  EXPECT_TRUE(cost.covered());
}

TEST(HostileCsvLog, StepCountBeyondTheStorageIsRefused) {
  ClosedLoopLog<4, 1> log;
  log.reserve(10);
  log.steps = 11;
  const auto path = std::filesystem::temp_directory_path() / "rlmpc_hostile_log.csv";
  std::filesystem::remove(path);
  EXPECT_THROW(write_csv(log, path), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path));  // refused before opening the file
  log.steps = -1;
  EXPECT_THROW(write_csv(log, path), std::invalid_argument);
  log.status.resize(5);  // a resized member
  log.steps = 8;
  EXPECT_THROW(write_csv(log, path), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
