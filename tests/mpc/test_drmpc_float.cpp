// The float DRMPC (the Cortex-M port's controller, embedded/cortex-m/closed_loops.cpp) in closed
// loop with the nonlinear QUBE on the square wave whose steps make the soft |x1| <= 2 rad bound
// active: every step Optimal, and every QP step's solution meets the KKT conditions of the QP
// it was solving (evaluated in double from the QP's data). Before the step took its
// unconstrained values from the plan, 22 of these 400 steps (at +-1.8 rad; 47 at +-1.9 rad, where
// the pendulum fell) ended NumericalFailure (docs/reliability.md, "numerics (float)").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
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
  // Wrong-sign multipliers against float's resolution of the step's working set,
  // eps_float cond(N_W' H^-1 N_W) (test::working_set_condition): worst ratio, worst condition.
  double worst_dual_over_resolution = 0;
  double worst_condition = 0;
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
      const double dual = kkt.dual / (1 + kkt.multiplier);
      s.worst.dual = std::max(s.worst.dual, dual);
      const double condition = test::working_set_condition(drmpc->mpc());
      s.worst_condition = std::max(s.worst_condition, condition);
      s.worst_dual_over_resolution = std::max(
          s.worst_dual_over_resolution, dual / (std::numeric_limits<float>::epsilon() * condition));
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
    // cond(H) eps_float = 1.2e4 * 6e-8 = 7e-4 in z relative to |z|; stationarity and the bounds
    // are met to the solver's feasibility_tolerance (1e-5, relative). The multipliers solve the
    // working set's dual system N_W' H^-1 N_W, so their error is about eps_float times ITS
    // condition number relative to the largest |y| (first-order perturbation bound, max-norm;
    // computed here per step in double from the QP's data, 2.1e4 at 1.8 rad, up to 3.5e5 at
    // 1.9 rad):
    // a weakly active row's multiplier, zero in exact arithmetic, comes out with either sign
    // within that resolution, and which one depends on the rounding of the build. Measured at
    // 1.9 rad (docs/mpc.md): g++ -O3 -march=native 0; clang -O1 without FMA (the sanitizer
    // build) 2.4e-3 of the largest multiplier on a row with y = -2.2 of 933, 0.21 of that
    // step's eps_float cond = 1.1e-2. The bound: within the resolution (ratio < 1), and the
    // working sets conditioned so that the resolution means something (eps cond < 0.1).
    EXPECT_LT(s.worst.stationarity, 1e-4);
    EXPECT_LT(s.worst.primal, 1e-4);
    EXPECT_LT(s.worst_dual_over_resolution, 1.0);
    EXPECT_LT(std::numeric_limits<float>::epsilon() * s.worst_condition, 0.1);
    EXPECT_LT(s.worst.complementarity, 1e-3);
  }
}

}  // namespace
}  // namespace rlmpc
