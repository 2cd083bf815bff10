// Warm Start RL and RL + MPC against their defining equations: u = mu(s) and
// u = sat_15(NNMPC(s) + mu(s)) with s = [x, C(1,:)] built here by hand from the window; the
// saturation at the amplifier limit; the warm-started actor reproducing the NNMPC (exactly with
// equal bounds, to a stated residual with the paper's 15 V vs 12 V); NaN handling.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "control/rlmpc_fixture.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/control/recovery_shield.hpp"
#include "rlmpc/control/rl_plus_mpc.hpp"
#include "rlmpc/control/warm_start_rl.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "rlmpc/rl/random.hpp"

namespace rlmpc {
namespace {

using Net = DdpgActor<double, 10, 1, 32>;
using Warm = WarmStartRl<Net>;
using Plus = RlPlusMpc<Net, Net>;
static_assert(Policy<Warm>);
static_assert(Policy<Plus>);
static_assert(Policy<WarmStartRl<DdpgActor<float, 10>>>);
// The nested names have one definition (control/rl_policy_types.hpp) and the types they had.
static_assert(std::is_same_v<Warm::State, Eigen::Matrix<double, 4, 1>> &&
              std::is_same_v<Plus::State, Warm::State> &&
              std::is_same_v<RecoveryShield<Net>::State, Warm::State>);
static_assert(std::is_same_v<Warm::ReferenceWindow, Eigen::Matrix<double, 4, 51>> &&
              std::is_same_v<Plus::ReferenceWindow, Warm::ReferenceWindow>);
static_assert(std::is_same_v<Warm::Points, Eigen::Matrix<double, 6, 1>> &&
              std::is_same_v<RecoveryShield<Net>::Points, Warm::Points> &&
              std::is_same_v<Plus::Observation, Eigen::Matrix<double, 10, 1>>);
static_assert(std::is_same_v<Warm::Action, PolicyAction<double, 1>> &&
              std::is_same_v<Plus::Action, Warm::Action> &&
              std::is_same_v<Plus::Input, Eigen::Matrix<double, 1, 1>>);
static_assert(std::is_same_v<Warm::Obs, RlmpcObservation<double, 50, 10, 4>> &&
              std::is_same_v<Warm::Scalar, double> &&
              std::is_same_v<WarmStartRl<DdpgActor<float, 10>>::Scalar, float>);
static_assert(Warm::kStates == 4 && Warm::kInputs == 1 && Warm::kHorizon == 50 && Plus::kHorizon == 50);

Net random_net(std::uint64_t seed, double bound, double last_scale = 0.3) {
  Net n;
  n.initialize(seed, Initialization::PerActivation);
  n.template weights<1>() *= last_scale;
  n.output_scale().setConstant(bound);
  return n;
}

Eigen::Matrix<double, 10, 1> hand_observation(const Eigen::Vector4d& x, const Eigen::Matrix<double, 4, 51>& w) {
  Eigen::Matrix<double, 10, 1> s;
  s << x, w(0, 0), w(0, 10), w(0, 20), w(0, 30), w(0, 40), w(0, 50);
  return s;
}

TEST(RlmpcArchitectures, WarmStartRlIsTheActorOnStateAndSixPoints) {
  const Net actor = random_net(3, 15.0);
  Warm policy(actor);
  Eigen::Matrix<double, 4, 51> window;
  fill_horizon_window(SineReference<double>{0.8, 1.0, 0.3, 0.0}, 1.2, 0.01, window);
  const Eigen::Vector4d x(0.1, -0.05, 0.3, -0.2);
  const auto a = policy.act(x, window);
  EXPECT_EQ(a.status, PolicyStatus::Ok);
  EXPECT_EQ(a.u(0), actor.forward(hand_observation(x, window))(0));
  EXPECT_LE(std::abs(a.u(0)), 15.0);
}

TEST(RlmpcArchitectures, RlPlusMpcAddsTheCorrectionToTheNnmpc) {
  const Net nnmpc = random_net(4, 12.0);
  const Net actor = random_net(5, 3.0);
  Plus policy(nnmpc, actor);
  Eigen::Matrix<double, 4, 51> window;
  fill_horizon_window(SineReference<double>{1.0, 1.0, 0.0, 0.0}, 0.4, 0.01, window);
  const Eigen::Vector4d x(-0.2, 0.03, -0.1, 0.4);
  const auto s = hand_observation(x, window);
  const auto a = policy.act(x, window);
  EXPECT_EQ(a.status, PolicyStatus::Ok);
  EXPECT_NEAR(a.u(0), nnmpc.forward(s)(0) + actor.forward(s)(0), 1e-12);
}

TEST(RlmpcArchitectures, RlPlusMpcSaturatesTheSumAtTheAmplifierLimit) {
  // Bounds raised past the paper's (14 V + 3 V) so that the sum can exceed 15 V.
  Net nnmpc;  // zero weights: output 14 tanh(b)
  nnmpc.template bias<1>()(0) = 5.0;
  nnmpc.output_scale().setConstant(14.0);
  Net actor;
  actor.template bias<1>()(0) = 5.0;
  actor.output_scale().setConstant(3.0);
  Plus policy(nnmpc, actor);
  const Eigen::Matrix<double, 10, 1> s = Eigen::Matrix<double, 10, 1>::Zero();
  const double sum = 14 * std::tanh(5.0) + 3 * std::tanh(5.0);
  ASSERT_GT(sum, 15.0);
  EXPECT_EQ(policy.act_from_observation(s).u(0), 15.0);
  nnmpc.template bias<1>()(0) = -5.0;
  actor.template bias<1>()(0) = -5.0;
  Plus negative(nnmpc, actor);
  EXPECT_EQ(negative.act_from_observation(s).u(0), -15.0);
  // Inside the limit nothing is clipped.
  EXPECT_NEAR(policy.compose(Plus::Input(10.0), Plus::Input(-2.5)).u(0), 7.5, 1e-15);
  EXPECT_EQ(policy.compose(Plus::Input(14.0), Plus::Input(2.0)).u(0), 15.0);
}

TEST(RlmpcArchitectures, NonFiniteInputsGiveInvalidInputAndZeroVolts) {
  const Net nnmpc = random_net(6, 12.0);
  Warm warm(nnmpc);
  Plus plus(nnmpc, random_net(7, 3.0));
  Eigen::Vector4d x(0.0, std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0);
  const Eigen::Matrix<double, 6, 1> points = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& a : {warm.act_from_points(x, points), plus.act_from_points(x, points)}) {
    EXPECT_EQ(a.status, PolicyStatus::InvalidInput);
    EXPECT_EQ(a.u(0), 0.0);
  }
}

// Observations of the operating region: |theta| < 1.5, |alpha| < 0.4, moderate velocities,
// reference points of sinusoids up to 1.5.
Eigen::Matrix<double, 10, Eigen::Dynamic> operating_samples(int count, std::uint64_t seed) {
  RandomEngine rng(seed);
  Eigen::Matrix<double, 10, Eigen::Dynamic> s(10, count);
  for (int j = 0; j < count; ++j) {
    const double amp = 1.5 * rng.uniform();
    const double phase = 6.283185307179586 * rng.uniform();
    s(0, j) = amp * std::sin(phase) + 0.2 * rng.normal();
    s(1, j) = 0.05 * rng.normal();
    s(2, j) = 1.0 * rng.normal();
    s(3, j) = 1.0 * rng.normal();
    for (int p = 0; p < 6; ++p) s(4 + p, j) = amp * std::sin(phase + 0.1 * p);
  }
  return s;
}

TEST(RlmpcArchitectures, WarmStartActorEqualsTheNnmpcExactlyWithEqualBounds) {
  const Net nnmpc = test::lqr_network<double>(12.0);
  const Net actor = warm_start_actor(nnmpc, 12.0, operating_samples(10, 1));
  Warm policy(actor);
  const auto samples = operating_samples(500, 2);
  for (int j = 0; j < samples.cols(); ++j) {
    const Eigen::Matrix<double, 10, 1> s = samples.col(j);
    ASSERT_EQ(policy.act_from_observation(s).u(0), nnmpc.forward(s)(0)) << j;
  }
}

TEST(RlmpcArchitectures, WarmStartActorWithTheWiderBoundReproducesTheNnmpc) {
  // 12 tanh(z) cannot be written as 15 tanh(affine(h)) exactly: the refit of the output layer
  // is a documented approximation. Fitted on one sample set, checked on another; the bounds
  // are the documented property (mean 0.02 V, worst 0.5 V = 3.3 % of the 15 V range on
  // outputs up to 8 V).
  for (std::uint64_t seed : {11u, 12u}) {
    const Net nnmpc = test::lqr_network<double>(12.0);
    const Net actor = warm_start_actor(nnmpc, 15.0, operating_samples(4000, seed));
    EXPECT_EQ(actor.output_scale()(0), 15.0);
    EXPECT_EQ(actor.template weights<0>(), nnmpc.template weights<0>());  // hidden layer copied
    const auto check = operating_samples(2000, seed + 100);
    double worst = 0.0, mean = 0.0, max_u = 0.0;
    for (int j = 0; j < check.cols(); ++j) {
      const Eigen::Matrix<double, 10, 1> s = check.col(j);
      const double u = nnmpc.forward(s)(0);
      const double e = std::abs(actor.forward(s)(0) - u);
      worst = std::max(worst, e);
      mean += e / check.cols();
      max_u = std::max(max_u, std::abs(u));
    }
    EXPECT_GT(max_u, 3.0) << "the samples must exercise the nonlinear part of tanh";
    EXPECT_LT(mean, 0.02) << "seed " << seed;   // volts
    EXPECT_LT(worst, 0.5) << "seed " << seed;  // volts
    RecordProperty("mean_error_V_seed_" + std::to_string(seed), std::to_string(mean));
    std::printf("warm start refit, seed %llu: mean |error| %.4g V, worst %.4g V, max |u| %.2f V\n",
                static_cast<unsigned long long>(seed), mean, worst, max_u);
  }
}

// docs/reliability.md: observations far outside the networks' validity range (1e3 rad, 1e300)
// give InvalidInput and exactly 0 V from both architectures, through every entry point.
TEST(HostileRlmpcArchitectures, ImplausibleObservationsGiveInvalidInputAndZeroVolts) {
  const Net nnmpc = random_net(6, 12.0);
  Warm warm(nnmpc);
  Plus plus(nnmpc, random_net(7, 3.0));
  const Eigen::Matrix<double, 6, 1> points = Eigen::Matrix<double, 6, 1>::Zero();
  for (int i = 0; i < 4; ++i) {
    for (const double v : {1e3, -1e300}) {
      Eigen::Vector4d x = Eigen::Vector4d::Zero();
      x(i) = v;
      Eigen::Matrix<double, 4, 51> window = Eigen::Matrix<double, 4, 51>::Zero();
      for (const auto& a : {warm.act_from_points(x, points), plus.act_from_points(x, points),
                            warm.act(x, window), plus.act(x, window)}) {
        EXPECT_EQ(a.status, PolicyStatus::InvalidInput) << i << " " << v;
        EXPECT_EQ(a.u(0), 0.0) << i << " " << v;
      }
    }
  }
  Eigen::Matrix<double, 10, 1> s = Eigen::Matrix<double, 10, 1>::Zero();
  s(7) = 1e3;  // a reference point
  EXPECT_EQ(warm.act_from_observation(s).status, PolicyStatus::InvalidInput);
  EXPECT_EQ(warm.act_from_observation(s).u(0), 0.0);
  EXPECT_EQ(plus.act_from_observation(s).status, PolicyStatus::InvalidInput);
  EXPECT_EQ(plus.act_from_observation(s).u(0), 0.0);
}

TEST(HostileRlmpcArchitectures, ConfiguredRangeAppliesAndBadRangesAreRefused) {
  const Net nnmpc = random_net(6, 12.0);  // normalisation offset 0, scale 1: raw units
  Warm warm(nnmpc, 2.0);
  Plus plus(nnmpc, random_net(7, 3.0), 15.0, 2.0);
  const Eigen::Matrix<double, 6, 1> points = Eigen::Matrix<double, 6, 1>::Zero();
  const Eigen::Vector4d inside(1.9, 0.0, 0.0, 0.0);
  const Eigen::Vector4d outside(2.1, 0.0, 0.0, 0.0);
  EXPECT_EQ(warm.act_from_points(inside, points).status, PolicyStatus::Ok);
  EXPECT_EQ(plus.act_from_points(inside, points).status, PolicyStatus::Ok);
  EXPECT_EQ(warm.act_from_points(outside, points).status, PolicyStatus::InvalidInput);
  EXPECT_EQ(warm.act_from_points(outside, points).u(0), 0.0);
  EXPECT_EQ(plus.act_from_points(outside, points).status, PolicyStatus::InvalidInput);
  EXPECT_EQ(plus.act_from_points(outside, points).u(0), 0.0);
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Warm(nnmpc, 0.0), std::invalid_argument);
  EXPECT_THROW(Warm(nnmpc, inf), std::invalid_argument);
  EXPECT_THROW(Plus(nnmpc, nnmpc, 15.0, -1.0), std::invalid_argument);
  EXPECT_THROW(Plus(nnmpc, nnmpc, inf), std::invalid_argument);
  EXPECT_THROW(Plus(nnmpc, nnmpc, 0.0), std::invalid_argument);
  EXPECT_THROW((void)warm_start_actor(nnmpc, inf, operating_samples(200, 1)), std::invalid_argument);
}

// A tracked row outside the window reads nothing: the observation's points are NaN.
TEST(HostileRlmpcArchitectures, ObservationFromAWindowRowOutOfRangeIsRefused) {
  using Obs = RlmpcObservation<double, 50, 10, 4>;
  const Eigen::Matrix<double, 4, 51> window = Eigen::Matrix<double, 4, 51>::Ones();
  Obs::Vector s;
  EXPECT_FALSE(Obs::from_window(Eigen::Vector4d::Zero(), window, s, 4));
  EXPECT_TRUE(s.tail<6>().array().isNaN().all());
  EXPECT_FALSE(Obs::from_window(Eigen::Vector4d::Zero(), window, s, -1));
  EXPECT_EQ(Warm(random_net(6, 12.0)).act_from_observation(s).u(0), 0.0);
  EXPECT_TRUE(Obs::from_window(Eigen::Vector4d::Zero(), window, s, 3));
  EXPECT_TRUE((s.tail<6>().array() == 1.0).all());
}

}  // namespace
}  // namespace rlmpc
