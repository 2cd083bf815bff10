// The QUBE-Servo 2 model checked physically and against independent computations: eigenvalues
// quoted in the issue, a numerical Jacobian, energy conservation, stability of hanging down.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <Eigen/Eigenvalues>

#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/rk4.hpp"

namespace rlmpc {
namespace {

using Model = QubeServo2<double>;
using State = Model::State;
using Input = Model::Input;

std::array<double, 4> sorted_real_eigenvalues(const Eigen::Matrix4d& a, double* max_imag) {
  const Eigen::EigenSolver<Eigen::Matrix4d> solver(a);
  std::array<double, 4> values{};
  *max_imag = 0;
  for (int i = 0; i < 4; ++i) {
    values[static_cast<std::size_t>(i)] = solver.eigenvalues()(i).real();
    *max_imag = std::max(*max_imag, std::abs(solver.eigenvalues()(i).imag()));
  }
  std::sort(values.begin(), values.end());
  return values;
}

TEST(QubeServo2, DefaultParametersAreTableOne) {
  const QubeServo2Parameters<double> p;
  EXPECT_EQ(p.motor_resistance, 8.4);
  EXPECT_EQ(p.back_emf_constant, 0.042);
  EXPECT_EQ(p.arm_mass, 0.095);
  EXPECT_EQ(p.arm_length, 0.085);
  EXPECT_EQ(p.pendulum_mass, 0.024);
  EXPECT_EQ(p.pendulum_length, 0.129);
  EXPECT_DOUBLE_EQ(p.arm_inertia(), 0.095 * 0.085 * 0.085 / 3);
  EXPECT_DOUBLE_EQ(p.pendulum_inertia(), 0.024 * 0.129 * 0.129 / 3);
  QubeServo2Parameters<double> fuller;
  fuller.inertia_convention = InertiaConvention::ArmWithPendulumMass;
  EXPECT_DOUBLE_EQ(fuller.arm_inertia(), p.arm_inertia() + 0.024 * 0.085 * 0.085);
}

TEST(QubeServo2, LinearizationEigenvaluesMatchQuotedValues) {
  double max_imag = 0;
  const auto eig = sorted_real_eigenvalues(Model{}.linearized().A, &max_imag);
  EXPECT_LT(max_imag, 1e-9);
  EXPECT_NEAR(eig[0], -22.0323, 1e-4);
  EXPECT_NEAR(eig[1], -4.6720, 1e-4);
  EXPECT_NEAR(eig[2], 0.0, 1e-9);
  EXPECT_NEAR(eig[3], 13.5798, 1e-4);
}

// Central-difference Jacobian of the nonlinear dynamics at x = 0, u = 0.
TEST(QubeServo2, AnalyticLinearizationEqualsNumericalJacobian) {
  for (auto convention : {InertiaConvention::QuanserScript, InertiaConvention::ArmWithPendulumMass}) {
    QubeServo2Parameters<double> p;
    p.inertia_convention = convention;
    const Model model(p);
    const auto linear = model.linearized();
    const double h = 1e-6;
    for (int j = 0; j < 5; ++j) {
      State xp = State::Zero(), xm = State::Zero();
      Input up = Input::Zero(), um = Input::Zero();
      if (j < 4) {
        xp(j) = h;
        xm(j) = -h;
      } else {
        up(0) = h;
        um(0) = -h;
      }
      const State column = (model.derivative(xp, up) - model.derivative(xm, um)) / (2 * h);
      const State analytic = j < 4 ? State(linear.A.col(j)) : State(linear.B.col(0));
      const double scale = std::max(1.0, analytic.cwiseAbs().maxCoeff());
      EXPECT_LT((column - analytic).cwiseAbs().maxCoeff() / scale, 1e-6) << "column " << j;
    }
  }
}

Model undamped_unforced() {
  QubeServo2Parameters<double> p;
  p.arm_damping = 0;
  p.pendulum_damping = 0;
  p.back_emf_constant = 0;  // no back-emf braking either: tau = 0 at u = 0
  return Model(p);
}

TEST(QubeServo2, EnergyIsConservedWithoutDampingAndInput) {
  const Model model = undamped_unforced();
  // A large swing from near the top with arm motion, so every coupling term is exercised.
  State x;
  x << 0.3, 0.9, 2.0, -3.0;
  const double e0 = model.energy(x);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {  // 2 s at 1 ms
    x = rk4_integrate(model, x, Input::Zero().eval(), 1e-3, 4);
    worst = std::max(worst, std::abs(model.energy(x) - e0));
  }
  const double scale = model.parameters().pendulum_mass * model.parameters().gravity *
                       model.parameters().half_pendulum_length();
  EXPECT_LT(worst / scale, 1e-9);
  EXPECT_GT(std::abs(x(1) - 0.9), 0.1);  // it really moved
}

TEST(QubeServo2, PaperCentripetalTermWouldBreakEnergyConservation) {
  // Guard against the paper's typo (-m_p l r alpha_dot^2 without sin(alpha)): that term adds a
  // constant torque at alpha = 0 and would make the arm accelerate from rest with alpha_dot != 0.
  const Model model = undamped_unforced();
  State x;
  x << 0, 0, 0, 2.0;
  EXPECT_NEAR(model.derivative(x, Input::Zero())(2), 0.0, 1e-12);
}

TEST(QubeServo2, EnergyDecaysWithDamping) {
  const Model model{};  // Table I damping and back-emf
  State x;
  x << 0.0, 2.5, 1.0, 0.0;
  double previous = model.energy(x);
  const double e0 = previous;
  for (int k = 0; k < 200; ++k) {
    x = rk4_integrate(model, x, Input::Zero().eval(), 1e-2, 10);
    const double e = model.energy(x);
    EXPECT_LE(e, previous + 1e-12);
    previous = e;
  }
  EXPECT_LT(previous, e0 - 1e-4);
}

TEST(QubeServo2, UprightHasExactlyOneUnstableEigenvalue) {
  double max_imag = 0;
  const auto eig = sorted_real_eigenvalues(Model{}.linearized().A, &max_imag);
  EXPECT_EQ(std::count_if(eig.begin(), eig.end(), [](double v) { return v > 1e-9; }), 1);
}

TEST(QubeServo2, HangingDownIsStable) {
  // Numerical Jacobian at alpha = pi: every eigenvalue with a non-zero mode has negative real
  // part (the arm angle itself is a pure integrator, eigenvalue 0).
  const Model model{};
  State x0 = State::Zero();
  x0(1) = std::numbers::pi;
  Eigen::Matrix4d jac;
  const double h = 1e-6;
  for (int j = 0; j < 4; ++j) {
    State xp = x0, xm = x0;
    xp(j) += h;
    xm(j) -= h;
    jac.col(j) = (model.derivative(xp, Input::Zero()) - model.derivative(xm, Input::Zero())) / (2 * h);
  }
  const Eigen::EigenSolver<Eigen::Matrix4d> solver(jac);
  int zero = 0;
  for (int i = 0; i < 4; ++i) {
    const double re = solver.eigenvalues()(i).real();
    if (std::abs(re) < 1e-6) {
      ++zero;
    } else {
      EXPECT_LT(re, 0.0);
    }
  }
  EXPECT_EQ(zero, 1);
  // And a simulation from a small offset decays back to hanging.
  State x = x0;
  x(1) += 0.2;
  for (int k = 0; k < 3000; ++k) x = rk4_integrate(model, x, Input::Zero().eval(), 1e-2, 4);
  EXPECT_NEAR(x(1), std::numbers::pi, 0.02);
  EXPECT_NEAR(x(3), 0.0, 0.05);
}

}  // namespace
}  // namespace rlmpc
