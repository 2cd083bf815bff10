// ExplorationNoise: Gaussian and Ornstein-Uhlenbeck against their defining recursions and
// closed-form moments, scale decay, reset and settings validation.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "rlmpc/rl/exploration_noise.hpp"

namespace rlmpc {
namespace {

TEST(ExplorationNoise, GaussianIsScaledStandardNormalFromTheSeed) {
  NoiseSettings<double> s;
  s.kind = NoiseKind::Gaussian;
  s.scale = 0.7;
  ExplorationNoise<double, 2> noise(s, 11);
  RandomEngine reference(11);
  for (int t = 0; t < 50; ++t) {
    const auto n = noise.sample();
    for (int i = 0; i < 2; ++i) EXPECT_DOUBLE_EQ(n(i), 0.7 * reference.normal());
  }
}

TEST(ExplorationNoise, GaussianMoments) {
  NoiseSettings<float> s;
  s.kind = NoiseKind::Gaussian;
  s.scale = 0.3f;
  ExplorationNoise<float, 1> noise(s, 5);
  constexpr int kDraws = 100000;
  double sum = 0, sum2 = 0;
  for (int t = 0; t < kDraws; ++t) {
    const double v = noise.sample()(0);
    sum += v;
    sum2 += v * v;
  }
  const double var = 0.09;
  EXPECT_NEAR(sum / kDraws, 0.0, 5.0 * std::sqrt(var / kDraws));
  EXPECT_NEAR(sum2 / kDraws, var, 5.0 * var * std::sqrt(2.0 / kDraws));
}

TEST(ExplorationNoise, OrnsteinUhlenbeckFollowsItsEulerMaruyamaRecursion) {
  NoiseSettings<double> s;
  s.kind = NoiseKind::OrnsteinUhlenbeck;
  s.scale = 0.4;
  s.theta = 0.15;
  s.time_step = 0.01;
  s.mean = 0.1;
  ExplorationNoise<double, 1> noise(s, 8);
  RandomEngine reference(8);
  double x = s.mean;
  for (int t = 0; t < 200; ++t) {
    x += s.theta * (s.mean - x) * s.time_step + s.scale * std::sqrt(s.time_step) * reference.normal();
    EXPECT_NEAR(noise.sample()(0), x, 1e-12);
  }
}

TEST(ExplorationNoise, OrnsteinUhlenbeckStationaryVarianceAndAutocorrelation) {
  // N_{t+1} = phi N_t + sigma sqrt(dt) xi with phi = 1 - theta dt: AR(1), stationary variance
  // sigma^2 dt / (1 - phi^2) and lag-1 autocorrelation phi. theta dt = 0.1 mixes fast enough
  // for a tight estimate (about 10^4 effective samples out of 2 10^5).
  NoiseSettings<double> s;
  s.kind = NoiseKind::OrnsteinUhlenbeck;
  s.scale = 0.5;
  s.theta = 10.0;
  s.time_step = 0.01;
  ExplorationNoise<double, 1> noise(s, 21);
  const double phi = 1.0 - s.theta * s.time_step;
  const double var = s.scale * s.scale * s.time_step / (1.0 - phi * phi);
  for (int t = 0; t < 1000; ++t) noise.sample();  // burn-in from N_0 = 0
  constexpr int kDraws = 200000;
  double prev = noise.value()(0), sum2 = 0, lag = 0;
  for (int t = 0; t < kDraws; ++t) {
    const double v = noise.sample()(0);
    sum2 += v * v;
    lag += v * prev;
    prev = v;
  }
  const double effective = kDraws * (1 - phi) / (1 + phi);
  EXPECT_NEAR(sum2 / kDraws, var, 5.0 * var * std::sqrt(2.0 / effective));
  EXPECT_NEAR(lag / sum2, phi, 5.0 * std::sqrt((1 - phi * phi) / kDraws) + 5.0 / effective);
}

TEST(ExplorationNoise, ScaleDecaysPerStepAndPerEpisodeDownToItsFloor) {
  NoiseSettings<double> s;
  s.kind = NoiseKind::Gaussian;
  s.scale = 1.0;
  s.step_decay = 0.99;
  s.episode_decay = 0.5;
  s.min_scale = 0.05;
  ExplorationNoise<double, 1> noise(s, 1);
  for (int t = 0; t < 10; ++t) noise.sample();
  EXPECT_NEAR(noise.scale(), std::pow(0.99, 10), 1e-12);
  noise.reset();
  EXPECT_NEAR(noise.scale(), 0.5 * std::pow(0.99, 10), 1e-12);
  for (int e = 0; e < 10; ++e) noise.reset();
  EXPECT_DOUBLE_EQ(noise.scale(), 0.05);
  noise.set_scale(0.01);
  EXPECT_DOUBLE_EQ(noise.scale(), 0.05);
}

TEST(ExplorationNoise, ResetRestartsOrnsteinUhlenbeckAtItsMean) {
  NoiseSettings<float> s;
  s.kind = NoiseKind::OrnsteinUhlenbeck;
  s.mean = 0.25f;
  ExplorationNoise<float, 3> noise(s, 2);
  for (int t = 0; t < 10; ++t) noise.sample();
  EXPECT_NE(noise.value()(0), 0.25f);
  noise.reset();
  EXPECT_TRUE((noise.value().array() == 0.25f).all());
}

TEST(ExplorationNoise, NoneIsZero) {
  NoiseSettings<float> s;
  s.kind = NoiseKind::None;
  ExplorationNoise<float, 2> noise(s, 2);
  for (int t = 0; t < 5; ++t) EXPECT_TRUE(noise.sample().isZero());
}

TEST(ExplorationNoise, RejectsInvalidSettings) {
  NoiseSettings<double> s;
  s.scale = -1;
  EXPECT_THROW((ExplorationNoise<double, 1>(s)), std::invalid_argument);
  s = {};
  s.time_step = 0;
  EXPECT_THROW((ExplorationNoise<double, 1>(s)), std::invalid_argument);
  s = {};
  s.step_decay = 1.5;
  EXPECT_THROW((ExplorationNoise<double, 1>(s)), std::invalid_argument);
  s = {};
  s.episode_decay = 0;
  EXPECT_THROW((ExplorationNoise<double, 1>(s)), std::invalid_argument);
  s = {};
  s.scale = std::nan("");
  EXPECT_THROW((ExplorationNoise<double, 1>(s)), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
