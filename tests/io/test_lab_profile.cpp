// The lab profile against the paper's nominal MPC (Q = diag(5, 5, 0, 0), R = 0.5, N = 50,
// |u| <= 12 V, |x1| <= 2 soft): on the paper's references 0.5..1.4 sin(t) it stays stable and
// inside the soft constraints (|alpha| < 0.4, |theta| < 1.5, true state, whole 14 s run), while
// J_ac on sin(t) over 7-14 s is at least 5 times the nominal plant's (docs/io.md: 7.6 times).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "rlmpc/eval/average_cost.hpp"
#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

using PaperMpc = Mpc<4, 1, kQubePaperHorizon, double>;

struct LabRun {
  LoopResult<double> result;
  double true_cost = 0;  // J_ac 7-14 s on the true state
  double max_theta = 0;
  double max_alpha = 0;
};

LabRun run_mpc(const SimulatedQubeSettings<double>& profile, double amplitude) {
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), kQubePaperSampleTime);
  auto mpc = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  auto loop = std::make_unique<FixedRateLoop<PaperMpc>>();
  SimulatedQube<double> plant(profile);
  AverageCost<double> truth(7.0, 14.0, kQubePaperSampleTime);
  LabRun run;
  run.result = loop->run(plant, *mpc, SineReference<double>{amplitude}, 14.0, [&](const StepRecord<double>& r) {
    const auto& x = plant.true_state();
    truth.add(r.time, x, Eigen::Matrix<double, 1, 1>(r.voltage), r.reference);
    run.max_theta = std::max(run.max_theta, std::abs(x(0)));
    run.max_alpha = std::max(run.max_alpha, std::abs(x(1)));
  });
  run.true_cost = truth.value();
  return run;
}

TEST(LabProfile, NominalMpcStaysWithinTheSoftConstraintsOnThePaperReferences) {
  for (double amplitude : {0.5, 0.8, 1.0, 1.2, 1.4}) {
    const LabRun lab = run_mpc(lab_profile<double>(), amplitude);
    EXPECT_EQ(lab.result.reason, StopReason::Completed) << amplitude;
    EXPECT_EQ(lab.result.steps, 1400);
    EXPECT_LT(lab.max_alpha, 0.4) << amplitude;
    EXPECT_LT(lab.max_theta, 1.5) << amplitude;
    std::printf("lab %.1f sin(t): J_ac %.4f, max |theta| %.3f, max |alpha| %.3f\n", amplitude,
                lab.true_cost, lab.max_theta, lab.max_alpha);
  }
}

TEST(LabProfile, DegradesTheNominalMpcOnSinT) {
  const LabRun nominal = run_mpc(nominal_profile<double>(), 1.0);
  const LabRun lab = run_mpc(lab_profile<double>(), 1.0);
  ASSERT_EQ(nominal.result.reason, StopReason::Completed);
  ASSERT_EQ(lab.result.reason, StopReason::Completed);
  // On the nominal plant the loop's J_ac (measured angles) is the true one.
  EXPECT_NEAR(nominal.result.average_cost, nominal.true_cost, 1e-12);
  // Quantization makes the measured J_ac differ, by little.
  EXPECT_NEAR(lab.result.average_cost, lab.true_cost, 0.01 * lab.true_cost);
  EXPECT_GT(lab.true_cost, 5 * nominal.true_cost);
  EXPECT_LT(lab.true_cost, 20 * nominal.true_cost);  // degraded, not diverging
  std::printf("sin(t): J_ac nominal %.4f, lab %.4f (x %.2f)\n", nominal.true_cost, lab.true_cost,
              lab.true_cost / nominal.true_cost);
}

}  // namespace
}  // namespace rlmpc
