// The loop's hot path allocates nothing: a full run (lab profile with delay, quantization,
// friction and noise, LQR policy, estimator, J_ac, observer) and a run stopped by a fault,
// inside ScopedNoAllocation with Eigen's runtime malloc check on.
#include <gtest/gtest.h>

#include "support/allocation_counter.hpp"

#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/io/state_estimator.hpp"
#include "rlmpc/reference/reference_signal.hpp"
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

}  // namespace
}  // namespace rlmpc
