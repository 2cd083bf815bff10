// Reference signals and the horizon window against their closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

TEST(ReferenceSignal, SineSquareStepConstant) {
  const SineReference<double> sine{0.8, 2.0, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(sine.value(0.3), 0.8 * std::sin(0.6));
  const SquareReference<double> square{1.9, 2.0, 0.0, 0.0};
  EXPECT_EQ(square.value(0.0), 1.9);
  EXPECT_EQ(square.value(0.99), 1.9);
  EXPECT_EQ(square.value(1.01), -1.9);
  EXPECT_EQ(square.value(2.01), 1.9);
  const StepReference<double> step{0.5, 1.0};
  EXPECT_EQ(step.value(0.999), 0.0);
  EXPECT_EQ(step.value(1.0), 0.5);
  EXPECT_EQ(ConstantReference<double>{0.25}.value(7.0), 0.25);
}

TEST(HorizonWindow, ColumnIIsTheReferenceAtTPlusITs) {
  const SineReference<double> sine{};
  Eigen::Matrix<double, 4, 51> window = Eigen::Matrix<double, 4, 51>::Constant(7.0);
  fill_horizon_window(sine, 1.25, 0.01, window, 1);
  for (int i = 0; i <= 50; ++i) {
    EXPECT_DOUBLE_EQ(window(1, i), std::sin(1.25 + i * 0.01));
    EXPECT_EQ(window(0, i), 0.0);
    EXPECT_EQ(window(2, i), 0.0);
    EXPECT_EQ(window(3, i), 0.0);
  }
}

}  // namespace
}  // namespace rlmpc
