// Every injected fault stops the loop in the step where it appears, with 0 V written in that
// same step, the amplifier disabled and the matching StopReason.
#include <gtest/gtest.h>

#include <numbers>

#include "rlmpc/io/fault_injection.hpp"
#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "test_policies.hpp"

namespace rlmpc {
namespace {

using Plant = SimulatedQube<double>;
using State = Plant::State;
using Lqr = test::LqrPolicy<double>;
using test::kTs;
constexpr int kFaultStep = 50;
constexpr double kFaultStart = kFaultStep * kTs - kTs / 2;  // first read in the window: step 50

struct FaultCase {
  FaultEvent<double> event;
  StopReason expected;
};

class InjectedFault : public ::testing::TestWithParam<FaultCase> {};

TEST_P(InjectedFault, StopsInTheSameStepWithZeroVolts) {
  const FaultCase& c = GetParam();
  SimulatedQubeSettings<double> settings;
  settings.encoder_resolution = kQubeEncoderResolution<double>;
  settings.faults.add(c.event);
  Plant plant(settings);
  plant.reset(State(0.0, 0.05, 0.0, 0.0));
  Lqr lqr;
  FixedRateLoop<Lqr> loop;
  double last_nonzero_command = 0;
  const auto result = loop.run(plant, lqr, SineReference<double>{0.3}, 2.0, [&](const StepRecord<double>& r) {
    if (r.voltage != 0) last_nonzero_command = r.voltage;
  });
  EXPECT_EQ(result.reason, c.expected) << to_string(c.event.kind) << ": got " << to_string(result.reason);
  EXPECT_EQ(result.stop_step, kFaultStep);
  EXPECT_EQ(result.steps, kFaultStep);
  EXPECT_NE(last_nonzero_command, 0.0);  // the loop was really driving before the fault
  // 0 V was the last command, written within the faulty step (simulated time stands still
  // within a step except for an injected overrun).
  EXPECT_EQ(plant.last_command(), 0.0);
  const double overrun = c.event.kind == FaultKind::ClockOverrun ? c.event.magnitude : 0.0;
  EXPECT_NEAR(plant.last_command_time(), kFaultStep * kTs + overrun, 1e-9);
  EXPECT_FALSE(plant.amplifier_enabled());
  EXPECT_FALSE(plant.drive_active());  // even a stuck DAC no longer drives the motor
}

FaultEvent<double> fault(FaultKind kind, double magnitude = 0,
                         EncoderChannel channel = EncoderChannel::Arm) {
  FaultEvent<double> e;
  e.kind = kind;
  e.start = kFaultStart;
  e.magnitude = magnitude;
  e.channel = channel;
  return e;
}

INSTANTIATE_TEST_SUITE_P(
    AllFaults, InjectedFault,
    ::testing::Values(
        FaultCase{fault(FaultKind::MissedRead), StopReason::MissedMeasurement},
        FaultCase{fault(FaultKind::StaleRead), StopReason::StaleMeasurement},
        FaultCase{fault(FaultKind::NanReading, 0, EncoderChannel::Pendulum), StopReason::InvalidMeasurement},
        FaultCase{fault(FaultKind::NanReading, 0, EncoderChannel::Arm), StopReason::InvalidMeasurement},
        // 512 counts (a quarter turn) lost on the arm encoder: far from any hard constraint
        FaultCase{fault(FaultKind::EncoderGlitch, 512 * kQubeEncoderResolution<double>), StopReason::EncoderGlitch},
        FaultCase{fault(FaultKind::EncoderGlitch, -0.6, EncoderChannel::Pendulum), StopReason::EncoderGlitch},
        FaultCase{fault(FaultKind::StuckActuator), StopReason::ActuatorFault},
        FaultCase{fault(FaultKind::ClockOverrun, 0.015), StopReason::DeadlineMisses}));

// Deadline misses are tolerated up to max_deadline_misses: three single late steps (8 ms of
// overrun against a 5 ms deadline) stop a loop that allows two, not one that allows three.
TEST(FaultInjection, DeadlineMissesBeyondTheAllowedCountStopTheLoop) {
  for (const int allowed : {2, 3}) {
    SimulatedQubeSettings<double> settings;
    for (const int step : {50, 100, 150}) {
      FaultEvent<double> e;
      e.kind = FaultKind::ClockOverrun;
      e.start = step * kTs - kTs / 2;
      e.end = step * kTs + kTs / 2;
      e.magnitude = 0.008;
      settings.faults.add(e);
    }
    Plant plant(settings);
    plant.reset(State(0.0, 0.05, 0.0, 0.0));
    Lqr lqr;
    LoopSettings<double> loop_settings;
    loop_settings.deadline = 0.005;
    loop_settings.max_deadline_misses = allowed;
    FixedRateLoop<Lqr> loop(loop_settings);
    const auto result = loop.run(plant, lqr, ConstantReference<double>{}, 2.0);
    EXPECT_EQ(result.timing.deadline_misses, 3);
    EXPECT_NEAR(result.timing.compute_max, 0.008, 1e-9);
    if (allowed == 2) {
      EXPECT_EQ(result.reason, StopReason::DeadlineMisses);
      EXPECT_EQ(result.stop_step, 150);
      EXPECT_EQ(plant.last_command(), 0.0);
      EXPECT_NEAR(plant.last_command_time(), 1.508, 1e-9);
    } else {
      EXPECT_EQ(result.reason, StopReason::Completed);
      EXPECT_EQ(result.steps, 200);
    }
  }
}

TEST(FaultInjection, ScheduleHoldsAtMostItsCapacity) {
  FaultSchedule<double> schedule;
  for (int i = 0; i < FaultSchedule<double>::kCapacity; ++i) schedule.add({});
  EXPECT_THROW(schedule.add({}), std::length_error);
}

}  // namespace
}  // namespace rlmpc
