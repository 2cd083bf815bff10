// The NNMPC training pipeline (control/nnmpc_training.hpp): the rounds, the data each stage
// adds, that DAgger rollouts are driven by the network being fitted, and settings checks. The
// fit is a stub here (the supervised fit is tested in tests/nn; the trained result in
// test_nnmpc_weights.cpp). Hostile*: the dataset generator refuses NaN/Inf settings, samples
// and unbounded counts; a fit that leaves a NaN in the network stops the pipeline.
#include <gtest/gtest.h>

#include <climits>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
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


using HostileGenerator = NnmpcDatasetGenerator<test::PaperDrmpc>;

HostileGenerator::Settings hostile_dataset_settings() {
  HostileGenerator::Settings s;
  s.rollout_steps = 20;
  return s;
}

TEST(HostileNnmpcDataset, NonFiniteSettingsAreRefused) {
  auto drmpc = test::paper_drmpc();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto refused = [&](auto change) {
    auto s = hostile_dataset_settings();
    change(s);
    EXPECT_THROW((void)std::make_unique<HostileGenerator>(*drmpc, s), std::invalid_argument);
  };
  refused([&](auto& s) { s.sample_time = inf; });
  refused([&](auto& s) { s.amplitude_max = inf; });
  refused([&](auto& s) { s.frequency_max = inf; });
  refused([&](auto& s) { s.step_level_max = nan; });
  refused([&](auto& s) { s.state_half_range(0) = nan; });
  refused([&](auto& s) { s.rollout_initial_half_range(1) = inf; });
  refused([&](auto& s) { s.label_noise_std(2) = nan; });
  refused([&](auto& s) { s.abort_tracked_state = nan; });
  refused([&](auto& s) { s.abort_pendulum_angle = 0; });
}

TEST(HostileNnmpcDataset, NonFiniteSamplesAreNeverAdded) {
  auto drmpc = test::paper_drmpc();
  auto generator_ptr = std::make_unique<HostileGenerator>(*drmpc, hostile_dataset_settings());
  auto& generator = *generator_ptr;
  HostileGenerator::Dataset data;
  HostileGenerator::Dataset::FeatureVector s = HostileGenerator::Dataset::FeatureVector::Zero();
  s(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(data.add(s, 1.0), std::invalid_argument);
  EXPECT_THROW(data.add(HostileGenerator::Dataset::FeatureVector::Zero(), std::numeric_limits<double>::infinity()),
               std::invalid_argument);
  EXPECT_EQ(data.size(), 0);
  NnmpcDatasetReport report;
  HostileGenerator::State x = HostileGenerator::State::Zero();
  x(1) = std::numeric_limits<double>::quiet_NaN();
  generator.add_labelled(x, HostileGenerator::Points::Zero(), data, report);
  EXPECT_EQ(report.added, 0);
  EXPECT_EQ(report.label_failures, 1);
  EXPECT_EQ(data.size(), 0);
}

TEST(HostileNnmpcDataset, NegativeAndOversizedCountsAreRefusedBeforeAnyWork) {
  auto drmpc = test::paper_drmpc();
  auto generator_ptr = std::make_unique<HostileGenerator>(*drmpc, hostile_dataset_settings());
  auto& generator = *generator_ptr;
  const auto model = test::nnmpc_plant_model();
  HostileGenerator::Dataset data;
  EXPECT_THROW(generator.add_random_samples(-1, data), std::invalid_argument);
  EXPECT_THROW(generator.add_rollouts(model, *drmpc, -1, data), std::invalid_argument);
  try {
    generator.add_rollouts(model, *drmpc, INT_MAX, data);  // 20 steps each: 4e10 samples
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("more than"), std::string::npos) << e.what();
  }
  EXPECT_EQ(data.size(), 0);
}

TEST(HostileNnmpcTraining, FitLeavingANaNStopsThePipelineNamingTheRoundAndLayer) {
  NnmpcTrainingSettings<4> s;
  s.dataset.rollout_steps = 5;
  s.random_samples = 5;
  s.expert_rollouts = 0;
  s.dagger_rounds = 2;
  s.dagger_rollouts = 2;
  auto drmpc = test::paper_drmpc();
  auto generator_ptr = std::make_unique<HostileGenerator>(*drmpc, s.dataset);
  auto& generator = *generator_ptr;
  const auto model = test::nnmpc_plant_model();
  NnmpcNetwork network;
  network.output_scale()(0) = 12.0f;
  HostileGenerator::Dataset data;
  int fits = 0;
  auto noop = [](auto&&...) {};
  try {
    train_nnmpc(generator, *drmpc, model, model, s, network, data,
                [&](NnmpcNetwork& net, const HostileGenerator::Dataset&, int) {
                  ++fits;
                  net.bias<1>()(0) = std::numeric_limits<float>::quiet_NaN();
                },
                noop);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("round 0 left layer 1 bias 0 is NaN"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fits, 1) << "no DAgger round runs a NaN network";
}

}  // namespace
}  // namespace rlmpc
