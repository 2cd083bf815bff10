// control/lqr_network.hpp: the discrete LQR gain against the closed-form scalar solution and the
// Riccati equation's residual on the QUBE, and the LQR-as-network against the law it writes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "rlmpc/control/lqr_network.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/rl/ddpg.hpp"
#include "rlmpc/rl/random.hpp"

namespace rlmpc {
namespace {

// x+ = a x + b u: the Riccati equation p = q + a^2 p - a^2 b^2 p^2 / (r + b^2 p) is the quadratic
// b^2 p^2 + (r (1 - a^2) - q b^2) p - q r = 0, whose positive root gives k = a b p / (r + b^2 p).
TEST(DiscreteLqrGain, MatchesTheClosedFormScalarSolution) {
  for (const double a : {0.5, 1.0, 1.3}) {
    const double b = 0.7, q = 2.0, r = 0.3;
    DiscreteLtiModel<1, 1> model;
    model.A(0, 0) = a;
    model.B(0, 0) = b;
    const double c1 = r * (1 - a * a) - q * b * b;
    const double p = (-c1 + std::sqrt(c1 * c1 + 4 * b * b * q * r)) / (2 * b * b);
    const double k = a * b * p / (r + b * b * p);
    const auto gain = discrete_lqr_gain(model, Eigen::Matrix<double, 1, 1>::Constant(q), Eigen::Matrix<double, 1, 1>::Constant(r));
    EXPECT_NEAR(gain(0, 0), k, 1e-10 * std::abs(k)) << "a = " << a;
  }
}

TEST(DiscreteLqrGain, SolvesTheRiccatiEquationOfTheQubeAndStabilises) {
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), 0.01);
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q.diagonal() << 5, 5, 0, 0;
  const Eigen::Matrix<double, 1, 1> r = Eigen::Matrix<double, 1, 1>::Constant(0.5);
  const Eigen::RowVector4d k = discrete_lqr_gain(model, q, r);
  // Closed loop A - B K: every eigenvalue strictly inside the unit circle (the open loop has the
  // upright pendulum's unstable pole outside it).
  const Eigen::Matrix4d closed = model.A - model.B * k;
  EXPECT_GT(model.A.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT(closed.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  // P from the Lyapunov form of the optimum, P = Q + K' R K + (A - B K)' P (A - B K), iterated;
  // K must equal (R + B' P B)^-1 B' P A for that P (the stationarity condition).
  Eigen::Matrix4d p = q;
  for (int i = 0; i < 100000; ++i) p = q + k.transpose() * r * k + closed.transpose() * p * closed;
  const Eigen::RowVector4d k_from_p = (model.B.transpose() * p * model.A) / (r(0, 0) + (model.B.transpose() * p * model.B)(0, 0));
  EXPECT_LT((k_from_p - k).cwiseAbs().maxCoeff(), 1e-8 * k.cwiseAbs().maxCoeff());
}

TEST(DiscreteLqrGain, RefusesAnUncontrollableUnstableSystem) {
  DiscreteLtiModel<1, 1> model;
  model.A(0, 0) = 2.0;  // unstable, and u has no effect
  model.B(0, 0) = 0.0;
  EXPECT_THROW((void)discrete_lqr_gain(model, Eigen::Matrix<double, 1, 1>::Constant(1.0), Eigen::Matrix<double, 1, 1>::Constant(1.0)),
               std::runtime_error);
  EXPECT_THROW((void)discrete_lqr_gain(model, Eigen::Matrix<double, 1, 1>::Constant(1.0), Eigen::Matrix<double, 1, 1>::Zero()),
               std::invalid_argument);
}

// The network equals bound tanh(-K (x - [c0 0 0 0]) / bound) for random inputs, with and without
// an input normalisation; inputs after c0 do not matter.
TEST(LqrTrackingNetwork, EqualsTheLawItWrites) {
  using Net = DdpgActor<double, 10, 1, 16>;
  const Eigen::RowVector4d k(-1.5, 20.0, -1.2, 1.8);
  Net::Input scale;
  scale << 1.0, 5.0, 0.2, 0.1, 2.0, 1, 1, 1, 1, 1;
  RandomEngine rng(5);
  for (const bool scaled : {false, true}) {
    const Net net = scaled ? lqr_tracking_network<Net>(k, 12.0, scale) : lqr_tracking_network<Net>(k, 12.0);
    for (int trial = 0; trial < 200; ++trial) {
      Net::Input s;
      for (int i = 0; i < 10; ++i) s(i) = 2 * rng.normal();
      const Eigen::Vector4d e(s(0) - s(4), s(1), s(2), s(3));
      const double expected = 12.0 * std::tanh(-k.dot(e) / 12.0);
      // The library's tanh is within 1e-8 of std::tanh in double (nn/activation.hpp), times 12 V.
      EXPECT_NEAR(net.forward(s)(0), expected, 12.0 * 1e-8 + 1e-12) << "trial " << trial << " scaled " << scaled;
    }
  }
}

TEST(LqrTrackingNetwork, RefusesABadBoundOrScale) {
  using Net = DdpgActor<float, 10, 1, 8>;
  const Eigen::RowVector4d k(-1.0, 10.0, -1.0, 1.0);
  EXPECT_THROW((void)lqr_tracking_network<Net>(k, 0.0f), std::invalid_argument);
  EXPECT_THROW((void)lqr_tracking_network<Net>(k, std::numeric_limits<float>::infinity()), std::invalid_argument);
  Net::Input scale = Net::Input::Ones();
  scale(2) = 0.0f;
  EXPECT_THROW((void)lqr_tracking_network<Net>(k, 12.0f, scale), std::invalid_argument);
  scale(2) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW((void)lqr_tracking_network<Net>(k, 12.0f, scale), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
