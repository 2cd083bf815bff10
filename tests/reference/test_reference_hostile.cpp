// Hostile indices and sizes for the reference module (docs/reliability.md): a tracked state
// outside the window, a row outside the window, a run-time sized output of the wrong size.
// Nothing may be written or read out of bounds (run under AddressSanitizer in CI); the call
// reports it and leaves NaN where a policy would otherwise read garbage.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "rlmpc/reference/downsampler.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "rlmpc/reference/window_extrapolator.hpp"

namespace rlmpc {
namespace {

// The window sits inside a larger block so that a write past its end would land in the
// guard cells (and AddressSanitizer sees any write beyond the block).
struct HostileGuardedWindow {
  Eigen::Matrix<double, 4, 51> window = Eigen::Matrix<double, 4, 51>::Constant(7.0);
  Eigen::Matrix<double, 4, 51> guard = Eigen::Matrix<double, 4, 51>::Constant(7.0);
};

TEST(HostileHorizonWindow, TrackedStateOutsideTheWindowWritesNothingOutOfBounds) {
  for (const int row : {4, 5, 1000, -1, -1000, std::numeric_limits<int>::max(), std::numeric_limits<int>::min()}) {
    HostileGuardedWindow g;
    EXPECT_FALSE(fill_horizon_window(SineReference<double>{}, 0.3, 0.01, g.window, row)) << row;
    EXPECT_TRUE(g.window.array().isNaN().all()) << row;  // a policy fed it refuses it
    EXPECT_TRUE((g.guard.array() == 7.0).all()) << row;
  }
  HostileGuardedWindow g;
  EXPECT_TRUE(fill_horizon_window(SineReference<double>{}, 0.3, 0.01, g.window, 3));
  EXPECT_EQ(g.window(3, 0), std::sin(0.3));
  EXPECT_EQ(g.window.topRows<3>().cwiseAbs().maxCoeff(), 0.0);
}

TEST(HostileHorizonWindow, CompileTimeTrackedStateMatchesTheRunTimeOne) {
  Eigen::Matrix<double, 4, 51> a;
  Eigen::Matrix<double, 4, 51> b;
  fill_horizon_window<2>(SineReference<double>{0.7, 2.0, 0.1, 0.0}, 1.5, 0.01, a);
  ASSERT_TRUE(fill_horizon_window(SineReference<double>{0.7, 2.0, 0.1, 0.0}, 1.5, 0.01, b, 2));
  EXPECT_EQ(a, b);
}

TEST(HostileDownsampler, RowOutsideTheWindowReadsNothing) {
  const Eigen::Matrix<double, 2, 51> window = Eigen::Matrix<double, 2, 51>::Ones();
  Eigen::Matrix<double, 6, 1> points = Eigen::Matrix<double, 6, 1>::Zero();
  for (const int row : {2, -1, 99}) {
    EXPECT_FALSE((Downsampler<50, 10>::downsample_row(window, row, points))) << row;
    EXPECT_TRUE(points.array().isNaN().all()) << row;
  }
  EXPECT_TRUE((Downsampler<50, 10>::downsample_row(window, 1, points)));
  EXPECT_TRUE((points.array() == 1.0).all());
}

TEST(HostileWindowExtrapolator, RunTimeSizedOutputOfTheWrongSizeIsLeftUntouched) {
  const WindowExtrapolator<50, 10> e;
  const WindowExtrapolator<50, 10>::Points points = WindowExtrapolator<50, 10>::Points::LinSpaced(0.0, 5.0);
  Eigen::VectorXd small = Eigen::VectorXd::Constant(10, 3.0);
  Eigen::Matrix<double, 60, 1> storage = Eigen::Matrix<double, 60, 1>::Constant(3.0);
  EXPECT_FALSE(e.regenerate(points, small));
  EXPECT_TRUE((small.array() == 3.0).all());
  // A run-time sized block of 60 entries (one too many would already be wrong).
  EXPECT_FALSE(e.regenerate(points, storage.segment(0, 60)));
  EXPECT_TRUE((storage.array() == 3.0).all());
  EXPECT_TRUE(e.regenerate(points, storage.segment(0, 51)));
  EXPECT_NEAR(storage(50), 5.0, 1e-12);
  EXPECT_EQ(storage(51), 3.0);
}

}  // namespace
}  // namespace rlmpc
