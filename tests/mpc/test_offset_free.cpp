// Offset-free MPC (mpc/offset_free_mpc.hpp) and its parts: zero steady-state error on a constant
// input disturbance (double integrator) and on a constant model gain error (a first-order lag
// whose plant B is 0.8 of the model's), and on a constant sensor bias (output disturbance), each
// with the nominal MPC's offset in the same loop against its closed-form limit; the estimate's
// closed-form limit; equality with the nominal MPC without mismatch; the Kalman gain against
// its Riccati equation; the target against its defining equations; hostile set-ups and NaN
// measurements.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

#include "rlmpc/core/policy.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/offset_free_estimator.hpp"
#include "rlmpc/mpc/offset_free_mpc.hpp"
#include "rlmpc/mpc/steady_state_kalman.hpp"
#include "rlmpc/mpc/target_calculation.hpp"

namespace rlmpc::offset_free_test {

constexpr int kH = 10;
using DiOffsetFree = OffsetFreeMpc<2, 1, kH, 1, double, 0>;  // double integrator, one disturbance
using DiMpc = Mpc<2, 1, kH, double, 0>;
using LagOffsetFree = OffsetFreeMpc<1, 1, kH, 1, double, 0>;  // first-order lag
using LagMpc = Mpc<1, 1, kH, double, 0>;
static_assert(Policy<DiOffsetFree>);
static_assert(Policy<LagOffsetFree>);

DiscreteLtiModel<2, 1, double> double_integrator(double h = 0.1) {
  DiscreteLtiModel<2, 1, double> m;
  m.A << 1, h, 0, 1;
  m.B << h * h / 2, h;
  m.sample_time = h;
  return m;
}

DiscreteLtiModel<1, 1, double> lag(double b = 0.1) {
  DiscreteLtiModel<1, 1, double> m;
  m.A << 0.9;
  m.B << b;
  m.sample_time = 0.1;
  return m;
}

MpcSettings<2, 1, double, 0> di_settings() {
  MpcSettings<2, 1, double, 0> s;
  s.state_weight.diagonal() << 1, 0;
  s.input_weight << 0.1;
  s.terminal_weight.diagonal() << 10, 1;
  s.alignment = CostAlignment::MatlabToolbox;
  s.input_lower << -2;
  s.input_upper << 2;
  return s;
}

MpcSettings<1, 1, double, 0> lag_settings() {
  MpcSettings<1, 1, double, 0> s;
  s.state_weight << 1;
  s.input_weight << 0.1;
  s.alignment = CostAlignment::MatlabToolbox;
  s.input_lower << -5;
  s.input_upper << 5;
  return s;
}

template <int NX, int ND>
OffsetFreeSettings<NX, 1, ND, double> tracking_first_state() {
  OffsetFreeSettings<NX, 1, ND, double> s;
  s.tracked_states = {0};
  return s;
}

template <typename W>
W constant_window(double r) {
  W w = W::Zero();
  w.row(0).setConstant(r);
  return w;
}

// u of the unconstrained nominal MPC is K_x x + K_r r for a window whose tracked row is r (the
// first rows of its plan maps); returns {K_x, K_r}.
template <typename M>
std::pair<Eigen::Matrix<double, 1, M::kStates>, double> nominal_gains(const M& mpc) {
  const auto& p = mpc.problem();
  const Eigen::Matrix<double, 1, M::kStates> kx = p.unconstrained_state_map().row(0);
  double kr = 0;  // referenced component 0 is the tracked state: columns 0..N-1
  EXPECT_EQ(p.referenced_state(0), 0);
  for (int i = 0; i < M::kHorizon; ++i) kr += p.unconstrained_reference_map(0)(0, i);
  return {kx, kr};
}

// Constant input disturbance d on the double integrator: x+ = A x + B (u + d). The nominal MPC
// settles where K_x [p; 0] + K_r r = -d, p = (-d - K_r r) / K_x0; the offset-free MPC at p = r
// with d^ = d and u = -d.
TEST(OffsetFreeMpc, RemovesTheOffsetOfAConstantInputDisturbance) {
  const auto m = double_integrator();
  const double d = 0.3;
  const double r = 1.0;
  const auto w = constant_window<DiOffsetFree::ReferenceWindow>(r);
  auto nominal = std::make_unique<DiMpc>(m, di_settings());
  auto offset_free = std::make_unique<DiOffsetFree>(input_disturbance_model(m), di_settings(),
                                                    tracking_first_state<2, 1>());
  Eigen::Vector2d xn = Eigen::Vector2d::Zero();
  Eigen::Vector2d xo = Eigen::Vector2d::Zero();
  double uo = 0;
  for (int k = 0; k < 1500; ++k) {
    const auto sn = nominal->step(xn, w);
    const auto so = offset_free->step(xo, w);
    ASSERT_EQ(sn.status, MpcStatus::Optimal);
    ASSERT_EQ(so.status, MpcStatus::Optimal) << k;
    xn = m.A * xn + m.B * (sn.u(0) + d);
    xo = m.A * xo + m.B * (so.u(0) + d);
    uo = so.u(0);
  }
  const auto [kx, kr] = nominal_gains(*nominal);
  const double nominal_limit = (-d - kr * r) / kx(0);
  EXPECT_NEAR(xn(0), nominal_limit, 1e-9);
  EXPECT_GT(std::abs(xn(0) - r), 1e-2);  // the nominal MPC's offset: the test can fail
  EXPECT_NEAR(xo(0), r, 1e-9);
  EXPECT_NEAR(xo(1), 0.0, 1e-9);
  EXPECT_NEAR(offset_free->disturbance_estimate()(0), d, 1e-9);
  EXPECT_NEAR(uo, -d, 1e-9);
  RecordProperty("nominal_offset", std::to_string(xn(0) - r));
}

// Plant B = 0.8 B_model on x+ = 0.9 x + b u, set point r = 1: the plant needs u = (1 - 0.9) r /
// 0.08 = 1.25, which the input-disturbance model explains as 0.1 (u + d) = 0.08 u,
// d = (0.8 - 1) u = -0.25. The nominal MPC
// settles at x = b_p K_r r / (1 - a - b_p K_x).
TEST(OffsetFreeMpc, RemovesTheOffsetOfAConstantGainError) {
  const auto model = lag(0.1);
  const double bp = 0.08;
  const double r = 1.0;
  const auto w = constant_window<LagOffsetFree::ReferenceWindow>(r);
  auto nominal = std::make_unique<LagMpc>(model, lag_settings());
  auto offset_free = std::make_unique<LagOffsetFree>(input_disturbance_model(model), lag_settings(),
                                                     tracking_first_state<1, 1>());
  EXPECT_TRUE(offset_free->uses_input_reference());  // the set point needs a steady input
  double xn = 0;
  double xo = 0;
  double uo = 0;
  for (int k = 0; k < 1500; ++k) {
    const auto sn = nominal->step(Eigen::Matrix<double, 1, 1>(xn), w);
    const auto so = offset_free->step(Eigen::Matrix<double, 1, 1>(xo), w);
    ASSERT_EQ(sn.status, MpcStatus::Optimal);
    ASSERT_EQ(so.status, MpcStatus::Optimal);
    xn = 0.9 * xn + bp * sn.u(0);
    xo = 0.9 * xo + bp * so.u(0);
    uo = so.u(0);
  }
  const auto [kx, kr] = nominal_gains(*nominal);
  const double nominal_limit = bp * kr * r / (1 - 0.9 - bp * kx(0));
  EXPECT_NEAR(xn, nominal_limit, 1e-9);
  EXPECT_GT(std::abs(xn - r), 1e-2);
  EXPECT_NEAR(xo, r, 1e-9);
  EXPECT_NEAR(uo, 1.25, 1e-9);
  EXPECT_NEAR(offset_free->disturbance_estimate()(0), -0.25, 1e-9);
  RecordProperty("nominal_offset", std::to_string(xn - r));
}

// A constant sensor bias y = x + 0.2 on the lag, modelled as an output disturbance: the
// measurement reaches the set point (the controller cannot know the bias is not real).
TEST(OffsetFreeMpc, RemovesTheOffsetOfAConstantOutputDisturbance) {
  const auto model = lag(0.1);
  const double bias = 0.2;
  const double r = 1.0;
  const auto w = constant_window<LagOffsetFree::ReferenceWindow>(r);
  auto nominal = std::make_unique<LagMpc>(model, lag_settings());
  auto offset_free = std::make_unique<LagOffsetFree>(output_disturbance_model<1>(model, {0}),
                                                     lag_settings(), tracking_first_state<1, 1>());
  double xn = 0;
  double xo = 0;
  for (int k = 0; k < 1500; ++k) {
    const auto sn = nominal->step(Eigen::Matrix<double, 1, 1>(xn + bias), w);
    const auto so = offset_free->step(Eigen::Matrix<double, 1, 1>(xo + bias), w);
    ASSERT_EQ(so.status, MpcStatus::Optimal);
    xn = 0.9 * xn + 0.1 * sn.u(0);
    xo = 0.9 * xo + 0.1 * so.u(0);
  }
  EXPECT_GT(std::abs(xn + bias - r), 1e-2);
  EXPECT_NEAR(xo + bias, r, 1e-9);
  EXPECT_NEAR(offset_free->disturbance_estimate()(0), bias, 1e-9);
  RecordProperty("nominal_offset", std::to_string(xn + bias - r));  // of the measurement
}

// No mismatch: the estimate follows the plant exactly, d^ stays 0 and every u equals the
// nominal MPC's (sine reference, input bound active at times).
TEST(OffsetFreeMpc, EqualsTheNominalMpcWithoutMismatch) {
  const auto m = double_integrator();
  auto nominal = std::make_unique<DiMpc>(m, di_settings());
  auto offset_free = std::make_unique<DiOffsetFree>(input_disturbance_model(m), di_settings(),
                                                    tracking_first_state<2, 1>());
  EXPECT_FALSE(offset_free->uses_input_reference());  // an integrator holds any set point at u = 0
  Eigen::Vector2d x(0.2, 0.0);
  double worst_u = 0;
  double worst_d = 0;
  int at_bound = 0;
  for (int k = 0; k < 300; ++k) {
    DiMpc::ReferenceWindow w = DiMpc::ReferenceWindow::Zero();
    for (int i = 0; i <= kH; ++i) w(0, i) = 3.0 * std::sin(0.1 * (k + i));
    const auto sn = nominal->step(x, w);
    const auto so = offset_free->step(x, w);
    ASSERT_EQ(so.status, MpcStatus::Optimal);
    worst_u = std::max(worst_u, std::abs(sn.u(0) - so.u(0)));
    worst_d = std::max(worst_d, std::abs(offset_free->disturbance_estimate()(0)));
    at_bound += std::abs(sn.u(0)) >= 2 - 1e-12;
    x = m.next(x, sn.u);
  }
  EXPECT_LE(worst_u, 1e-9);
  EXPECT_LE(worst_d, 1e-12);
  EXPECT_GT(at_bound, 0);
}

// The gain of the steady-state filter solves its Riccati equation, and the estimation error
// x(k+1|k) - x(k+1) = (A - A L C) e(k|k-1) decays.
TEST(SteadyStateKalman, GainSolvesTheRiccatiEquation) {
  const auto dm = input_disturbance_model(double_integrator());
  const auto aug = dm.augmented();
  const Eigen::Matrix3d w = Eigen::Vector3d(1e-6, 1e-6, 1e-4).asDiagonal();
  const Eigen::Matrix2d v = Eigen::Matrix2d::Identity() * 1e-4;
  const SteadyStateKalman<3, 1, 2> kf(aug.A, aug.B, dm.output_matrix(), w, v);
  const auto& p = kf.covariance();
  const auto& a = aug.A;
  const auto c = dm.output_matrix();
  const Eigen::Matrix2d s = c * p * c.transpose() + v;
  const Eigen::Matrix3d residual =
      a * p * a.transpose() - a * p * c.transpose() * s.inverse() * c * p * a.transpose() + w - p;
  EXPECT_LE(residual.cwiseAbs().maxCoeff(), 1e-10 * p.cwiseAbs().maxCoeff());
  EXPECT_LE((kf.gain() - p * c.transpose() * s.inverse()).cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::Matrix3d error = a - a * kf.gain() * c;
  EXPECT_LT(error.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
}

TEST(TargetCalculation, MeetsItsDefiningEquations) {
  auto dm = input_disturbance_model(lag(0.1));
  dm.Cd << 0.5;  // an input and an output effect at once
  const TargetCalculation<1, 1, 1> target(dm, {0});
  Eigen::Matrix<double, 1, 1> xs;
  Eigen::Matrix<double, 1, 1> us;
  target.target(Eigen::Matrix<double, 1, 1>(0.7), Eigen::Matrix<double, 1, 1>(-0.4), xs, us);
  EXPECT_NEAR(xs(0), 0.9 * xs(0) + 0.1 * us(0) + 0.1 * -0.4, 1e-14);
  EXPECT_NEAR(xs(0) + 0.5 * -0.4, 0.7, 1e-14);
}

TEST(HostileOffsetFree, RefusesAnUndetectableOutputDisturbance) {
  // An output bias on the position of a double integrator cannot be told from the position.
  const auto m = double_integrator();
  try {
    DiOffsetFree mpc(output_disturbance_model<1>(m, {0}), di_settings(), tracking_first_state<2, 1>());
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not detectable"), std::string::npos) << e.what();
  }
}

TEST(HostileOffsetFree, RefusesASingularTargetProblem) {
  // The velocity of a double integrator cannot be held at a nonzero set point.
  auto s = tracking_first_state<2, 1>();
  s.tracked_states = {1};
  try {
    DiOffsetFree mpc(input_disturbance_model(double_integrator()), di_settings(), s);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("singular"), std::string::npos) << e.what();
  }
}

TEST(HostileOffsetFree, RefusesATrackedStateOutOfRange) {
  auto s = tracking_first_state<2, 1>();
  s.tracked_states = {2};
  EXPECT_THROW(DiOffsetFree(input_disturbance_model(double_integrator()), di_settings(), s),
               std::invalid_argument);
}

TEST(HostileOffsetFree, RefusesZeroDisturbanceNoise) {
  auto s = tracking_first_state<2, 1>();
  s.disturbance_noise.setZero();
  try {
    DiOffsetFree mpc(input_disturbance_model(double_integrator()), di_settings(), s);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("disturbance_noise"), std::string::npos) << e.what();
  }
}

TEST(HostileOffsetFree, RefusesNaNCovariance) {
  auto s = tracking_first_state<2, 1>();
  s.measurement_noise(0, 0) = std::numeric_limits<double>::quiet_NaN();
  try {
    DiOffsetFree mpc(input_disturbance_model(double_integrator()), di_settings(), s);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("measurement noise covariance V"), std::string::npos) << e.what();
  }
}

