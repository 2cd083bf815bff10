// The loop's hot path allocates nothing: a full run (lab profile with delay, quantization,
// friction and noise, LQR policy, estimator, J_ac, observer) and a run stopped by a fault,
// inside ScopedNoAllocation (every call of the C allocator counted); the same for the generic
// instantiation on the double integrator (SimulatedLtiPlant, MeasuredPositionsShape).
#include <gtest/gtest.h>

#include "support/allocation_counter.hpp"

#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/io/state_estimator.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "test_double_integrator.hpp"
#include "test_policies.hpp"

namespace rlmpc {
namespace {

using Lqr = test::LqrPolicy<double>;

TEST(LoopAllocation, AFullRunAllocatesNothing) {
  auto settings = lab_profile<double>();
  settings.measurement_noise = 1e-4;
  SimulatedQube<double> plant(settings);
  Lqr lqr;
  FixedRateLoop<Lqr> loop;
  int observed = 0;
  LoopResult<double> result;
  {
    const test::ScopedNoAllocation guard;
    result = loop.run(plant, lqr, SineReference<double>{0.5}, 3.0,
                      [&](const StepRecord<double>&) { ++observed; });
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_EQ(result.reason, StopReason::Completed);
  EXPECT_EQ(observed, 300);
}

TEST(LoopAllocation, AFaultStopAllocatesNothing) {
  SimulatedQubeSettings<double> settings;
  FaultEvent<double> nan;
  nan.kind = FaultKind::NanReading;
  nan.start = 0.5;
  settings.faults.add(nan);
  SimulatedQube<double> plant(settings);
  Lqr lqr;
  FixedRateLoop<Lqr> loop;
  const test::ScopedNoAllocation guard;
  const auto result = loop.run(plant, lqr, ConstantReference<double>{}, 1.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(result.reason, StopReason::InvalidMeasurement);
}

TEST(LoopAllocation, EstimatorAndPlantStepAllocateNothing) {
  SimulatedQube<double> plant(lab_profile<double>());
  StateEstimator<double> estimator;
  const test::ScopedNoAllocation guard;
  estimator.reset(plant.read());
  for (int k = 0; k < 100; ++k) {
    plant.step(0.1);
    (void)estimator.update(plant.read());
  }
  EXPECT_EQ(guard.allocations(), 0u);
}

TEST(LoopAllocation, AGenericRunOnTheDoubleIntegratorAllocatesNothing) {
  test::CartPlant plant(test::cart_plant_settings());
  test::CartPd pd;
  FixedRateLoop<test::CartPd, test::CartShape> loop(test::cart_loop_settings());
  int observed = 0;
  LoopResult<double, test::CartShape> result;
  {
    const test::ScopedNoAllocation guard;
    result = loop.run(plant, pd, SquareReference<double>{.amplitude = 0.5, .period = 2.5}, 5.0,
                      [&](const StepRecord<double, test::CartShape>&) { ++observed; });
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_EQ(result.reason, StopReason::Completed);
  EXPECT_EQ(observed, 250);
}

TEST(LoopAllocation, AGenericHardLimitStopAllocatesNothing) {
  test::CartPlant plant(test::cart_plant_settings());
  test::CartPd push;
  push.kp = push.kd = 0.0;
  push.bias = 0.5;
  auto settings = test::cart_loop_settings();
  settings.output_limit(0) = 0.2;
  FixedRateLoop<test::CartPd, test::CartShape> loop(settings);
  const test::ScopedNoAllocation guard;
  const auto result = loop.run(plant, push, ConstantReference<double>{}, 2.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(result.reason, StopReason::HardConstraint);
}

}  // namespace
}  // namespace rlmpc
