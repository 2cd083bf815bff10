// The training loop of Algorithm 1 with the supervisor: a short run stores one transition per
// training step with the reward of the paper recomputed here, is reproducible under a fixed seed
// (and differs under another), never stores a transition observed with NaN or beyond the hard
// range and writes 0 V from then on, and stores -1000 with done on a soft violation.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "control/rlmpc_trainer_fixture.hpp"
#include "rlmpc/eval/average_cost.hpp"

namespace rlmpc {
namespace {

using test::CorruptiblePlant;
using test::SmallTrainer;

struct RunResult {
  std::vector<float> returns;
  Eigen::VectorXf actor;
  long updates = 0;
  SupervisorMode mode = SupervisorMode::Recovering;
};

RunResult short_run(RlmpcArchitecture arch, std::uint64_t seed, int episodes) {
  auto learner = test::make_learner(arch, seed);
  SmallTrainer trainer(test::short_trainer_settings(arch), test::lqr_network<float, 32>(12.0f), *learner);
  CorruptiblePlant plant;
  RunResult r;
  r.mode = trainer.run(plant, episodes, 20000, [&](const EpisodeSummary<float>& e) { r.returns.push_back(e.episode_return); });
  r.actor = learner->actor().parameters();
  r.updates = learner->critic_updates();
  return r;
}

TEST(RlmpcTrainer, ShortRunIsReproducibleUnderAFixedSeed) {
  for (auto arch : {RlmpcArchitecture::RlPlusMpc, RlmpcArchitecture::WarmStartRl}) {
    const RunResult a = short_run(arch, 3, 3);
    const RunResult b = short_run(arch, 3, 3);
    const RunResult c = short_run(arch, 4, 3);
    ASSERT_EQ(a.returns.size(), 3u) << to_string(arch);
    EXPECT_NE(a.mode, SupervisorMode::Fault);
    EXPECT_GT(a.updates, 0);
    EXPECT_EQ(a.returns, b.returns);
    EXPECT_EQ(a.actor, b.actor);
    EXPECT_NE(a.actor, c.actor) << "another seed must give another run";
  }
}

TEST(RlmpcTrainer, StoresOneTransitionPerTrainingStepWithThePaperReward) {
  auto learner = test::make_learner(RlmpcArchitecture::RlPlusMpc, 1);
  auto settings = test::short_trainer_settings(RlmpcArchitecture::RlPlusMpc);
  SmallTrainer trainer(settings, test::lqr_network<float, 32>(12.0f), *learner);
  CorruptiblePlant plant;
  trainer.begin(plant);
  int training_steps = 0;
  float voltage_at_last_training_step = 0;
  bool finished = false;
  for (int k = 0; k < 5000 && !finished; ++k) {
    const auto step = trainer.step(plant);
    ASSERT_FALSE(step.decision.fault());
    if (step.episode_finished) {
      finished = true;
      EXPECT_EQ(step.decision.event, SupervisorEvent::EpisodeComplete);
      EXPECT_FALSE(trainer.summary().soft_violation);
    }
    if (step.decision.training()) {
      ++training_steps;
      voltage_at_last_training_step = step.voltage;
    }
  }
  ASSERT_TRUE(finished);
  EXPECT_EQ(training_steps, settings.supervisor.episode_steps);
  const auto& buffer = learner->buffer();
  ASSERT_EQ(buffer.size(), settings.supervisor.episode_steps);
  EXPECT_EQ(trainer.summary().steps, settings.supervisor.episode_steps);
  float sum = 0;
  for (int i = 0; i < buffer.size(); ++i) {
    const auto t = buffer.at(i);
    EXPECT_FALSE(t.done) << "the time limit is not terminal";
    ASSERT_TRUE(t.state.allFinite() && t.next_state.allFinite());
    EXPECT_LE(std::abs(t.action(0)), 3.0f);  // the actor's correction, not the summed voltage
    if (i + 1 < buffer.size()) {
      EXPECT_EQ(buffer.at(i + 1).state, t.next_state);
    }
    sum += t.reward;
  }
  EXPECT_NEAR(sum, trainer.summary().episode_return, 1e-3f * std::abs(sum));
  // The last transition's reward from its next state: -(5 (x1 - c1)^2 + 5 x2^2 + 0.5 u^2),
  // c1 = the first reference point of s', u = the voltage written at that step.
  const auto last = buffer.at(buffer.size() - 1);
  const float e = last.next_state(0) - last.next_state(4);
  const float a = last.next_state(1);
  const float expected = -(5 * e * e + 5 * a * a + 0.5f * voltage_at_last_training_step * voltage_at_last_training_step);
  EXPECT_NEAR(last.reward, expected, 1e-4f * (1 + std::abs(expected)));
  // The voltage: sat(NNMPC(s) + a) with the stored correction.
  const float nnmpc = test::lqr_network<float, 32>(12.0f).forward(last.state)(0);
  EXPECT_NEAR(voltage_at_last_training_step, std::clamp(nnmpc + last.action(0), -15.0f, 15.0f), 1e-5f);
}

// Runs until `training_steps` steps of the first episode are done.
void run_into_training(SmallTrainer& trainer, CorruptiblePlant& plant, int training_steps) {
  trainer.begin(plant);
  int done = 0;
  for (int k = 0; k < 5000 && done < training_steps; ++k) {
    if (trainer.step(plant).decision.training()) ++done;
  }
  ASSERT_EQ(done, training_steps);
}

TEST(RlmpcTrainer, NaNObservationFaultsWritesZeroAndNeverTrains) {
  auto learner = test::make_learner(RlmpcArchitecture::RlPlusMpc, 2);
  SmallTrainer trainer(test::short_trainer_settings(RlmpcArchitecture::RlPlusMpc),
                       test::lqr_network<float, 32>(12.0f), *learner);
  CorruptiblePlant plant;
  run_into_training(trainer, plant, 40);
  const int stored = learner->buffer().size();
  const long updates = learner->critic_updates();
  const Eigen::VectorXf actor = learner->actor().parameters();
  plant.nan = true;
  for (int k = 0; k < 20; ++k) {
    const auto step = trainer.step(plant);
    EXPECT_TRUE(step.decision.fault());
    EXPECT_EQ(step.voltage, 0.0f);
    EXPECT_EQ(plant.plant.applied_voltage(), 0.0) << "0 V written in the same step";
    if (k == 0) {
      EXPECT_EQ(step.decision.event, SupervisorEvent::NonFinite);
    }
    plant.nan = k % 2 == 0;  // even a clean reading later does not resume training
  }
  EXPECT_EQ(learner->buffer().size(), stored);
  EXPECT_EQ(learner->critic_updates(), updates);
  EXPECT_EQ(Eigen::VectorXf(learner->actor().parameters()), actor);
  EXPECT_EQ(trainer.supervisor().counters().non_finite, 1);
}

TEST(RlmpcTrainer, HardViolationFaultsWithZeroVolts) {
  auto learner = test::make_learner(RlmpcArchitecture::WarmStartRl, 2);
  SmallTrainer trainer(test::short_trainer_settings(RlmpcArchitecture::WarmStartRl),
                       test::lqr_network<float, 32>(12.0f), *learner);
  CorruptiblePlant plant;
  run_into_training(trainer, plant, 20);
  const int stored = learner->buffer().size();
  plant.alpha_offset = 1.0;  // |alpha| + 1 > 0.5 whatever the pendulum does
  const auto step = trainer.step(plant);
  EXPECT_EQ(step.decision.event, SupervisorEvent::HardViolation);
  EXPECT_EQ(step.voltage, 0.0f);
  EXPECT_EQ(learner->buffer().size(), stored);
  CorruptiblePlant other;
  EXPECT_NE(trainer.run(other, 1, 100, [](const auto&) {}), SupervisorMode::Fault)
      << "run() restarts the supervisor";
}

TEST(RlmpcTrainer, SoftViolationStoresThePenaltyAsTerminalAndRecovers) {
  auto learner = test::make_learner(RlmpcArchitecture::RlPlusMpc, 5);
  auto settings = test::short_trainer_settings(RlmpcArchitecture::RlPlusMpc);
  settings.reward_scale = 0.01f;
  SmallTrainer trainer(settings, test::lqr_network<float, 32>(12.0f), *learner);
  CorruptiblePlant plant;
  run_into_training(trainer, plant, 30);
  plant.alpha_offset = 0.42;  // beyond the soft 0.4, inside the hard 0.5
  const auto step = trainer.step(plant);
  EXPECT_EQ(step.decision.event, SupervisorEvent::SoftViolation);
  EXPECT_EQ(step.decision.mode, SupervisorMode::Recovering);
  EXPECT_TRUE(step.episode_finished);
  EXPECT_TRUE(trainer.summary().soft_violation);
  const auto& buffer = learner->buffer();
  const auto last = buffer.at(buffer.size() - 1);
  EXPECT_TRUE(last.done);
  EXPECT_FLOAT_EQ(last.reward, -1000.0f * 0.01f);  // stored scaled
  EXPECT_EQ(buffer.size(), 30);
  EXPECT_LT(trainer.summary().episode_return, -1000.0f);  // returns are unscaled
  // Recovery: the NNMPC alone drives the plant (reference 0); nothing is stored.
  const int stored = buffer.size();
  plant.alpha_offset = 0.0;
  for (int k = 0; k < 5; ++k) {
    const auto s = trainer.step(plant);
    EXPECT_FALSE(s.decision.training());
  }
  EXPECT_EQ(buffer.size(), stored);
}

}  // namespace
}  // namespace rlmpc
