// ZOH discretization against closed forms and against a fine RK4 integration of the linear ODE.
#include <gtest/gtest.h>

#include <cmath>

#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/rk4.hpp"
#include "rlmpc/model/zoh_discretization.hpp"

namespace rlmpc {
namespace {

TEST(ZohDiscretization, ScalarSystemMatchesClosedForm) {
  // x' = a x + b u  =>  A = e^{aT}, B = (e^{aT} - 1) / a * b.
  for (double a : {-3.0, -0.5, 0.7, 2.0}) {
    ContinuousLtiModel<1, 1> model;
    model.A(0, 0) = a;
    model.B(0, 0) = 1.5;
    const double T = 0.1;
    const auto d = discretize_zoh(model, T);
    EXPECT_NEAR(d.A(0, 0), std::exp(a * T), 1e-14);
    EXPECT_NEAR(d.B(0, 0), (std::exp(a * T) - 1.0) / a * 1.5, 1e-14);
    EXPECT_EQ(d.sample_time, T);
  }
}

TEST(ZohDiscretization, DoubleIntegratorMatchesClosedForm) {
  ContinuousLtiModel<2, 1> model;
  model.A << 0, 1, 0, 0;
  model.B << 0, 1;
  const double T = 0.25;
  const auto d = discretize_zoh(model, T);
  EXPECT_NEAR(d.A(0, 0), 1.0, 1e-15);
  EXPECT_NEAR(d.A(0, 1), T, 1e-15);
  EXPECT_NEAR(d.A(1, 0), 0.0, 1e-15);
  EXPECT_NEAR(d.A(1, 1), 1.0, 1e-15);
  EXPECT_NEAR(d.B(0), T * T / 2, 1e-15);
  EXPECT_NEAR(d.B(1), T, 1e-15);
}

TEST(ZohDiscretization, RotationMatchesClosedForm) {
  // x' = [[0, w], [-w, 0]] x + [0; 1] u: A is a rotation by wT,
  // B = int_0^T [sin(w s); cos(w s)] ds = [(1 - cos wT) / w; sin(wT) / w].
  const double w = 3.0;
  const double T = 0.2;
  ContinuousLtiModel<2, 1> model;
  model.A << 0, w, -w, 0;
  model.B << 0, 1;
  const auto d = discretize_zoh(model, T);
  EXPECT_NEAR(d.A(0, 0), std::cos(w * T), 1e-14);
  EXPECT_NEAR(d.A(0, 1), std::sin(w * T), 1e-14);
  EXPECT_NEAR(d.A(1, 0), -std::sin(w * T), 1e-14);
  EXPECT_NEAR(d.A(1, 1), std::cos(w * T), 1e-14);
  EXPECT_NEAR(d.B(0), (1 - std::cos(w * T)) / w, 1e-14);
  EXPECT_NEAR(d.B(1), std::sin(w * T) / w, 1e-14);
}

// The linear pendulum ODE, so RK4 can integrate it independently of the matrix exponential.
struct LinearOde {
  ContinuousLtiModel<4, 1> model;
  [[nodiscard]] Eigen::Vector4d derivative(const Eigen::Vector4d& x,
                                           const Eigen::Matrix<double, 1, 1>& u) const {
    return model.A * x + model.B * u;
  }
};

TEST(ZohDiscretization, PendulumMatchesFineRk4OfLinearOde) {
  const LinearOde ode{QubeServo2<double>{}.linearized()};
  const double T = 0.01;
  const auto d = discretize_zoh(ode.model, T);
  // Column j of A is the response to x0 = e_j with u = 0; B is the response to x0 = 0, u = 1.
  const Eigen::Matrix<double, 1, 1> zero = Eigen::Matrix<double, 1, 1>::Zero();
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector4d column = rk4_integrate(ode, Eigen::Vector4d(Eigen::Vector4d::Unit(j)), zero, T, 1000);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(d.A(i, j), column(i), 1e-11 * (1 + std::abs(column(i)))) << i << "," << j;
    }
  }
  const Eigen::Vector4d b = rk4_integrate(ode, Eigen::Vector4d::Zero().eval(),
                                          Eigen::Matrix<double, 1, 1>::Ones().eval(), T, 1000);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(d.B(i), b(i), 1e-11 * (1 + std::abs(b(i))));
}

TEST(ZohDiscretization, FloatModelIsRoundedFromDouble) {
  const auto linear_d = QubeServo2<double>{}.linearized();
  const auto linear_f = QubeServo2<float>{}.linearized();
  const auto d = discretize_zoh(linear_d, 0.01);
  const auto f = discretize_zoh(linear_f, 0.01f);
  EXPECT_LT((f.A.cast<double>() - d.A).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((f.B.cast<double>() - d.B).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(ZohDiscretization, RejectsBadSampleTimeAndNonFiniteModels) {
  ContinuousLtiModel<1, 1> model;
  EXPECT_THROW((void)discretize_zoh(model, 0.0), std::invalid_argument);
  EXPECT_THROW((void)discretize_zoh(model, -0.01), std::invalid_argument);
  EXPECT_THROW((void)discretize_zoh(model, std::nan("")), std::invalid_argument);
  model.A(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)discretize_zoh(model, 0.01), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