TEST(HostileOffsetFree, KalmanRefusesAnUndetectablePair) {
  // The unstable mode 2 is not seen by y = x2: the Riccati iteration diverges.
  Eigen::Matrix2d a;
  a << 2, 0, 0, 0.5;
  const Eigen::Matrix<double, 2, 1> b(1, 1);
  const Eigen::Matrix<double, 1, 2> c(0, 1);
  const Eigen::Matrix2d w = Eigen::Matrix2d::Identity();
  const Eigen::Matrix<double, 1, 1> v(1);
  try {
    SteadyStateKalman<2, 1, 1> kf(a, b, c, w, v);
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos) << e.what();
  }
}

// The estimator both offset-free controllers share (mpc/offset_free_estimator.hpp), against the
// Kalman filter's own predict and correct: the first valid measurement starts at [y; 0], an
// unusable one propagates the estimate with the last input and then takes 0 V as applied, and
// the target shift is T_d d^.
TEST(OffsetFreeEstimator, PredictsCorrectsAndPropagatesOnAnUnusableMeasurement) {
  const auto dm = input_disturbance_model(double_integrator());
  OffsetFreeEstimator<2, 1, 1> estimate(dm, tracking_first_state<2, 1>());
  const auto& kf = estimate.kalman();
  Eigen::Vector3d prior;
  Eigen::Vector3d posterior;
  const Eigen::Vector2d y0(0.5, -0.2);
  ASSERT_EQ(estimate.update(y0, true), EstimateStatus::Ok);
  kf.correct(Eigen::Vector3d(0.5, -0.2, 0.0), y0, posterior);
  EXPECT_EQ(estimate.state_estimate(), posterior.head<2>());
  EXPECT_EQ(estimate.disturbance_estimate()(0), posterior(2));
  Eigen::Vector2d x_d;
  Eigen::Matrix<double, 1, 1> u_d;
  estimate.target().disturbance_target(posterior.tail<1>(), x_d, u_d);
  EXPECT_EQ(estimate.state_shift(), x_d);
  EXPECT_EQ(estimate.input_shift(), u_d);
  EXPECT_EQ(estimate.deviation().eval(), (posterior.head<2>() - x_d).eval());

  // An unusable measurement: predicted with the last input, not corrected; 0 V from now on.
  const Eigen::Matrix<double, 1, 1> u(0.7);
  estimate.set_last_input(u);
  EXPECT_EQ(estimate.update(Eigen::Vector2d::Constant(std::nan("")), false), EstimateStatus::InvalidInput);
  kf.predict(posterior, u, prior);
  EXPECT_EQ(estimate.state_estimate(), prior.head<2>());
  EXPECT_EQ(estimate.last_input()(0), 0.0);
  // The next valid one predicts from there with 0 V and corrects.
  const Eigen::Vector2d y1(0.4, 0.1);
  ASSERT_EQ(estimate.update(y1, true), EstimateStatus::Ok);
  const Eigen::Vector3d propagated = prior;
  kf.predict(propagated, Eigen::Matrix<double, 1, 1>::Zero(), prior);
  kf.correct(prior, y1, posterior);
  EXPECT_EQ(estimate.state_estimate(), posterior.head<2>());
  // reset(): the next update starts at [y; 0] again.
  estimate.reset();
  ASSERT_EQ(estimate.update(y0, true), EstimateStatus::Ok);
  kf.correct(Eigen::Vector3d(0.5, -0.2, 0.0), y0, posterior);
  EXPECT_EQ(estimate.state_estimate(), posterior.head<2>());
}

