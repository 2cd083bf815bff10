// Adam against a two-step example computed by hand, SGD (plain and momentum), gradient
// clipping, and parameter copy / soft update.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <type_traits>
#include <vector>

#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/nn/optimizer.hpp"
#include "rlmpc/nn/parameter_transfer.hpp"

namespace rlmpc {
namespace {

// lr = 0.1, beta1 = 0.9, beta2 = 0.999, eps = 1e-8; p0 = (1, -2); g1 = (0.5, -1), g2 = (-0.25, 2).
// Step 1: m = (0.05, -0.1), v = (0.00025, 0.001), mhat = g1, vhat = g1^2,
//         p1 = p0 - 0.1 * g1 / (|g1| + 1e-8).
// Step 2: m = 0.9 m + 0.1 g2 = (0.02, 0.11), v = 0.999 v + 0.001 g2^2 = (0.00031225, 0.004999),
//         mhat = m / 0.19, vhat = v / 0.001999, p2 = p1 - 0.1 mhat / (sqrt(vhat) + 1e-8).
TEST(Adam, TwoStepsMatchHandComputation) {
  Adam<double, 2> adam;
  adam.settings.learning_rate = 0.1;
  Eigen::Vector2d p(1.0, -2.0);
  adam.step(p, Eigen::Vector2d(0.5, -1.0));
  const double p1a = 1.0 - 0.1 * 0.5 / (0.5 + 1e-8);
  const double p1b = -2.0 + 0.1 * 1.0 / (1.0 + 1e-8);
  EXPECT_NEAR(p(0), p1a, 1e-15);
  EXPECT_NEAR(p(1), p1b, 1e-15);
  adam.step(p, Eigen::Vector2d(-0.25, 2.0));
  const double p2a = p1a - 0.1 * (0.02 / 0.19) / (std::sqrt(0.00031225 / 0.001999) + 1e-8);
  const double p2b = p1b - 0.1 * (0.11 / 0.19) / (std::sqrt(0.004999 / 0.001999) + 1e-8);
  EXPECT_NEAR(p(0), p2a, 1e-14);
  EXPECT_NEAR(p(1), p2b, 1e-14);
  EXPECT_EQ(adam.steps(), 2);
  EXPECT_NEAR(adam.first_moment()(1), 0.11, 1e-15);
  EXPECT_NEAR(adam.second_moment()(0), 0.00031225, 1e-16);

  adam.reset();
  Eigen::Vector2d q(1.0, -2.0);
  adam.step(q, Eigen::Vector2d(0.5, -1.0));
  EXPECT_NEAR(q(0), p1a, 1e-15);  // reset restarts the bias correction
}

TEST(Adam, FloatStepOnAMappedNetwork) {
  using Net = Mlp<float, Dense<3, 4, ReLU>, Dense<4, 1, Identity>>;
  Net net;
  net.initialize(5);
  const Eigen::VectorXf before = net.parameters();
  Eigen::VectorXf g = Eigen::VectorXf::LinSpaced(Net::kParameterCount, -1.0f, 1.0f);
  g(0) = 0.0f;
  Adam<float, Net::kParameterCount> adam;
  adam.step(net.parameters(), g);
  // First Adam step (mhat = g, vhat = g^2): p -= lr g / (|g| + eps); zero gradient stays put.
  for (int i = 0; i < Net::kParameterCount; ++i) {
    const double gi = g(i);
    const float expected = static_cast<float>(-1e-3 * gi / (std::abs(gi) + 1e-8));
    EXPECT_NEAR(net.parameters()(i) - before(i), expected, 2e-7f) << i;
  }
}

// The chunked one-pass step against the textbook formulas (mhat = m / (1 - b1^t), vhat = v /
// (1 - b2^t), p -= lr mhat / (sqrt(vhat) + eps)) element by element in long double, over 50
// steps of varying gradients, on a size with whole chunks and a tail (float: 64-wide chunks,
// double: 32-wide).
template <typename S>
void expect_adam_matches_textbook() {
  constexpr int kSize = 2 * 64 + 7;
  Adam<S, kSize> adam;
  adam.settings.learning_rate = S(0.01);
  Eigen::Matrix<S, kSize, 1> p = Eigen::Matrix<S, kSize, 1>::LinSpaced(S(-1), S(1));
  std::vector<long double> ref_p(kSize), ref_m(kSize, 0), ref_v(kSize, 0);
  for (int i = 0; i < kSize; ++i) ref_p[static_cast<std::size_t>(i)] = p(i);
  const long double b1 = adam.settings.beta1, b2 = adam.settings.beta2, lr = adam.settings.learning_rate,
                    eps = adam.settings.epsilon;
  for (int t = 1; t <= 50; ++t) {
    Eigen::Matrix<S, kSize, 1> g;
    for (int i = 0; i < kSize; ++i) g(i) = static_cast<S>(std::sin(0.37 * i + 0.91 * t) * (i % 5 == 0 ? 0 : 1));
    adam.step(p, g);
    for (std::size_t i = 0; i < static_cast<std::size_t>(kSize); ++i) {
      const long double gi = g(static_cast<int>(i));
      ref_m[i] = b1 * ref_m[i] + (1 - b1) * gi;
      ref_v[i] = b2 * ref_v[i] + (1 - b2) * gi * gi;
      const long double mhat = ref_m[i] / (1 - std::pow(b1, t));
      const long double vhat = ref_v[i] / (1 - std::pow(b2, t));
      ref_p[i] -= lr * mhat / (std::sqrt(vhat) + eps);
    }
  }
  // 50 steps of size <= lr each: rounding of S accumulates to a few ulp of |p| <= 1.5.
  const double tol = std::is_same_v<S, float> ? 2e-6 : 1e-13;
  for (int i = 0; i < kSize; ++i) {
    EXPECT_NEAR(static_cast<double>(p(i)), static_cast<double>(ref_p[static_cast<std::size_t>(i)]), tol) << i;
  }
}

TEST(Adam, ChunkedStepMatchesTextbookFormulaFloat) { expect_adam_matches_textbook<float>(); }
TEST(Adam, ChunkedStepMatchesTextbookFormulaDouble) { expect_adam_matches_textbook<double>(); }

TEST(Sgd, PlainAndMomentum) {
  Sgd<double, 2> sgd;
  sgd.settings.learning_rate = 0.5;
  Eigen::Vector2d p(1.0, 2.0);
  sgd.step(p, Eigen::Vector2d(1.0, -2.0));
  EXPECT_EQ(p, Eigen::Vector2d(0.5, 3.0));
  Sgd<double, 1> heavy(SgdSettings<double>{0.1, 0.9});
  Eigen::Matrix<double, 1, 1> w(0.0);
  const Eigen::Matrix<double, 1, 1> one(1.0);
  heavy.step(w, one);  // v = 1
  heavy.step(w, one);  // v = 1.9
  EXPECT_NEAR(w(0), -0.1 * (1.0 + 1.9), 1e-15);
}

TEST(ClipGradientNorm, ScalesOnlyWhenAboveTheBound) {
  Eigen::Vector3d g(3.0, 0.0, 4.0);
  EXPECT_DOUBLE_EQ(clip_gradient_norm(g, 10.0), 5.0);
  EXPECT_EQ(g, Eigen::Vector3d(3.0, 0.0, 4.0));
  EXPECT_DOUBLE_EQ(clip_gradient_norm(g, 1.0), 5.0);
  EXPECT_NEAR(g.norm(), 1.0, 1e-15);
  EXPECT_NEAR(g(0), 0.6, 1e-15);
}

TEST(ParameterTransfer, CopyAndSoftUpdate) {
  using Net = Mlp<double, Dense<2, 3, Tanh>, Dense<3, 1, Identity>>;
  Net a;
  Net b;
  a.initialize(1);
  b.initialize(2);
  a.input_scale().setConstant(2.0);
  a.output_scale().setConstant(12.0);
  const Eigen::VectorXd pa = a.parameters();
  const Eigen::VectorXd pb = b.parameters();
  soft_update(b, a, 0.25);
  EXPECT_TRUE(b.parameters().isApprox(0.25 * pa + 0.75 * pb, 1e-15));
  EXPECT_EQ(b.output_scale()(0), 12.0);
  copy_parameters(b, a);
  EXPECT_TRUE(b == a);
  Mlp<float, Dense<2, 3, Tanh>, Dense<3, 1, Identity>> f;
  copy_parameters(f, a);
  EXPECT_EQ(f.parameters()(3), static_cast<float>(a.parameters()(3)));
  EXPECT_EQ(f.input_scale()(1), 2.0f);
}

TEST(Initialization, SeededAndScaled) {
  using Net = Mlp<double, Dense<200, 300, ReLU>, Dense<300, 100, Tanh>>;
  auto a = std::make_unique<Net>();
  auto b = std::make_unique<Net>();
  a->initialize(42, Initialization::PerActivation);
  b->initialize(42, Initialization::PerActivation);
  EXPECT_TRUE(*a == *b);
  // He: std sqrt(2 / 200) = 0.1; Xavier uniform limit sqrt(6 / 400), std limit / sqrt(3).
  const auto w0 = a->weights<0>();
  const double std0 = std::sqrt(w0.array().square().mean());
  EXPECT_NEAR(std0, 0.1, 0.002);
  const auto w1 = a->weights<1>();
  const double limit = std::sqrt(6.0 / 400.0);
  EXPECT_LE(w1.cwiseAbs().maxCoeff(), limit);
  EXPECT_NEAR(std::sqrt(w1.array().square().mean()), limit / std::sqrt(3.0), 0.002);
  EXPECT_EQ(a->bias<0>().cwiseAbs().maxCoeff(), 0.0);
  b->initialize(43, Initialization::PerActivation);
  EXPECT_FALSE(*a == *b);
}

}  // namespace
}  // namespace rlmpc
