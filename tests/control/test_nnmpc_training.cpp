// The NNMPC training pipeline (control/nnmpc_training.hpp): the rounds, the data each stage
// adds, that DAgger rollouts are driven by the network being fitted, and settings checks. The
// fit is a stub here (the supervised fit is tested in tests/nn; the trained result in
// test_nnmpc_weights.cpp).
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "nnmpc_fixture.hpp"
#include "rlmpc/control/nnmpc_training.hpp"
#include "rlmpc/eval/plant.hpp"

namespace rlmpc {
namespace {

using Generator = NnmpcDatasetGenerator<test::PaperDrmpc>;

TEST(NnmpcTraining, RoundsAndStagesAddTheConfiguredData) {
  NnmpcTrainingSettings<4> s;
  s.dataset.rollout_steps = 20;
  s.random_samples = 50;
  s.expert_rollouts = 3;
  s.dagger_rounds = 2;
  s.dagger_rollouts = 2;
  auto drmpc = test::paper_drmpc();
  auto generator = std::make_unique<Generator>(*drmpc, s.dataset);
  const auto model = test::nnmpc_plant_model();
  const RungeKuttaPlant<QubeServo2<double>> nonlinear(QubeServo2<double>{}, 0.01, 10);
  // A zero network (u = 0 everywhere) as the "fit": DAgger rollouts then drift open loop, so
  // some leave the hard constraints and are cut short, unlike the DRMPC's.
  std::vector<int> fit_rounds;
  std::vector<int> fit_sizes;
  std::vector<int> stage_sizes;
  NnmpcNetwork network;
  network.output_scale()(0) = 12.0f;
  Generator::Dataset data;
  const auto report = train_nnmpc(
      *generator, *drmpc, model, nonlinear, s, network, data,
      [&](NnmpcNetwork& /*net*/, const Generator::Dataset& d, int round) {
        fit_rounds.push_back(round);
        fit_sizes.push_back(d.size());
      },
      [&](const char* /*stage*/, int /*round*/, const Generator::Dataset& d) { stage_sizes.push_back(d.size()); });
  EXPECT_EQ(fit_rounds, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(fit_sizes, stage_sizes);
  EXPECT_EQ(report.rounds, 3);
  EXPECT_EQ(report.random.added, 50);
  EXPECT_EQ(report.expert.added, 3 * 20);
  EXPECT_EQ(report.expert.rollouts_aborted, 0);
  EXPECT_EQ(report.samples, data.size());
  EXPECT_EQ(data.size(), report.random.added + report.expert.added + report.dagger.added);
  EXPECT_GT(report.dagger.added, 0);
  EXPECT_LE(report.dagger.added, 2 * 2 * 20);
}

TEST(NnmpcTraining, NegativeCountsThrow) {
  NnmpcTrainingSettings<4> s;
  s.dagger_rounds = -1;
  auto drmpc = test::paper_drmpc();
  auto generator = std::make_unique<Generator>(*drmpc, s.dataset);
  const auto model = test::nnmpc_plant_model();
  NnmpcNetwork network;
  Generator::Dataset data;
  auto noop = [](auto&&...) {};
  EXPECT_THROW(train_nnmpc(*generator, *drmpc, model, model, s, network, data, noop, noop), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
