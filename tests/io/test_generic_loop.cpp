// FixedRateLoop on a plant other than the QUBE: the double integrator (SimulatedLtiPlant behind
// MeasuredPositionsShape) with a PD policy: schedule, J_ac against an independent sum over the
// true states, the estimator's velocity, the per-plant hard limit and glitch bound, a policy
// error, two inputs, and the generic estimator against the QUBE's. Shape mismatches are compile
// errors (static_asserts in fixed_rate_loop.hpp), checked here only through the concepts.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/loop_plant_shape.hpp"
#include "rlmpc/io/simulated_lti_plant.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/io/state_estimator.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "test_double_integrator.hpp"
#include "test_policies.hpp"

namespace rlmpc {
namespace {

using test::CartPd;
using test::CartPlant;
using test::CartShape;
using test::kCartTs;
using CartLoop = FixedRateLoop<CartPd, CartShape>;

// The QUBE stays the default shape; each backend is a PlantIo of its own shape only.
static_assert(std::is_same_v<FixedRateLoop<test::LqrPolicy<double>>,
                             FixedRateLoop<test::LqrPolicy<double>, QubeShape<double>>>);
static_assert(std::is_same_v<LoopSettings<double>, LoopSettings<double, QubeShape<double>>>);
static_assert(LoopPlantShape<QubeShape<double>> && LoopPlantShape<CartShape> &&
              LoopPlantShape<MeasuredPositionsShape<2, 2, float>>);
static_assert(PlantIo<SimulatedQube<double>> && !PlantIo<CartPlant>);
static_assert(PlantIoWith<CartPlant, CartShape::Measurement, CartShape::Command>);
static_assert(!PlantIoWith<SimulatedQube<double>, CartShape::Measurement, CartShape::Command>);
static_assert(std::is_same_v<MeasuredPositionsShape<2, 2>::Command, Eigen::Vector2d>);

TEST(GenericFixedRateLoop, RunsTheDoubleIntegratorAndAccumulatesJacFromTheSamples) {
  CartPlant plant(test::cart_plant_settings());
  CartPd pd;
  CartLoop loop(test::cart_loop_settings());
  const SineReference<double> reference{0.3};
  double independent_sum = 0;
  double standing_still_sum = 0;  // the cost of a cart that stays at p = 0
  int records = 0;
  const auto result = loop.run(plant, pd, reference, 5.0, [&](const CartLoop::Record& r) {
    EXPECT_NEAR(r.measurement.timestamp, r.step * kCartTs, 1e-9);
    EXPECT_EQ(plant.applied_input()(0), r.voltage);  // what the policy said was written
    EXPECT_EQ(r.reference, reference.value(r.time));
    const auto& x = plant.true_state();  // exact position: the cost's only state term
    EXPECT_EQ(r.state(0), x(0));
    const double e = x(0) - r.reference;
    independent_sum += 10 * e * e + 0.1 * r.voltage * r.voltage;
    standing_still_sum += 10 * r.reference * r.reference;
    ++records;
  });
  EXPECT_EQ(pd.resets, 1);
  EXPECT_EQ(result.reason, StopReason::Completed);
  EXPECT_EQ(result.steps, 250);
  EXPECT_EQ(records, 250);
  EXPECT_TRUE(result.cost_window_covered);
  EXPECT_NEAR(result.average_cost, independent_sum * kCartTs / 5.0, 1e-12 * independent_sum);
  EXPECT_GT(result.average_cost, 0.0);
  // It tracks: far below the cost of standing still, and at the end within the steady-state
  // error amplitude of this PD at 1 rad/s, 0.3 |1 - 16 / (15 + 5j)| = 0.097 m.
  EXPECT_LT(result.average_cost, 0.2 * standing_still_sum * kCartTs / 5.0);
  EXPECT_LT(std::abs(plant.true_state()(0) - reference.value(plant.now())), 0.097);
  EXPECT_GT(result.max_abs_output(0), 0.25);
  EXPECT_LT(result.max_abs_output(0), 2.0);
  // Completed runs end with a zero command and the amplifier off too.
  EXPECT_EQ(plant.applied_input()(0), 0.0);
  EXPECT_FALSE(plant.amplifier_enabled());
}

// Coasting at 0.3 m/s under a zero command: the filtered derivative of the measured position
// recovers the true velocity once its transient (poles at |z| = 0.40) has decayed.
TEST(GenericFixedRateLoop, EstimatesTheVelocityFromThePosition) {
  CartPlant plant(test::cart_plant_settings());
  plant.reset(CartPlant::State(0.0, 0.3));
  CartPd coast;
  coast.kp = coast.kd = 0.0;
  CartLoop loop(test::cart_loop_settings());
  CartLoop::Record last;
  const auto result = loop.run(plant, coast, ConstantReference<double>{}, 1.0,
                               [&](const CartLoop::Record& r) { last = r; });
  ASSERT_EQ(result.reason, StopReason::Completed);
  EXPECT_EQ(last.step, 49);
  EXPECT_NEAR(last.state(0), 0.3 * 49 * kCartTs, 1e-12);
  EXPECT_NEAR(last.state(1), 0.3, 1e-9);
  EXPECT_EQ(loop.estimator().state(), last.state);
}

// A constant push of 0.5 m/s^2 from rest: p = t^2 / 4 reaches the 0.2 m hard limit between
// t = 0.88 s (p = 0.1936) and t = 0.90 s (p = 0.2025): the loop stops at step 45 and writes 0.
TEST(GenericFixedRateLoop, StopsAtTheFirstSampleBeyondAnOutputLimit) {
  CartPlant plant(test::cart_plant_settings());
  CartPd push;
  push.kp = push.kd = 0.0;
  push.bias = 0.5;
  auto settings = test::cart_loop_settings();
  settings.output_limit(0) = 0.2;
  CartLoop loop(settings);
  const auto result = loop.run(plant, push, ConstantReference<double>{}, 2.0);
  EXPECT_EQ(result.reason, StopReason::HardConstraint);
  EXPECT_EQ(result.stop_step, 45);
  EXPECT_EQ(result.steps, 45);
  EXPECT_NEAR(result.max_abs_output(0), 0.25 * 0.9 * 0.9, 1e-12);
  EXPECT_EQ(plant.applied_input()(0), 0.0);
  EXPECT_FALSE(plant.amplifier_enabled());
}

// The cart plant with a one-off offset added to the position at read number `at` (a glitch),
// or a NaN there.
struct GlitchingCart {
  using Scalar = double;
  CartPlant inner{test::cart_plant_settings()};
  int at = 20;
  double offset = 0.0;
  bool nan = false;
  int reads = 0;

