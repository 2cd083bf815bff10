// RK4 against closed-form solutions: fourth-order convergence on x' = -x + u.
#include <gtest/gtest.h>

#include <cmath>

#include "rlmpc/model/rk4.hpp"

namespace rlmpc {
namespace {

struct FirstOrderLag {
  [[nodiscard]] Eigen::Matrix<double, 1, 1> derivative(const Eigen::Matrix<double, 1, 1>& x,
                                                       const Eigen::Matrix<double, 1, 1>& u) const {
    return u - x;
  }
};

TEST(Rk4, FirstOrderLagMatchesExponential) {
  const Eigen::Matrix<double, 1, 1> x0 = Eigen::Matrix<double, 1, 1>::Constant(2.0);
  const Eigen::Matrix<double, 1, 1> u = Eigen::Matrix<double, 1, 1>::Constant(0.5);
  const double t = 1.0;
  const double exact = 0.5 + (2.0 - 0.5) * std::exp(-t);
  const double e10 = std::abs(rk4_integrate(FirstOrderLag{}, x0, u, t, 10)(0) - exact);
  const double e20 = std::abs(rk4_integrate(FirstOrderLag{}, x0, u, t, 20)(0) - exact);
  EXPECT_LT(e10, 1e-6);
  // Halving the step divides the error by about 2^4 = 16 for a fourth-order method.
  EXPECT_GT(e10 / e20, 14.0);
  EXPECT_LT(e10 / e20, 18.0);
}

TEST(Rk4, NonPositiveSubstepsMeanOneStep) {
  const Eigen::Matrix<double, 1, 1> x0 = Eigen::Matrix<double, 1, 1>::Constant(1.0);
  const Eigen::Matrix<double, 1, 1> u = Eigen::Matrix<double, 1, 1>::Zero();
  EXPECT_EQ(rk4_integrate(FirstOrderLag{}, x0, u, 0.1, 0)(0),
            rk4_integrate(FirstOrderLag{}, x0, u, 0.1, 1)(0));
}

}  // namespace
}  // namespace rlmpc
