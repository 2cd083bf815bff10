// Hostile durations and settings for the fixed-rate loop (docs/reliability.md): every bad
// duration runs nothing and leaves 0 V with the amplifier off, every bad setting is refused at
// construction with a message naming it, and a run's result says whether its J_ac window was
// covered.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/loop_clock.hpp"
#include "rlmpc/io/software_watchdog.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "test_policies.hpp"

namespace rlmpc {
namespace {

using HostilePlant = SimulatedQube<double>;
using HostileLqr = test::LqrPolicy<double>;
using HostileLoop = FixedRateLoop<HostileLqr>;

constexpr double kHostileNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kHostileInf = std::numeric_limits<double>::infinity();

TEST(HostileFixedRateLoop, EveryBadDurationRunsNothingAndLeavesZeroVolts) {
  HostileLoop loop;
  for (const double duration : {kHostileNan, kHostileInf, -kHostileInf, -1.0, -1e-3, 3e7, 1e8, 1e300}) {
    HostilePlant plant;
    plant.reset(HostilePlant::State(0.0, 0.05, 0.0, 0.0));
    ASSERT_EQ(plant.write_voltage(3.0), IoStatus::Ok);  // a live command before the run
    ASSERT_EQ(plant.last_command(), 3.0);
    HostileLqr lqr;
    const auto r = loop.run(plant, lqr, ConstantReference<double>{}, duration);
    EXPECT_EQ(r.reason, StopReason::InvalidDuration) << duration;
    EXPECT_STREQ(to_string(r.reason), "invalid duration");
    EXPECT_EQ(r.steps, 0) << duration;
    EXPECT_EQ(plant.last_command(), 0.0) << duration;
    EXPECT_FALSE(plant.amplifier_enabled()) << duration;
    EXPECT_FALSE(r.cost_window_covered) << duration;
    EXPECT_EQ(r.average_cost, 0.0) << duration;
  }
}

TEST(HostileFixedRateLoop, StepCountIsBoundedByMaxRunSteps) {
  LoopSettings<double> s;
  s.max_run_steps = 100;
  HostileLoop loop(s);
  HostilePlant plant;
  HostileLqr lqr;
  EXPECT_EQ(loop.run(plant, lqr, ConstantReference<double>{}, 1.0).steps, 100);  // 100 samples
  const auto r = loop.run(plant, lqr, ConstantReference<double>{}, 1.01);       // 101 samples
  EXPECT_EQ(r.reason, StopReason::InvalidDuration);
  EXPECT_EQ(r.steps, 0);
  EXPECT_EQ(plant.last_command(), 0.0);
  // The longest default run still fits LoopResult::steps (an int): 2^31 - 1 samples.
  EXPECT_EQ(LoopSettings<double>{}.max_run_steps, 2147483647LL);
  // A zero duration is a valid empty run, and says that the J_ac window was not reached.
  const auto empty = HostileLoop{}.run(plant, lqr, ConstantReference<double>{}, 0.0);
  EXPECT_EQ(empty.reason, StopReason::Completed);
  EXPECT_EQ(empty.steps, 0);
  EXPECT_FALSE(empty.cost_window_covered);
}

TEST(HostileFixedRateLoop, EveryBadSettingIsRefusedAtConstruction) {
  using Mutation = std::pair<const char*, std::function<void(LoopSettings<double>&)>>;
  const std::vector<Mutation> bad = {
      {"sample_time", [](auto& s) { s.sample_time = kHostileNan; }},
      {"sample_time", [](auto& s) { s.sample_time = kHostileInf; }},
      {"sample_time", [](auto& s) { s.sample_time = -0.01; }},
      {"sample_time", [](auto& s) { s.sample_time = 0.0; }},
      {"sample_time", [](auto& s) { s.sample_time = 2.0; s.deadline = 2.0; }},
      {"deadline", [](auto& s) { s.deadline = kHostileNan; }},
      {"deadline", [](auto& s) { s.deadline = kHostileInf; }},
      {"deadline", [](auto& s) { s.deadline = 0.0; }},
      {"deadline", [](auto& s) { s.deadline = 0.02; }},  // beyond Ts
      {"max_deadline_misses", [](auto& s) { s.max_deadline_misses = -1; }},
      {"theta_limit", [](auto& s) { s.theta_limit = kHostileInf; }},
      {"theta_limit", [](auto& s) { s.theta_limit = kHostileNan; }},
      {"theta_limit", [](auto& s) { s.theta_limit = 0.0; }},
      {"alpha_limit", [](auto& s) { s.alpha_limit = kHostileInf; }},
      {"alpha_limit", [](auto& s) { s.alpha_limit = 4.0; }},  // beyond pi: never fires
      {"alpha_limit", [](auto& s) { s.alpha_limit = -0.5; }},
      {"max_angle_step", [](auto& s) { s.max_angle_step = kHostileInf; }},
      {"voltage_limit", [](auto& s) { s.voltage_limit = kHostileInf; }},
      {"voltage_limit", [](auto& s) { s.voltage_limit = kHostileNan; }},
      {"voltage_limit", [](auto& s) { s.voltage_limit = -15.0; }},
      {"cost window", [](auto& s) { s.cost_window_start = kHostileNan; }},
      {"cost window", [](auto& s) { s.cost_window_end = kHostileInf; }},
      {"cost window", [](auto& s) { s.cost_window_start = -1.0; }},
      {"cost window", [](auto& s) { s.cost_window_end = s.cost_window_start; }},
      {"max_recorded_steps", [](auto& s) { s.max_recorded_steps = 0; }},
      {"max_recorded_steps", [](auto& s) { s.max_recorded_steps = 20'000'000; }},
      {"max_run_steps", [](auto& s) { s.max_run_steps = 0; }},
      {"max_run_steps", [](auto& s) { s.max_run_steps = 1LL << 40; }},
      {"AverageCost", [](auto& s) { s.cost_window_end = 1e300; }},  // 1e302 samples
      {"AverageCost", [](auto& s) { s.cost_weights.tracking = kHostileNan; }},
      {"AverageCost", [](auto& s) { s.cost_weights.input = -0.5; }},
      {"cost_weights.tracked_state", [](auto& s) { s.cost_weights.tracked_state = 4; }},
      {"cost_weights.tracked_state", [](auto& s) { s.cost_weights.tracked_state = -1; }},
      {"cost_weights.regulated_state", [](auto& s) { s.cost_weights.regulated_state = 4; }},
      {"DerivativeFilter", [](auto& s) { s.estimator.damping = kHostileInf; }},
      {"DerivativeFilter", [](auto& s) { s.estimator.bandwidth = kHostileInf; }},
      {"DerivativeFilter", [](auto& s) { s.estimator.sample_time = kHostileNan; }},
  };
  for (const auto& [name, mutate] : bad) {
    LoopSettings<double> s;
    mutate(s);
    try {
      HostileLoop loop(s);
      ADD_FAILURE() << name << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << name << ": " << e.what();
    }
  }
  EXPECT_NO_THROW(HostileLoop{LoopSettings<double>{}});
}

// Window [7, 14) s: a run that ends before it has J_ac = 0 and says so; one that ends inside it
// has a partial J_ac and says so; a run that stops on a fault inside it too; only a full run
// covers it.
TEST(HostileFixedRateLoop, ResultSaysWhetherTheJacWindowWasCovered) {
  HostileLoop loop;
  HostileLqr lqr;
  const SineReference<double> reference{0.5};
  HostilePlant short_plant;
  const auto before = loop.run(short_plant, lqr, reference, 5.0);
  EXPECT_EQ(before.reason, StopReason::Completed);
  EXPECT_EQ(before.average_cost, 0.0);
  EXPECT_EQ(before.cost_samples, 0);
  EXPECT_FALSE(before.cost_window_covered);
  HostilePlant partial_plant;
  const auto partial = loop.run(partial_plant, lqr, reference, 10.0);
  EXPECT_EQ(partial.cost_samples, 300);
  EXPECT_GT(partial.average_cost, 0.0);
  EXPECT_FALSE(partial.cost_window_covered);
  HostilePlant full_plant;
  const auto full = loop.run(full_plant, lqr, reference, 14.0);
  EXPECT_EQ(full.cost_samples, 700);
  EXPECT_TRUE(full.cost_window_covered);

  test::FaultyPolicy<HostileLqr> faulty;
  faulty.bad_step = 900;
  faulty.status = PolicyStatus::SolverFailure;
  FixedRateLoop<test::FaultyPolicy<HostileLqr>> faulty_loop;
  HostilePlant faulty_plant;
  const auto stopped = faulty_loop.run(faulty_plant, faulty, reference, 14.0);
  EXPECT_EQ(stopped.reason, StopReason::PolicyError);
  EXPECT_EQ(faulty_plant.last_command(), 0.0);
  EXPECT_EQ(stopped.cost_samples, 200);
  EXPECT_FALSE(stopped.cost_window_covered);
}

TEST(HostileSimulatedQube, FaultCountOutsideTheScheduleIsRefused) {
  for (const int count : {-1, FaultSchedule<double>::kCapacity + 1, 1000}) {
    SimulatedQubeSettings<double> s;
    s.faults.count = count;
    EXPECT_THROW(HostilePlant{s}, std::invalid_argument) << count;
  }
  SimulatedQubeSettings<double> s;
  s.sample_time = kHostileInf;
  EXPECT_THROW(HostilePlant{s}, std::invalid_argument);
  s = {};
  s.amplifier_limit = kHostileInf;
  EXPECT_THROW(HostilePlant{s}, std::invalid_argument);
}

TEST(HostileSoftwareWatchdog, ZeroOrNegativeTimeoutIsRefusedBeforeTheThreadStarts) {
  SimulatedQube<double, SteadyClock> plant;
  EXPECT_THROW(plant.start_watchdog(std::chrono::nanoseconds(0)), std::invalid_argument);
  EXPECT_THROW(plant.start_watchdog(std::chrono::milliseconds(-5)), std::invalid_argument);
  EXPECT_THROW(SoftwareWatchdog(std::chrono::milliseconds(10), nullptr), std::invalid_argument);
  EXPECT_FALSE(plant.watchdog_expired());
}

}  // namespace
}  // namespace rlmpc
