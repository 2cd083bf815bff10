// The fixed-rate loop on the simulated plant with an LQR: schedule, observer, J_ac against an
// independent sum over the true states, the safety rules for constraints and policy errors,
// real-time pacing and the watchdog for a policy that does not return.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "test_policies.hpp"

namespace rlmpc {
namespace {

using Plant = SimulatedQube<double>;
using State = Plant::State;
using Lqr = test::LqrPolicy<double>;
using Loop = FixedRateLoop<Lqr>;
using test::kTs;

static_assert(Policy<Lqr> && Policy<test::FaultyPolicy<Lqr>>);

TEST(FixedRateLoop, RunsTheScheduleAndAccumulatesJacFromTheSamples) {
  Plant plant;
  Lqr lqr;
  Loop loop;
  const SineReference<double> reference{0.5};
  std::vector<StepRecord<double>> records;
  double independent_sum = 0;
  int last_reset = lqr.resets;
  const auto result = loop.run(plant, lqr, reference, 14.0, [&](const StepRecord<double>& r) {
    records.push_back(r);
    EXPECT_EQ(plant.last_command(), r.voltage);  // what the policy said was written
    const State& x = plant.true_state();  // nominal plant: exact angles
    if (r.time >= 7.0 - kTs / 2 && r.time < 14.0 - kTs / 2) {
      const double e = x(0) - 0.5 * std::sin(r.time);
      independent_sum += 5 * e * e + 5 * x(1) * x(1) + 0.5 * r.voltage * r.voltage;
    }
  });
  EXPECT_EQ(lqr.resets, last_reset + 1);
  EXPECT_EQ(result.reason, StopReason::Completed);
  EXPECT_EQ(result.steps, 1400);
  EXPECT_EQ(result.stop_step, -1);
  ASSERT_EQ(records.size(), 1400u);
  for (int k = 0; k < 1400; k += 97) {
    EXPECT_NEAR(records[static_cast<std::size_t>(k)].measurement.timestamp, k * kTs, 1e-9);
    EXPECT_NEAR(records[static_cast<std::size_t>(k)].reference, 0.5 * std::sin(k * kTs), 1e-12);
  }
  EXPECT_EQ(result.timing.deadline_misses, 0);
  EXPECT_EQ(result.timing.compute_max, 0.0);  // simulated time does not pass while computing
  EXPECT_NEAR(result.average_cost, independent_sum * kTs / 7.0, 1e-9 * independent_sum);
  EXPECT_GT(result.average_cost, 0.0);
  EXPECT_LT(result.max_abs_alpha, 0.4);
  // Completed runs end with 0 V and the amplifier off too.
  EXPECT_EQ(plant.last_command(), 0.0);
  EXPECT_FALSE(plant.amplifier_enabled());
}

TEST(FixedRateLoop, StopsAtTheFirstSampleBeyondAHardConstraint) {
  SimulatedQubeSettings<double> settings;
  Plant plant(settings);
  plant.reset(State(0.0, 0.3, 0.0, 0.0));
  test::FaultyPolicy<Lqr> falling;  // LQR switched off: the pendulum falls
  falling.inner.gain.setZero();
  Loop::Result result;
  FixedRateLoop<test::FaultyPolicy<Lqr>> loop;
  double last_alpha = 0;
  result = loop.run(plant, falling, ConstantReference<double>{}, 5.0,
                    [&](const StepRecord<double>& r) { last_alpha = r.measurement.alpha; });
  EXPECT_EQ(result.reason, StopReason::HardConstraint);
  EXPECT_GT(result.stop_step, 0);
  EXPECT_LT(std::abs(last_alpha), 0.5);             // the step before was still inside
  EXPECT_GE(std::abs(plant.true_state()(1)), 0.5);  // the stopping step was outside
  EXPECT_EQ(plant.last_command(), 0.0);
  EXPECT_DOUBLE_EQ(plant.last_command_time(), result.stop_step * kTs);
  EXPECT_FALSE(plant.amplifier_enabled());

  plant.reset(State(-2.05, 0.0, 0.0, 0.0));
  Lqr lqr;
  Loop plain;
  result = plain.run(plant, lqr, ConstantReference<double>{}, 1.0);
  EXPECT_EQ(result.reason, StopReason::HardConstraint);
  EXPECT_EQ(result.stop_step, 0);
  EXPECT_EQ(result.steps, 0);
}

TEST(FixedRateLoop, StopsOnAPolicyErrorStatusOrANonFiniteCommand) {
  for (const bool nan : {false, true}) {
    Plant plant;
    plant.reset(State(0.0, 0.05, 0.0, 0.0));
    test::FaultyPolicy<Lqr> policy;
    policy.bad_step = 25;
    policy.status = nan ? PolicyStatus::Ok : PolicyStatus::SolverFailure;
    policy.return_nan = nan;
    FixedRateLoop<test::FaultyPolicy<Lqr>> loop;
    const auto result = loop.run(plant, policy, ConstantReference<double>{}, 2.0);
    EXPECT_EQ(result.reason, StopReason::PolicyError);
    EXPECT_EQ(result.stop_step, 25);
    EXPECT_EQ(result.steps, 25);
    EXPECT_EQ(result.policy_status, nan ? PolicyStatus::Ok : PolicyStatus::SolverFailure);
    EXPECT_EQ(plant.last_command(), 0.0);
    EXPECT_DOUBLE_EQ(plant.last_command_time(), 25 * kTs);
    EXPECT_FALSE(plant.amplifier_enabled());
  }
}

TEST(FixedRateLoop, ClampsCommandsToTheVoltageLimit) {
  Plant plant;
  plant.reset(State(0.0, 0.2, 0.0, 0.0));  // LQR asks for more than 2 V here
  Lqr lqr;
  LoopSettings<double> settings;
  settings.voltage_limit = 2.0;
  Loop loop(settings);
  double largest = 0;
  loop.run(plant, lqr, ConstantReference<double>{}, 0.2,
           [&](const StepRecord<double>& r) { largest = std::max(largest, std::abs(r.voltage)); });
  EXPECT_EQ(largest, 2.0);
}

TEST(FixedRateLoop, RejectsBadSettings) {
  LoopSettings<double> s;
  s.sample_time = 0;
  EXPECT_THROW(Loop{s}, std::invalid_argument);
  s = {};
  s.max_deadline_misses = -1;
  EXPECT_THROW(Loop{s}, std::invalid_argument);
  s = {};
  s.cost_window_end = s.cost_window_start;
  EXPECT_THROW(Loop{s}, std::invalid_argument);
}

TEST(FixedRateLoop, FloatPolicyOnAFloatPlant) {
  SimulatedQube<float> plant;
  plant.reset(SimulatedQube<float>::State(0.0f, 0.05f, 0.0f, 0.0f));
  test::LqrPolicy<float> lqr;
  FixedRateLoop<test::LqrPolicy<float>> loop;
  const auto result = loop.run(plant, lqr, SineReference<float>{0.5f}, 10.0);
  EXPECT_EQ(result.reason, StopReason::Completed);
  EXPECT_LT(result.max_abs_alpha, 0.4f);
}

// Real time: the loop sleeps until each sample time.
TEST(FixedRateLoop, RealTimePacingTakesTheRequestedDuration) {
  SimulatedQube<double, SteadyClock> plant;
  plant.reset(State(0.0, 0.02, 0.0, 0.0));
  Lqr lqr;
  LoopSettings<double> settings;
  settings.max_deadline_misses = 1000;  // shared machine: timing is reported, not asserted
  Loop loop(settings);
  const double start = plant.now();
  const auto result = loop.run(plant, lqr, ConstantReference<double>{}, 0.3);
  const double elapsed = plant.now() - start;
  EXPECT_EQ(result.reason, StopReason::Completed);
  EXPECT_EQ(result.steps, 30);
  EXPECT_GE(elapsed, 0.29);
  EXPECT_GT(result.timing.compute_max, 0.0);
  EXPECT_GE(result.timing.jitter_median, 0.0);
}

// A policy that blocks for 300 ms at step 5: the plant's watchdog (40 ms) cuts the drive while
// the loop is stuck, and the loop stops with Watchdog as soon as the policy returns.
TEST(FixedRateLoop, WatchdogCutsTheDriveWhileThePolicyHangs) {
  SimulatedQube<double, SteadyClock> plant;
  plant.start_watchdog(std::chrono::milliseconds(40));
  plant.reset(State(0.0, 0.02, 0.0, 0.0));
  test::FaultyPolicy<Lqr> hanging;
  hanging.bad_step = 5;
  hanging.block = std::chrono::milliseconds(300);
  LoopSettings<double> settings;
  settings.max_deadline_misses = 1000;
  FixedRateLoop<test::FaultyPolicy<Lqr>> loop(settings);
  const double t0 = plant.now();
  const auto result = loop.run(plant, hanging, ConstantReference<double>{}, 1.0);
  EXPECT_EQ(result.reason, StopReason::Watchdog);
  EXPECT_EQ(result.stop_step, 5);
  EXPECT_TRUE(plant.watchdog_expired());
  EXPECT_FALSE(plant.drive_active());
  // The drive was cut while the policy still hung (it returned >= 300 ms after step 5 began).
  EXPECT_GT(result.stop_time, 5 * kTs + 0.3);
  EXPECT_LT(plant.watchdog_expiry_time() - t0, 5 * kTs + 0.3);
  plant.reset(State::Zero());
  EXPECT_FALSE(plant.watchdog_expired());
  EXPECT_TRUE(plant.drive_active());
}

}  // namespace
}  // namespace rlmpc
