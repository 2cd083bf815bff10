// DDPG and TD3 must learn problems whose optimal policy is known in closed form:
//  1. a contextual bandit, reward -(a - a*(s))^2 with a*(s) = 0.5 s1 - 0.25 s2 (one-step
//     episodes: done = 1, so Q = r and only the critic fit and the policy gradient matter);
//  2. a scalar linear system x' = x + b u with reward -(q x^2 + r u^2) and discount gamma,
//     whose optimal policy is u = -K x with K from the discounted Riccati equation (this
//     exercises bootstrapping through the target networks).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "rlmpc/rl/ddpg.hpp"

namespace rlmpc {
namespace {

template <int S>
using SmallActor = DdpgActor<float, S, 1, 32>;
template <int S>
using SmallCritic = DdpgCritic<float, S, 1, 48>;

float bandit_optimum(const Eigen::Vector2f& s) { return 0.5f * s(0) - 0.25f * s(1); }

struct PolicyError {
  float worst = 0;  // max |mu(s) - a*(s)| on the grid
  float rms = 0;    // root mean square over the grid
};

// |mu(s) - a*(s)| on a 9 x 9 grid of [-1, 1]^2.
template <typename L>
PolicyError bandit_error(const L& learner) {
  PolicyError e;
  double sum2 = 0;
  for (int i = 0; i <= 8; ++i) {
    for (int j = 0; j <= 8; ++j) {
      const Eigen::Vector2f s(-1.0f + 0.25f * static_cast<float>(i), -1.0f + 0.25f * static_cast<float>(j));
      const float d = std::abs(learner.act(s)(0) - bandit_optimum(s));
      e.worst = std::max(e.worst, d);
      sum2 += static_cast<double>(d) * d;
    }
  }
  e.rms = static_cast<float>(std::sqrt(sum2 / 81));
  return e;
}

constexpr int kBanditSteps = 4000;
PolicyError train_bandit(bool td3, std::uint64_t seed) {
  DdpgSettings<float> s;
  s.action_bound = 1.0f;
  s.warmup_steps = 256;
  s.actor_learning_rate = 1e-3f;
  s.critic_learning_rate = 2e-3f;
  s.target_smoothing = 0.01f;
  s.noise.kind = NoiseKind::Gaussian;
  s.noise.scale = 0.3f;
  s.twin_delayed = td3;
  s.seed = seed;
  using Learner = Ddpg<float, SmallActor<2>, SmallCritic<2>, 4096, 32>;
  auto learner = std::make_unique<Learner>(s);
  RandomEngine env(seed + 1000);
  for (int k = 0; k < kBanditSteps; ++k) {
    const Eigen::Vector2f x(static_cast<float>(2 * env.uniform() - 1), static_cast<float>(2 * env.uniform() - 1));
    const auto a = learner->explore(x);
    const float e = a(0) - bandit_optimum(x);
    learner->observe(x, a, -e * e, x, true);
    learner->update();
  }
  return bandit_error(*learner);
}

// Bound 1 on the action, |a*| <= 0.75. After 4000 steps the policy error on the grid must be
// below 0.05 RMS and 0.12 at worst (5 % and 12 % of the bound; the untrained actor's RMS error
// is about 0.3). Seeds 1-6 gave RMS 0.019-0.030 and worst 0.049-0.074 when this was written.
TEST(DdpgLearning, BanditReachesTheClosedFormOptimalAction) {
  for (const std::uint64_t seed : {1u, 2u}) {
    const auto e = train_bandit(false, seed);
    EXPECT_LT(e.rms, 0.05f) << "DDPG seed " << seed;
    EXPECT_LT(e.worst, 0.12f) << "DDPG seed " << seed;
  }
}
TEST(DdpgLearning, Td3BanditReachesTheClosedFormOptimalAction) {
  const auto e = train_bandit(true, 3);
  EXPECT_LT(e.rms, 0.05f);
  EXPECT_LT(e.worst, 0.12f);
}

struct ScalarLqr {
  double b = 0.1, q = 1.0, r = 0.1, gamma = 0.9;
  // Discounted Riccati: P = q + gamma P - (gamma b P)^2 / (r + gamma b^2 P), K = gamma b P / (r + gamma b^2 P).
  [[nodiscard]] double gain() const {
    double p = q;
    for (int i = 0; i < 10000; ++i) p = q + gamma * p - (gamma * b * p) * (gamma * b * p) / (r + gamma * b * b * p);
    return gamma * b * p / (r + gamma * b * b * p);
  }
};

constexpr int kLqrSteps = 6000;
constexpr int kLqrEpisode = 5;  // short episodes spread the states over [-1, 1]
double train_lqr(bool td3, std::uint64_t seed) {
  const ScalarLqr lqr;
  DdpgSettings<float> s;
  s.action_bound = 4.0f;
  s.discount = static_cast<float>(lqr.gamma);
  s.warmup_steps = 500;
  s.actor_learning_rate = 1e-3f;
  s.critic_learning_rate = 2e-3f;
  s.target_smoothing = 0.01f;
  s.noise.kind = NoiseKind::Gaussian;
  s.noise.scale = 0.15f;
  s.twin_delayed = td3;
  s.seed = seed;
  using Learner = Ddpg<float, SmallActor<1>, SmallCritic<1>, 8192, 32>;
  auto learner = std::make_unique<Learner>(s);
  RandomEngine env(seed + 2000);
  Eigen::Matrix<float, 1, 1> x;
  for (int k = 0; k < kLqrSteps; ++k) {
    if (k % kLqrEpisode == 0) x(0) = static_cast<float>(2 * env.uniform() - 1);
    const auto a = learner->explore(x);
    const Eigen::Matrix<float, 1, 1> next = x + static_cast<float>(lqr.b) * a;
    const float reward = -static_cast<float>(lqr.q) * x(0) * x(0) - static_cast<float>(lqr.r) * a(0) * a(0);
    learner->observe(x, a, reward, next, false);  // time limit: not terminal
    learner->update();
    x = next;
  }
  // Least-squares gain of the learned policy on [-1, 1]: K_hat = -sum mu(x) x / sum x^2.
  double num = 0, den = 0;
  for (int i = -20; i <= 20; ++i) {
    const Eigen::Matrix<float, 1, 1> xi(0.05f * static_cast<float>(i));
    num += static_cast<double>(learner->act(xi)(0)) * xi(0);
    den += static_cast<double>(xi(0)) * xi(0);
  }
  const double k_hat = -num / den;
  return std::abs(k_hat - lqr.gain()) / lqr.gain();
}

// After 6000 steps the learned gain must be within 10 % of the Riccati gain (K = 2.278 here;
// the untrained actor's gain is about 0). Seeds 1-6 gave 0.1 % - 5.2 % when this was written.
TEST(DdpgLearning, ScalarLqrReachesTheRiccatiGain) {
  EXPECT_LT(train_lqr(false, 1), 0.10);
  EXPECT_LT(train_lqr(false, 3), 0.10);
}
TEST(DdpgLearning, Td3ScalarLqrReachesTheRiccatiGain) {
  EXPECT_LT(train_lqr(true, 2), 0.10);
}

}  // namespace
}  // namespace rlmpc