  CartShape::Measurement read() noexcept {
    CartShape::Measurement m = inner.read();
    if (reads++ == at) m.y(0) = nan ? std::numeric_limits<double>::quiet_NaN() : m.y(0) + offset;
    return m;
  }
  IoStatus write_voltage(double u) noexcept { return inner.write_voltage(u); }
  IoStatus enable_amplifier() noexcept { return inner.enable_amplifier(); }
  IoStatus disable_amplifier() noexcept { return inner.disable_amplifier(); }
  [[nodiscard]] double now() const noexcept { return inner.now(); }
  void sleep_until(double t) noexcept { inner.sleep_until(t); }
};

TEST(GenericFixedRateLoop, StopsOnAJumpBeyondTheGlitchBoundAndOnANonFiniteOutput) {
  CartLoop loop(test::cart_loop_settings());
  const SineReference<double> reference{0.3};
  {
    GlitchingCart plant;
    plant.offset = 0.21;  // the bound is 0.2 m per sample
    CartPd pd;
    const auto result = loop.run(plant, pd, reference, 2.0);
    EXPECT_EQ(result.reason, StopReason::EncoderGlitch);
    EXPECT_EQ(result.stop_step, 20);
    EXPECT_EQ(plant.inner.applied_input()(0), 0.0);
    EXPECT_FALSE(plant.inner.amplifier_enabled());
  }
  {
    GlitchingCart plant;
    plant.offset = 0.15;  // within the bound: runs on
    CartPd pd;
    EXPECT_EQ(loop.run(plant, pd, reference, 2.0).reason, StopReason::Completed);
  }
  {
    GlitchingCart plant;
    plant.nan = true;
    CartPd pd;
    const auto result = loop.run(plant, pd, reference, 2.0);
    EXPECT_EQ(result.reason, StopReason::InvalidMeasurement);
    EXPECT_EQ(result.stop_step, 20);
    EXPECT_EQ(plant.inner.applied_input()(0), 0.0);
  }
}

TEST(GenericFixedRateLoop, StopsOnAPolicyErrorWithAZeroCommand) {
  CartPlant plant(test::cart_plant_settings());
  test::FaultyPolicy<CartPd> faulty;
  faulty.bad_step = 10;
  faulty.status = PolicyStatus::SolverFailure;
  faulty.inner.bias = 1.0;  // a non-zero command before the stop
  FixedRateLoop<test::FaultyPolicy<CartPd>, CartShape> loop(test::cart_loop_settings());
  const auto result = loop.run(plant, faulty, SineReference<double>{0.3}, 2.0);
  EXPECT_EQ(result.reason, StopReason::PolicyError);
  EXPECT_EQ(result.policy_status, PolicyStatus::SolverFailure);
  EXPECT_EQ(result.stop_step, 10);
  EXPECT_EQ(plant.applied_input()(0), 0.0);
  EXPECT_FALSE(plant.amplifier_enabled());
}

// Two carts (4 states, 2 inputs, the command a vector): every component is clamped to the
// voltage limit, and both axes are driven.
TEST(GenericFixedRateLoop, TwoInputsAreClampedPerComponent) {
  using Plant2 = SimulatedLtiPlant<4, 2, 2, double>;
  using Shape2 = Plant2::Shape;
  using Pd2 = test::AxesPdPolicy<2>;
  Plant2::Settings ps;
  ps.model.A.topRightCorner<2, 2>().setIdentity();
  ps.model.B.bottomRows<2>().setIdentity();
  Plant2 plant(ps);
  plant.reset(Plant2::State(0.3, 0.4, 0.0, 0.0));  // both carts off their references
  LoopSettings<double, Shape2> s;
  s.sample_time = s.deadline = s.estimator.sample_time = kCartTs;
  s.output_limit.setConstant(2.0);
  s.max_output_step.setConstant(0.2);
  s.voltage_limit = 0.5;
  Pd2 pd;
  pd.kp = 40.0;  // saturates at the start
  pd.kd = 12.0;
  FixedRateLoop<Pd2, Shape2> loop(s);
  Eigen::Vector2d largest = Eigen::Vector2d::Zero();
  const auto result = loop.run(plant, pd, SineReference<double>{0.3}, 6.0, [&](const auto& r) {
    largest = largest.cwiseMax(r.voltage.cwiseAbs());
    EXPECT_EQ(plant.applied_input(), r.voltage);
  });
  EXPECT_EQ(result.reason, StopReason::Completed);
  EXPECT_EQ(largest(0), 0.5);
  EXPECT_EQ(largest(1), 0.5);
  EXPECT_NEAR(result.max_abs_output(1), 0.4, 1e-12);  // it starts there and moves back
  EXPECT_LT(std::abs(plant.true_state()(1)), 0.05);
  EXPECT_EQ(plant.applied_input(), Eigen::Vector2d::Zero());
}

// For two outputs the generic estimator is the QUBE's StateEstimator, bit for bit.
TEST(GenericFixedRateLoop, MeasuredPositionsEstimatorIsTheQubeEstimatorForTwoOutputs) {
  StateEstimator<double> qube;
  MeasuredPositionsEstimator<double, 2> generic;
  OutputMeasurement<double, 2> m;
  m.y << 0.1, -0.05;
  qube.reset(m.y(0), m.y(1));
  generic.reset(m);
  for (int k = 1; k < 200; ++k) {
    m.y << 0.1 + 0.3 * std::sin(0.05 * k), -0.05 + 0.01 * k * std::cos(0.1 * k);
    const auto& a = qube.update(m.y(0), m.y(1));
    const auto& b = generic.update(m);
    ASSERT_EQ(a, b) << "sample " << k;
  }
}

TEST(HostileGenericLoop, UnsetOrBadOutputLimitsAreRefusedAtConstruction) {
  const auto message = [](const LoopSettings<double, CartShape>& s) -> std::string {
    try {
      CartLoop loop(s);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  // No defaults: a default-constructed cart loop names the first unset limit.
  EXPECT_NE(message(LoopSettings<double, CartShape>{}).find("output_limit(0)"), std::string::npos);
  const auto refused = [&](auto mutate, const char* name) {
    auto s = test::cart_loop_settings();
    mutate(s);
    const std::string what = message(s);
    EXPECT_NE(what.find(name), std::string::npos) << name << ": " << what;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  refused([&](auto& s) { s.output_limit(0) = nan; }, "output_limit(0)");
  refused([](auto& s) { s.output_limit(0) = 0.0; }, "output_limit(0)");
  refused([](auto& s) { s.output_limit(0) = -1.0; }, "output_limit(0)");
  refused([&](auto& s) { s.max_output_step(0) = nan; }, "max_output_step(0)");
  refused([](auto& s) { s.max_output_step(0) = 0.0; }, "max_output_step(0)");
  refused([](auto& s) { s.cost_weights.tracked_state = 2; }, "cost_weights.tracked_state");
  refused([](auto& s) { s.cost_weights.regulated_state = -1; }, "cost_weights.regulated_state");
  refused([](auto& s) { s.cost_weights.input = -0.1; }, "AverageCost");
  refused([](auto& s) { s.estimator.bandwidth = 200.0; }, "DerivativeFilter");  // >= pi / Ts
  // The second output of a two-output shape is named by its index.
  LoopSettings<double, MeasuredPositionsShape<2, 2>> two;
  two.output_limit << 1.0, -1.0;
  two.max_output_step.setConstant(0.1);
  try {
    FixedRateLoop<test::AxesPdPolicy<2>, MeasuredPositionsShape<2, 2>> loop(two);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("output_limit(1)"), std::string::npos) << e.what();
  }
  // +inf says "no limit" explicitly and is accepted.
  auto unlimited = test::cart_loop_settings();
  unlimited.output_limit(0) = std::numeric_limits<double>::infinity();
  unlimited.max_output_step(0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(message(unlimited), "accepted");
}

TEST(HostileGenericLoop, SimulatedLtiPlantRefusesBadSettings) {
  const auto refused = [](auto mutate, const char* name) {
    auto s = test::cart_plant_settings();
    mutate(s);
    try {
      CartPlant plant(s);
      ADD_FAILURE() << name << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << name << ": " << e.what();
    }
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  refused([&](auto& s) { s.model.A(0, 1) = nan; }, "model.A");
  refused([&](auto& s) { s.output(0, 0) = std::numeric_limits<double>::infinity(); }, "output");
  refused([](auto& s) { s.max_integration_step = 0.0; }, "max_integration_step");
  refused([&](auto& s) { s.input_limit = nan; }, "input_limit");
  // A non-finite command is refused by the plant: 0 applied, DeviceError.
  CartPlant plant(test::cart_plant_settings());
  EXPECT_EQ(plant.write_voltage(1.0), IoStatus::Ok);
  EXPECT_EQ(plant.write_voltage(nan), IoStatus::DeviceError);
  EXPECT_EQ(plant.applied_input()(0), 0.0);
}

}  // namespace
}  // namespace rlmpc
