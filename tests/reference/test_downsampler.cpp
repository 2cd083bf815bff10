// Downsampler: the kept points are exactly the columns 0, F, 2F, ..., N of the window.
#include <gtest/gtest.h>

#include <type_traits>

#include "rlmpc/reference/downsampler.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

template <typename T, typename = void>
struct IsComplete : std::false_type {};
template <typename T>
struct IsComplete<T, std::void_t<decltype(sizeof(T))>> : std::true_type {};

TEST(Downsampler, PaperSizes) {
  static_assert(Downsampler<50, 10>::kPoints == 6, "paper: N = 50, factor 10 -> C = 6");
  static_assert(Downsampler<50, 1>::kPoints == 51);
  static_assert(Downsampler<50, 50>::kPoints == 2);
  static_assert(Downsampler<50, 25>::kPoints == 3);
  SUCCEED();
}

TEST(Downsampler, KeepsEveryFactorthPointOfTheSignal) {
  const SineReference<double> sine{1.3, 2.0, 0.4, 0.1};
  const double t = 0.37;
  const double ts = 0.01;
  Eigen::Matrix<double, 4, 51> window;
  fill_horizon_window(sine, t, ts, window, 0);
  Eigen::Matrix<double, 4, 6> points;
  Downsampler<50, 10>::downsample(window, points);
  Eigen::Matrix<double, 6, 1> row;
  Downsampler<50, 10>::downsample_row(window, 0, row);
  for (int j = 0; j < 6; ++j) {
    // Independent: f_ref(t + j * CTs) with CTs = 10 Ts.
    EXPECT_DOUBLE_EQ(points(0, j), sine.value(t + j * 10 * ts));
    EXPECT_DOUBLE_EQ(row(j), points(0, j));
    for (int r = 1; r < 4; ++r) EXPECT_EQ(points(r, j), 0.0);
  }
  EXPECT_DOUBLE_EQ(row(5), sine.value(t + 50 * ts));  // the end of the horizon is kept
}

}  // namespace
}  // namespace rlmpc