// A NaN (or implausible) measurement: 0 V and InvalidInput, the estimate is propagated with the
// 0 V applied; the next valid measurements recover and the offset still goes to zero.
TEST(HostileOffsetFree, NaNMeasurementGivesZeroVoltsAndRecovers) {
  const auto m = double_integrator();
  auto mpc = std::make_unique<DiOffsetFree>(input_disturbance_model(m), di_settings(),
                                            tracking_first_state<2, 1>());
  const auto w = constant_window<DiOffsetFree::ReferenceWindow>(1.0);
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  const double d = 0.3;
  int refused = 0;
  for (int k = 0; k < 1500; ++k) {
    Eigen::Vector2d y = x;
    if (k == 0 || (k < 1000 && k % 97 == 5)) y(k % 2) = std::numeric_limits<double>::quiet_NaN();
    if (k == 300) y(0) = 1e300;  // implausible
    const auto a = mpc->act(y, w);
    if (!y.allFinite() || std::abs(y(0)) > 1e6) {
      EXPECT_EQ(a.status, PolicyStatus::InvalidInput) << k;
      EXPECT_EQ(a.u(0), 0.0);
      EXPECT_EQ(mpc->last_input()(0), 0.0);
      ++refused;
    } else {
      ASSERT_EQ(a.status, PolicyStatus::Ok) << k;
      EXPECT_TRUE(mpc->state_estimate().allFinite());
    }
    x = m.A * x + m.B * (a.u(0) + d);
  }
  EXPECT_GT(refused, 10);
  // 500 clean steps since the last refusal: settled again.
  EXPECT_NEAR(x(0), 1.0, 1e-9);
}

}  // namespace rlmpc::offset_free_test
