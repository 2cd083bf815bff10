// The derivative filter against closed forms: the bilinear-transform frequency response of the
// continuous filter, exact recovery of a ramp's slope, and tracking of a quantized sinusoid
// within a bound derived from the filter's lag and its l1 gain on the quantization error.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "test_policies.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/io/state_estimator.hpp"

namespace rlmpc {
namespace {

using test::kTs;

// H_c(s) = w_n^2 s / (s^2 + 2 zeta w_n s + w_n^2).
std::complex<double> continuous_response(double w, double wn, double zeta) {
  const std::complex<double> s(0.0, w);
  return wn * wn * s / (s * s + 2 * zeta * wn * s + wn * wn);
}

TEST(DerivativeFilter, SteadySinusoidMatchesTheTustinResponse) {
  const DerivativeFilterSettings<double> settings;  // w_n = 100, zeta = 0.9
  const double wn = settings.bandwidth;
  const double c = 2 / kTs;
  for (double w : {0.5, 2.0, 13.6, 60.0, 200.0}) {
    DerivativeFilter<double> filter(settings);
    filter.reset(0.0);
    // Tustin maps the digital frequency w to the analog frequency c tan(w Ts / 2).
    const std::complex<double> h = continuous_response(c * std::tan(w * kTs / 2), wn, settings.damping);
    double max_error = 0;
    for (int k = 0; k < 400; ++k) {
      const double t = k * kTs;
      const double v = filter.update(std::sin(w * t));
      const double expected = std::abs(h) * std::sin(w * t + std::arg(h));
      if (t >= 1.0) max_error = std::max(max_error, std::abs(v - expected));
    }
    EXPECT_LT(max_error, 1e-9 * std::max(1.0, std::abs(h))) << "w = " << w;
  }
}

// The digital filter's peak (phase 0) sits at the warped natural frequency (2/Ts) atan(w_n Ts/2).
TEST(DerivativeFilter, PhaseCrossesZeroAtTheWarpedNaturalFrequency) {
  const DerivativeFilterSettings<double> settings;
  const double wd = 2 / kTs * std::atan(settings.bandwidth * kTs / 2);
  EXPECT_NEAR(wd, 92.7295, 1e-4);
  for (double w : {wd * 0.999, wd * 1.001}) {
    DerivativeFilter<double> filter(settings);
    filter.reset(0.0);
    // correlate the steady output with sin and cos of the input frequency
    double in_phase = 0, quadrature = 0;
    for (int k = 0; k < 20000; ++k) {
      const double v = filter.update(std::sin(w * k * kTs));
      if (k >= 1000) {
        in_phase += v * std::sin(w * k * kTs);
        quadrature += v * std::cos(w * k * kTs);
      }
    }
    // below the peak the band-pass leads (cos component > 0), above it lags
    EXPECT_EQ(quadrature > 0, w < wd) << w;
    EXPECT_GT(in_phase, 0);
  }
}

TEST(DerivativeFilter, RecoversTheSlopeOfARamp) {
  for (double slope : {-3.0, 0.25, 7.5}) {
    DerivativeFilter<double> filter;
    filter.reset(1.0);
    double v = 0;
    for (int k = 0; k < 200; ++k) v = filter.update(1.0 + slope * k * kTs);
    EXPECT_NEAR(v, slope, 1e-9 * std::abs(slope));
  }
}

TEST(DerivativeFilter, RejectsBadSettings) {
  EXPECT_THROW(DerivativeFilter<double>({400.0, 0.9, 0.01}), std::invalid_argument);  // > pi/Ts
  EXPECT_THROW(DerivativeFilter<double>({100.0, 0.0, 0.01}), std::invalid_argument);
  EXPECT_THROW(DerivativeFilter<double>({100.0, 0.9, 0.0}), std::invalid_argument);
}

// The estimate of a quantized sinusoid A sin(w t) stays within
//   A |H(j w_a) - j w|           (filter lag/gain error, closed form)
// + (q / 2) sum_k |h_k|          (worst case of the +-q/2 quantization error through the filter)
// of the true velocity A w cos(w t) after the transient.
TEST(StateEstimator, TracksAQuantizedSinusoidWithinTheDerivedBound) {
  const DerivativeFilterSettings<double> settings;
  const double q = kQubeEncoderResolution<double>;
  const double wn = settings.bandwidth;
  const double c = 2 / kTs;
  double l1 = 0;
  {
    DerivativeFilter<double> impulse(settings);
    impulse.reset(0.0);
    for (int k = 0; k < 2000; ++k) l1 += std::abs(impulse.update(k == 0 ? 1.0 : 0.0));
  }
  struct Case {
    double amplitude, w;
  };
  for (const Case cs : {Case{1.0, 1.0}, Case{0.05, 6.0}, Case{0.3, 13.6}}) {
    StateEstimator<double> estimator(settings);
    const auto quantize = [q](double angle) { return std::round(angle / q) * q; };
    estimator.reset(quantize(0.0), quantize(0.0));
    const std::complex<double> h = continuous_response(c * std::tan(cs.w * kTs / 2), wn, settings.damping);
    const double bound = cs.amplitude * std::abs(h - std::complex<double>(0.0, cs.w)) + q / 2 * l1;
    double max_error = 0;
    for (int k = 0; k < 1000; ++k) {
      const double t = k * kTs;
      const double y = cs.amplitude * std::sin(cs.w * t);
      const auto& x = estimator.update(quantize(y), quantize(-y));
      EXPECT_NEAR(x(0), y, q / 2 + 1e-12);
      if (t >= 0.5) {
        const double v = cs.amplitude * cs.w * std::cos(cs.w * t);
        max_error = std::max({max_error, std::abs(x(2) - v), std::abs(x(3) + v)});
      }
    }
    EXPECT_LE(max_error, bound) << "A = " << cs.amplitude << ", w = " << cs.w;
    // The figure docs/io.md quotes for the arm on sin(t): the bound itself is below 0.3 rad/s.
    if (cs.w == 1.0) {
      EXPECT_LT(bound, 0.3);
    }
    std::printf("A=%.2f w=%.1f: max velocity error %.4f rad/s (bound %.4f, l1 gain %.2f)\n",
                cs.amplitude, cs.w, max_error, bound, l1);
  }
}

TEST(StateEstimator, FloatMatchesDouble) {
  StateEstimator<double> ed;
  StateEstimator<float> ef;
  ed.reset(0.1, -0.05);
  ef.reset(0.1f, -0.05f);
  for (int k = 0; k < 500; ++k) {
    const double t = k * kTs;
    const auto& xd = ed.update(0.1 + std::sin(t), -0.05 + 0.1 * std::sin(3 * t));
    const auto& xf = ef.update(static_cast<float>(0.1 + std::sin(t)),
                               static_cast<float>(-0.05 + 0.1 * std::sin(3 * t)));
    ASSERT_LT((xd - xf.cast<double>()).cwiseAbs().maxCoeff(), 2e-4);
  }
}

}  // namespace
}  // namespace rlmpc
