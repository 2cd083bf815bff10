// Window regeneration from the downsampled points: exact on linear signals (linear method) and
// on cubic polynomials (cubic method), reproduces the kept points, and is a partition of unity.
#include <gtest/gtest.h>

#include <cmath>

#include "rlmpc/reference/downsampler.hpp"
#include "rlmpc/reference/window_extrapolator.hpp"

namespace rlmpc {
namespace {

template <int N, int F>
void expect_exact(ExtrapolationMethod method, int degree) {
  using Extrapolator = WindowExtrapolator<N, F, double>;
  const Extrapolator extrapolator(method);
  const double ts = 0.01;
  const double t0 = 0.3;
  // p(t) = c0 + c1 t + c2 t^2 + c3 t^3 truncated to `degree`.
  const double c[4] = {0.4, -1.7, 2.3, -5.1};
  auto p = [&](double t) {
    double v = 0.0;
    for (int d = 0; d <= degree; ++d) v += c[d] * std::pow(t, d);
    return v;
  };
  Eigen::Matrix<double, 1, N + 1> window;
  for (int i = 0; i <= N; ++i) window(i) = p(t0 + i * ts);
  typename Extrapolator::Points points;
  Downsampler<N, F>::downsample_row(window, 0, points);
  Eigen::Matrix<double, 1, N + 1> regenerated;
  extrapolator.regenerate(points, regenerated);
  for (int i = 0; i <= N; ++i) EXPECT_NEAR(regenerated(i), window(i), 1e-12) << "column " << i;
}

TEST(WindowExtrapolator, LinearIsExactOnLinearSignals) {
  expect_exact<50, 10>(ExtrapolationMethod::Linear, 1);
  expect_exact<50, 25>(ExtrapolationMethod::Linear, 1);
  expect_exact<12, 3>(ExtrapolationMethod::Linear, 1);
}

TEST(WindowExtrapolator, CubicIsExactOnCubicSignals) {
  expect_exact<50, 10>(ExtrapolationMethod::Cubic, 3);
  expect_exact<50, 10>(ExtrapolationMethod::Cubic, 2);
  expect_exact<40, 10>(ExtrapolationMethod::Cubic, 3);  // C = 5
  expect_exact<30, 10>(ExtrapolationMethod::Cubic, 3);  // C = 4: one cubic for everything
}

TEST(WindowExtrapolator, LinearIsNotExactOnQuadraticsButCubicIs) {
  // The discriminating case: a parabola's midpoint is off the chord by c2 (h/2)^2.
  const WindowExtrapolator<50, 10> linear(ExtrapolationMethod::Linear);
  const WindowExtrapolator<50, 10> cubic(ExtrapolationMethod::Cubic);
  WindowExtrapolator<50, 10>::Points points;
  for (int j = 0; j < 6; ++j) points(j) = (0.1 * j) * (0.1 * j);  // t^2 at t = 0.1 j
  Eigen::Matrix<double, 1, 51> a;
  Eigen::Matrix<double, 1, 51> b;
  linear.regenerate(points, a);
  cubic.regenerate(points, b);
  EXPECT_NEAR(a(5) - 0.05 * 0.05, 0.05 * 0.05, 1e-12);  // chord midpoint: (0 + 0.01) / 2
  EXPECT_NEAR(b(5), 0.05 * 0.05, 1e-12);
}

TEST(WindowExtrapolator, ReproducesPointsAndWeightsSumToOne) {
  for (auto method : {ExtrapolationMethod::Linear, ExtrapolationMethod::Cubic}) {
    const WindowExtrapolator<50, 10> e(method);
    for (int i = 0; i <= 50; ++i) {
      EXPECT_NEAR(e.weights().row(i).sum(), 1.0, 1e-14);
      if (i % 10 == 0) {
        for (int j = 0; j < 6; ++j) EXPECT_NEAR(e.weights()(i, j), j == i / 10 ? 1.0 : 0.0, 1e-14);
      }
    }
  }
}

TEST(WindowExtrapolator, LinearNeverOvershootsASquareWaveJump) {
  const WindowExtrapolator<50, 10> e(ExtrapolationMethod::Linear);
  WindowExtrapolator<50, 10>::Points points;
  points << 1.9, 1.9, 1.9, -1.9, -1.9, -1.9;
  Eigen::Matrix<double, 1, 51> w;
  e.regenerate(points, w);
  EXPECT_LE(w.maxCoeff(), 1.9 + 1e-15);
  EXPECT_GE(w.minCoeff(), -1.9 - 1e-15);
}

TEST(WindowExtrapolator, CubicFallsBackToLinearWithFewPoints) {
  const WindowExtrapolator<50, 25> e(ExtrapolationMethod::Cubic);  // C = 3
  EXPECT_EQ(e.effective_method(), ExtrapolationMethod::Linear);
  expect_exact<50, 25>(ExtrapolationMethod::Cubic, 1);
}

}  // namespace
}  // namespace rlmpc
