// The Nnmpc policy (control/nnmpc.hpp): Policy concept, statuses, and that its output is exactly
// the network's forward pass on [x; the 6 points of row 0], built here by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "nnmpc_fixture.hpp"
#include "rlmpc/control/nnmpc.hpp"
#include "rlmpc/core/policy.hpp"

namespace rlmpc {
namespace {

static_assert(Policy<QubeNnmpc>, "QubeNnmpc must satisfy the Policy concept");
static_assert(Policy<Nnmpc<NnmpcNetwork, 4, 50, 10, float>>, "a float interface too");
static_assert(QubeNnmpc::kPoints == 6 && QubeNnmpc::kFeatures == 10);

QubeNnmpc::ReferenceWindow random_window(std::mt19937& rng) {
  std::uniform_real_distribution<double> d(-1.5, 1.5);
  QubeNnmpc::ReferenceWindow w;
  for (int j = 0; j < w.cols(); ++j) {
    for (int i = 0; i < w.rows(); ++i) w(i, j) = d(rng);
  }
  return w;
}

TEST(NnmpcPolicy, NotReadyWithoutNetwork) {
  QubeNnmpc policy;
  EXPECT_FALSE(policy.ready());
  const auto a = policy.act(QubeNnmpc::State::Zero(), QubeNnmpc::ReferenceWindow::Zero());
  EXPECT_EQ(a.status, PolicyStatus::NotReady);
  EXPECT_EQ(a.u(0), 0.0);
}

TEST(NnmpcPolicy, OutputEqualsDirectForwardOnFeatures) {
  const NnmpcNetwork net = test::random_nnmpc_network();
  QubeNnmpc policy(net);
  ASSERT_TRUE(policy.ready());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    QubeNnmpc::State x;
    x << 1.5 * d(rng), 0.4 * d(rng), 5 * d(rng), 5 * d(rng);
    const auto w = random_window(rng);
    NnmpcNetwork::Input s;
    s << static_cast<float>(x(0)), static_cast<float>(x(1)), static_cast<float>(x(2)),
        static_cast<float>(x(3)), static_cast<float>(w(0, 0)), static_cast<float>(w(0, 10)),
        static_cast<float>(w(0, 20)), static_cast<float>(w(0, 30)), static_cast<float>(w(0, 40)),
        static_cast<float>(w(0, 50));
    const float expected = net.forward(s)(0);
    const auto a = policy.act(x, w);
    ASSERT_EQ(a.status, PolicyStatus::Ok);
    EXPECT_EQ(a.u(0), static_cast<double>(expected));
    EXPECT_LE(std::abs(a.u(0)), 12.0);
    QubeNnmpc::Points points;
    for (int j = 0; j < 6; ++j) points(j) = w(0, 10 * j);
    EXPECT_EQ(policy.act_from_points(x, points).u(0), a.u(0));
  }
}

TEST(NnmpcPolicy, TrackedStateSelectsTheRow) {
  const NnmpcNetwork net = test::random_nnmpc_network();
  QubeNnmpc policy(net, 2);
  std::mt19937 rng(5);
  const auto w = random_window(rng);
  QubeNnmpc::Points points;
  for (int j = 0; j < 6; ++j) points(j) = w(2, 10 * j);
  const QubeNnmpc::State x(0.1, -0.05, 0.3, 0.2);
  EXPECT_EQ(policy.act(x, w).u(0), policy.act_from_points(x, points).u(0));
  EXPECT_THROW(policy.set_tracked_state(4), std::invalid_argument);
  EXPECT_THROW(QubeNnmpc(net, -1), std::invalid_argument);
}

TEST(NnmpcPolicy, NonFiniteInputsAreRejected) {
  QubeNnmpc policy(test::random_nnmpc_network());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  QubeNnmpc::State x = QubeNnmpc::State::Zero();
  QubeNnmpc::ReferenceWindow w = QubeNnmpc::ReferenceWindow::Zero();
  x(3) = nan;
  EXPECT_EQ(policy.act(x, w).status, PolicyStatus::InvalidInput);
  EXPECT_EQ(policy.act(x, w).u(0), 0.0);
  x(3) = 0;
  w(0, 20) = inf;
  EXPECT_EQ(policy.act(x, w).status, PolicyStatus::InvalidInput);
  // A non-finite entry in a column the downsampler skips is not an input of the network.
  w(0, 20) = 0;
  w(0, 21) = inf;
  EXPECT_EQ(policy.act(x, w).status, PolicyStatus::Ok);
}

TEST(NnmpcPolicy, NonFiniteNetworkIsRefused) {
  NnmpcNetwork net = test::random_nnmpc_network();
  net.parameters()(7) = std::numeric_limits<float>::quiet_NaN();
  QubeNnmpc policy;
  EXPECT_THROW(policy.set_network(net), std::invalid_argument);
  EXPECT_FALSE(policy.ready());
}

TEST(NnmpcPolicy, ResetKeepsTheNetworkAndIsStateless) {
  QubeNnmpc policy(test::random_nnmpc_network());
  const QubeNnmpc::State x(0.2, 0.01, -0.3, 0.1);
  QubeNnmpc::ReferenceWindow w = QubeNnmpc::ReferenceWindow::Constant(0.5);
  const double before = policy.act(x, w).u(0);
  policy.reset();
  EXPECT_TRUE(policy.ready());
  EXPECT_EQ(policy.act(x, w).u(0), before);
}

// docs/reliability.md: a state of 1e3 rad (the network was trained within |theta| <= 1.7) is
// outside the validity range: InvalidInput and exactly 0 V, never the network's 12 V.
TEST(HostileNnmpcPolicy, ThousandRadiansIsRefusedWithZeroVolts) {
  const NnmpcNetwork net = test::random_nnmpc_network();
  QubeNnmpc policy(net);
  EXPECT_EQ(policy.input_range(), kDefaultInputRange);
  const QubeNnmpc::ReferenceWindow w = QubeNnmpc::ReferenceWindow::Zero();
  for (int i = 0; i < 4; ++i) {
    for (const double v : {1e3, -1e3, 1e300}) {
      QubeNnmpc::State x = QubeNnmpc::State::Zero();
      x(i) = v;
      const auto a = policy.act(x, w);
      EXPECT_EQ(a.status, PolicyStatus::InvalidInput) << "state " << i << " = " << v;
      EXPECT_EQ(a.u(0), 0.0) << "state " << i << " = " << v;
    }
  }
  QubeNnmpc::Points points = QubeNnmpc::Points::Zero();
  points(3) = 1e3;  // a reference point far outside the training references
  const auto b = policy.act_from_points(QubeNnmpc::State::Zero(), points);
  EXPECT_EQ(b.status, PolicyStatus::InvalidInput);
  EXPECT_EQ(b.u(0), 0.0);
}

// The range is |x_i - offset_i| * scale_i <= input_range: just inside is served, just outside
// refused, for the default and for a configured range.
TEST(HostileNnmpcPolicy, RangeFollowsTheNetworkNormalisationAndIsConfigurable) {
  const NnmpcNetwork net = test::random_nnmpc_network();
  for (const double range : {kDefaultInputRange, 3.0}) {
    QubeNnmpc policy(net, NnmpcSettings{0, range});
    for (int i = 0; i < 4; ++i) {
      const double edge = static_cast<double>(net.input_offset()(i)) +
                          range / static_cast<double>(net.input_scale()(i));
      QubeNnmpc::State x = QubeNnmpc::State::Constant(0.0);
      x(i) = 0.99 * edge;
      EXPECT_EQ(policy.act(x, QubeNnmpc::ReferenceWindow::Zero()).status, PolicyStatus::Ok) << i;
      x(i) = 1.01 * edge;
      const auto a = policy.act(x, QubeNnmpc::ReferenceWindow::Zero());
      EXPECT_EQ(a.status, PolicyStatus::InvalidInput) << i;
      EXPECT_EQ(a.u(0), 0.0) << i;
    }
  }
  QubeNnmpc policy(net);
  EXPECT_THROW(policy.set_input_range(0.0), std::invalid_argument);
  EXPECT_THROW(policy.set_input_range(std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_THROW(policy.set_input_range(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(QubeNnmpc(net, NnmpcSettings{0, -1.0}), std::invalid_argument);
  EXPECT_THROW(QubeNnmpc(net, NnmpcSettings{4, kDefaultInputRange}), std::invalid_argument);
  EXPECT_EQ(policy.input_range(), kDefaultInputRange);
}

}  // namespace
}  // namespace rlmpc
