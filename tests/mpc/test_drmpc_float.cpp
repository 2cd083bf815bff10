// The float DRMPC (the Cortex-M port's controller, embedded/cortex-m/closed_loops.cpp) in closed
// loop with the nonlinear QUBE on the square wave whose steps make the soft |x1| <= 2 rad bound
// active: every step Optimal, and every QP step's solution meets the KKT conditions of the QP
// it was solving (evaluated in double from the QP's data). Before the step took its
// unconstrained values from the plan, 22 of these 400 steps (at +-1.8 rad; 47 at +-1.9 rad, where
// the pendulum fell) ended NumericalFailure (docs/reliability.md, "numerics (float)").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "mpc_kkt.hpp"
#include "qube_fixture.hpp"
#include "rlmpc/model/rk4.hpp"
#include "rlmpc/mpc/drmpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

using test::kN;
using FloatDrmpc = Drmpc<4, 1, kN, 10, float, 1>;

struct FloatLoopSummary {
  int failures = 0;
  int solver_steps = 0;
  double max_abs_theta = 0;
  test::Kkt worst;
};

FloatLoopSummary run_float_drmpc_square(double amplitude) {
  const auto model = test::qube_discrete_model<float>();
  auto drmpc = std::make_unique<FloatDrmpc>(model, qube_paper_mpc_settings<float>());
  const QubeServo2<double> plant;
  const SquareReference<double> square{amplitude, 2.0, 0.0, 0.0};
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  Eigen::Matrix<double, 4, kN + 1> window_d;
  FloatLoopSummary s;
  for (int k = 0; k < 400; ++k) {
    fill_horizon_window(square, k * 0.01, 0.01, window_d);
    const FloatDrmpc::ReferenceWindow window = window_d.cast<float>();
    const Eigen::Vector4f xf = x.cast<float>();
    const auto step = drmpc->step(xf, window);
    if (step.status != MpcStatus::Optimal) {
      ++s.failures;
    } else if (!step.unconstrained) {
      ++s.solver_steps;
      const test::Kkt kkt = test::kkt_residuals(drmpc->mpc(), xf, drmpc->regenerated_window());
      s.worst.stationarity = std::max(s.worst.stationarity, kkt.stationarity);
      s.worst.primal = std::max(s.worst.primal, kkt.primal);
      s.worst.dual = std::max(s.worst.dual, kkt.dual / (1 + kkt.multiplier));
      s.worst.complementarity = std::max(s.worst.complementarity, kkt.complementarity / (1 + kkt.multiplier));
    }
    const Eigen::Matrix<double, 1, 1> u(static_cast<double>(step.u(0)));
    x = rk4_integrate(plant, x, u, 0.01, 10);
    s.max_abs_theta = std::max(s.max_abs_theta, std::abs(x(0)));
  }
  return s;
}

TEST(Drmpc, FloatSquareWaveOnTheNonlinearQubeSolvesEveryQp) {
  for (const double amplitude : {1.8, 1.9}) {
    const FloatLoopSummary s = run_float_drmpc_square(amplitude);
    SCOPED_TRACE(amplitude);
    EXPECT_EQ(s.failures, 0);
    EXPECT_GT(s.solver_steps, 20);  // the square's corners make the QP's bounds active
    EXPECT_LT(s.max_abs_theta, 2.5);  // tracks +-amplitude, no runaway
    // Float's precision on this QP: a float KKT solve carries relative errors of about
    // cond(H) eps_float = 1.2e4 * 6e-8 = 7e-4 (in z relative to |z|, in y relative to the
    // largest |y|); stationarity and the bounds are met to the solver's feasibility_tolerance
    // (1e-5, relative). Measured (x86-64, -O3 -march=native): stationarity 6.8e-6, primal
    // 2.1e-5, wrong-sign multipliers 1.9e-4 and complementarity 2.0e-7 of the largest multiplier
    // (at 1.9 rad, e.g. a row at its upper bound with y = -0.29; the float MPC on the same
    // square has the same kind, 1.9e-4: the solver's float precision, not the DRMPC).
    EXPECT_LT(s.worst.stationarity, 1e-4);
    EXPECT_LT(s.worst.primal, 1e-4);
    EXPECT_LT(s.worst.dual, 1e-3);
    EXPECT_LT(s.worst.complementarity, 1e-3);
  }
}

}  // namespace
}  // namespace rlmpc
