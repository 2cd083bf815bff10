// Activations: the rational Tanh against std::tanh over the whole real line, its derivative
// identity, NaN propagation, and ReLU / Identity.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "rlmpc/nn/activation.hpp"

namespace rlmpc {
namespace {

// The bounds stated in activation.hpp and docs/nn.md.
constexpr double kFloatBound = 4e-7;
constexpr double kDoubleBound = 1e-8;

// The reference of the two error-bound sweeps: the C library's double tanh, whose own error (a
// few 1e-16) is eight orders of magnitude below either bound; the sweeps' worst errors are the
// same to all 17 digits against std::tanh in long double (x86-64). Not long double itself: on
// 64-bit ARM it is quadruple precision in software, and under qemu-user the float sweep took
// 33 s of it (docs/architecture.md, "Build time", session 16).
double reference_tanh(double x) { return std::tanh(x); }

TEST(Tanh, FloatErrorBoundOverEveryMagnitude) {
  // Every 97th positive float bit pattern, from 0 through denormals to FLT_MAX, and its negative.
  double worst = 0;
  for (std::uint32_t bits = 0; bits < 0x7f800000u; bits += 97) {
    const float x = std::bit_cast<float>(bits);
    const float y = Tanh::apply(x);
    const double e = std::abs(static_cast<double>(y) - reference_tanh(static_cast<double>(x)));
    worst = std::max(worst, e);
    ASSERT_EQ(Tanh::apply(-x), -y) << "odd symmetry at " << x;
    // The float rational rounds one ulp above 1 on parts of [8.1, 9]: the clamp must hold it.
    ASSERT_LE(std::abs(y), 1.0f) << "|tanh| > 1 at " << x;
  }
  EXPECT_LT(worst, kFloatBound);
  EXPECT_GT(worst, 0.0);  // it is an approximation: the test would notice a silent switch
}

TEST(Tanh, DoubleErrorBoundOverTheRealLine) {
  double worst = 0;
  for (double x = 0; x < 25; x += 1.3e-5) {
    const double e = std::abs(Tanh::apply(x) - reference_tanh(x));
    worst = std::max(worst, e);
    ASSERT_EQ(Tanh::apply(-x), -Tanh::apply(x));
  }
  for (double x : {30.0, 1e3, 1e100, std::numeric_limits<double>::max()}) {
    EXPECT_NEAR(Tanh::apply(x), 1.0, kDoubleBound);
    EXPECT_EQ(Tanh::apply(-x), -Tanh::apply(x));
  }
  EXPECT_LT(worst, kDoubleBound);
}

TEST(Tanh, InfinityAndNaN) {
  EXPECT_NEAR(Tanh::apply(std::numeric_limits<float>::infinity()), 1.0f, kFloatBound);
  EXPECT_NEAR(Tanh::apply(-std::numeric_limits<double>::infinity()), -1.0, kDoubleBound);
  EXPECT_TRUE(std::isnan(Tanh::apply(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(Tanh::apply(std::numeric_limits<double>::quiet_NaN())));
  // ReLU propagates NaN too (a NaN must reach the output, where the policies detect it).
  EXPECT_TRUE(std::isnan(ReLU::apply(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(ReLU::apply(std::numeric_limits<float>::quiet_NaN())));
}

TEST(Tanh, SmallArgumentsKeepRelativeAccuracy) {
  for (double x : {1e-30, 1e-10, 1e-5, 1e-3}) {
    EXPECT_NEAR(Tanh::apply(x) / std::tanh(x), 1.0, 5e-8) << x;
    EXPECT_NEAR(Tanh::apply(static_cast<float>(x)) / std::tanh(static_cast<float>(x)), 1.0f, 3e-7f) << x;
  }
}

// Backprop uses 1 - y^2; check it against a central difference of the approximation itself.
TEST(Tanh, DerivativeFromOutputMatchesTheApproximation) {
  double worst = 0;
  for (double x = -12; x < 12; x += 1e-3) {
    const double h = 1e-5;
    const double fd = (Tanh::apply(x + h) - Tanh::apply(x - h)) / (2 * h);
    worst = std::max(worst, std::abs(fd - Tanh::derivative_from_output(Tanh::apply(x))));
  }
  EXPECT_LT(worst, 1e-7);
  EXPECT_DOUBLE_EQ(TanhExact::derivative_from_output(std::tanh(0.7)), 1 - std::tanh(0.7) * std::tanh(0.7));
}

TEST(ReLU, ValuesAndDerivative) {
  EXPECT_EQ(ReLU::apply(2.5), 2.5);
  EXPECT_EQ(ReLU::apply(-2.5f), 0.0f);
  EXPECT_EQ(ReLU::apply(0.0), 0.0);
  EXPECT_EQ(ReLU::derivative_from_output(3.0), 1.0);
  EXPECT_EQ(ReLU::derivative_from_output(0.0f), 0.0f);
  EXPECT_EQ(Identity::apply(-4.0), -4.0);
  EXPECT_EQ(Identity::derivative_from_output(-4.0), 1.0);
  EXPECT_EQ(TanhExact::apply(0.3), std::tanh(0.3));
}

}  // namespace
}  // namespace rlmpc
