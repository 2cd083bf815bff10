// The training loop of Algorithm 1 with the supervisor: a short run stores one transition per
// training step with the reward of the paper recomputed here, is reproducible under a fixed seed
// (and differs under another), never stores a transition observed with NaN or beyond the hard
// range and writes 0 V from then on, and stores -1000 with done on a soft violation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "control/rlmpc_trainer_fixture.hpp"
#include "rlmpc/eval/average_cost.hpp"

namespace rlmpc {
namespace {

using test::CorruptiblePlant;
using test::SmallTrainer;

// The trainer's nested names come from control/rl_policy_types.hpp with the types they had.
static_assert(std::is_same_v<SmallTrainer::Scalar, float> &&
              std::is_same_v<SmallTrainer::State, Eigen::Matrix<float, 4, 1>> &&
              std::is_same_v<SmallTrainer::Points, Eigen::Matrix<float, 6, 1>> &&
              std::is_same_v<SmallTrainer::Observation, Eigen::Matrix<float, 10, 1>> &&
              std::is_same_v<SmallTrainer::Input, Eigen::Matrix<float, 1, 1>> &&
              std::is_same_v<SmallTrainer::Obs, RlmpcObservation<float, 50, 10, 4>> &&
              std::is_same_v<SmallTrainer::Settings, RlmpcTrainerSettings<float>>);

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

namespace rlmpc {
namespace {

// A Warm Start RL learner whose actor pushes ~14.8 V whatever the state (frozen): the worst
// policy the shield has to contain.
std::unique_ptr<test::SmallLearner> full_throttle_learner() {
  auto s = test::small_learner_settings(RlmpcArchitecture::WarmStartRl, 3);
  s.actor_learning_rate = 0;
  s.noise.scale = 0;
  s.noise.min_scale = 0;
  auto learner = std::make_unique<test::SmallLearner>(s);
  test::SmallActor actor = test::lqr_network<float, 32>(15.0f);
  actor.weights<1>().setZero();
  actor.bias<1>().setConstant(2.6f);  // 15 tanh(2.6) = 14.8 V
  learner->set_actor(actor);
  return learner;
}

RlmpcTrainerSettings<float> shielded_settings(bool shield) {
  auto s = test::short_trainer_settings(RlmpcArchitecture::WarmStartRl);
  s.reward_scale = 0.1f;
  s.shield.enabled = shield;
  s.recovery_reference_rate = 0.5f;
  s.shield.actuation_delay = 1;  // the lab profile's delay (CorruptiblePlant)
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), 0.01).cast<float>();
  s.shield.a = model.A;
  s.shield.b = model.B;
  s.shield.nonlinear = true;  // as the example
  return s;
}

TEST(RlmpcTrainer, ShieldEndsTheEpisodeBeforeAFullThrottleActorLeavesTheSoftRange) {
  auto learner = full_throttle_learner();
  SmallTrainer trainer(shielded_settings(true), test::lqr_network<float, 32>(12.0f), *learner);
  CorruptiblePlant plant;
  trainer.begin(plant);
  int interventions = 0;
  bool checked_step = false;
  for (int k = 0; k < 6000; ++k) {
    const auto step = trainer.step(plant);
    ASSERT_FALSE(step.decision.fault()) << "hard violation at step " << k;
    ASSERT_NE(step.decision.event, SupervisorEvent::SoftViolation) << "the shield must act first (step " << k << ")";
    if (step.decision.event != SupervisorEvent::PredictedViolation) continue;
    ++interventions;
    EXPECT_FALSE(step.decision.training());  // Recovering, or Settling if still in the reset range
    EXPECT_TRUE(step.episode_finished);
    EXPECT_TRUE(trainer.summary().soft_violation);
    EXPECT_TRUE(trainer.summary().predicted_violation);
    if (!checked_step) {
      checked_step = true;
      // The rejected action is stored as terminal with the penalty; the fallback acted instead.
      const auto last = learner->buffer().at(learner->buffer().size() - 1);
      EXPECT_TRUE(last.done);
      EXPECT_FLOAT_EQ(last.reward, -1000.0f * 0.1f);
      EXPECT_NEAR(last.action(0), 14.8f, 0.05f);
      // ... on the recovery reference starting at the arm's angle.
      Eigen::Matrix<float, 10, 1> fallback_obs;
      fallback_obs.head<4>() = trainer.last_observation();
      RecoveryShield<test::SmallActor>::Points points;
      RecoveryShield<test::SmallActor>::recovery_points(trainer.last_observation()(0), 0.5f, 0.01f, points);
      fallback_obs.tail<6>() = points;
      const test::SmallActor nnmpc = test::lqr_network<float, 32>(12.0f);
      EXPECT_FLOAT_EQ(step.voltage, nnmpc.forward(fallback_obs)(0));
      EXPECT_LT(trainer.summary().steps, 60) << "the episode ended early";
    }
  }
  EXPECT_GE(interventions, 3) << "several episodes, each ended by the shield";
  EXPECT_EQ(trainer.supervisor().counters().predicted_violations, interventions);
  EXPECT_EQ(trainer.supervisor().counters().hard_violations, 0);
}

TEST(RlmpcTrainer, WithoutTheShieldTheSameActorRunsIntoTheSoftRange) {
  auto learner = full_throttle_learner();
  SmallTrainer trainer(shielded_settings(false), test::lqr_network<float, 32>(12.0f), *learner);
  CorruptiblePlant plant;
  trainer.begin(plant);
  bool violated = false;
  for (int k = 0; k < 3000 && !violated; ++k) {
    const auto step = trainer.step(plant);
    violated = step.decision.event == SupervisorEvent::SoftViolation || step.decision.fault();
    EXPECT_NE(step.decision.event, SupervisorEvent::PredictedViolation);
  }
  EXPECT_TRUE(violated);
}

}  // namespace
}  // namespace rlmpc

// ---- hostile inputs (issue 15): every NaN/Inf and every endless reset ends with a status ----
namespace rlmpc {
namespace {

constexpr float kHostileNaN = std::numeric_limits<float>::quiet_NaN();

// Steps until the trainer stops or `limit` steps; returns the steps taken (limit: never stopped).
int steps_until_stopped(SmallTrainer& trainer, CorruptiblePlant& plant, int limit, TrainerStep<float>& last) {
  trainer.begin(plant);
  for (int k = 0; k < limit; ++k) {
    last = trainer.step(plant);
    if (last.status != TrainerStatus::Running) return k + 1;
  }
  return limit;
}

// The reported hang: a NaN weight made every RL action NaN, the trainer wrote 0 V silently, no
// transition was stored, so no episode ever finished and run() spun to its 2e8-step limit.
TEST(HostileRlmpcTrainer, NaNActorStopsWithAStatusInsteadOfSpinning) {
  for (auto arch : {RlmpcArchitecture::WarmStartRl, RlmpcArchitecture::RlPlusMpc}) {
    auto learner = test::make_learner(arch, 1);
    learner->actor().bias<1>()(0) = kHostileNaN;  // behind set_actor's check, as a diverged actor
    const auto settings = test::short_trainer_settings(arch);
    SmallTrainer trainer(settings, test::lqr_network<float, 32>(12.0f), *learner);
    CorruptiblePlant plant;
    TrainerStep<float> last;
    const int steps = steps_until_stopped(trainer, plant, 20000, last);
    ASSERT_LT(steps, 20000) << to_string(arch) << ": never stopped";
    EXPECT_EQ(last.status, TrainerStatus::NonFiniteAction) << to_string(arch);
    EXPECT_EQ(trainer.status(), TrainerStatus::NonFiniteAction);
    EXPECT_TRUE(last.decision.fault());
    EXPECT_EQ(last.voltage, 0.0f);
    EXPECT_EQ(plant.plant.applied_voltage(), 0.0);
    EXPECT_EQ(learner->buffer().size(), 0) << "nothing stored";
    EXPECT_EQ(learner->critic_updates(), 0);
    // Stopped for good: 0 V, decision Fault, nothing learned.
    for (int k = 0; k < 10; ++k) {
      const auto s = trainer.step(plant);
      EXPECT_EQ(s.voltage, 0.0f);
      EXPECT_TRUE(s.decision.fault());
      EXPECT_EQ(s.status, TrainerStatus::NonFiniteAction);
    }
    EXPECT_EQ(learner->buffer().size(), 0);
    // run() returns Fault at once instead of running to max_steps.
    CorruptiblePlant again;
    long episodes = 0;
    EXPECT_EQ(trainer.run(again, 3, 200000000L, [&](const auto&) { ++episodes; }), SupervisorMode::Fault);
    EXPECT_EQ(episodes, 0);
    EXPECT_EQ(trainer.status(), TrainerStatus::NonFiniteAction);
  }
}

TEST(HostileRlmpcTrainer, NaNNnmpcIsRefusedAtConstructionNamingTheLayer) {
  auto learner = test::make_learner(RlmpcArchitecture::RlPlusMpc, 1);
  auto nnmpc = test::lqr_network<float, 32>(12.0f);
  nnmpc.bias<1>()(0) = kHostileNaN;
  try {
    SmallTrainer trainer(test::short_trainer_settings(RlmpcArchitecture::RlPlusMpc), nnmpc, *learner);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("layer 1 bias 0 is NaN"), std::string::npos) << e.what();
  }
  nnmpc = test::lqr_network<float, 32>(12.0f);
  nnmpc.input_scale()(3) = 0.0f;
  EXPECT_THROW((void)std::make_unique<SmallTrainer>(test::short_trainer_settings(RlmpcArchitecture::RlPlusMpc), nnmpc,
                                                    *learner),
               std::invalid_argument);
}

// Finite weights whose output overflows (+Inf - Inf = NaN): the fallback cannot recover.
TEST(HostileRlmpcTrainer, OverflowingNnmpcStopsWithNonFiniteFallbackAtZeroVolts) {
  auto learner = test::make_learner(RlmpcArchitecture::RlPlusMpc, 1);
  test::SmallActor nnmpc;  // all 0, scales 1
  nnmpc.bias<0>()(0) = 3e38f;
  nnmpc.bias<0>()(1) = 3e38f;
  nnmpc.weights<1>()(0, 0) = 10.0f;
  nnmpc.weights<1>()(0, 1) = -10.0f;
  nnmpc.output_scale().setConstant(12.0f);
  ASSERT_TRUE(parameter_problem(nnmpc).empty());
  SmallTrainer trainer(test::short_trainer_settings(RlmpcArchitecture::RlPlusMpc), nnmpc, *learner);
  CorruptiblePlant plant;
  TrainerStep<float> last;
  const int steps = steps_until_stopped(trainer, plant, 100, last);
  EXPECT_EQ(steps, 1) << "the first fallback step";
  EXPECT_EQ(last.status, TrainerStatus::NonFiniteFallback);
  EXPECT_EQ(last.voltage, 0.0f);
  EXPECT_EQ(plant.plant.applied_voltage(), 0.0);
}

// A learner whose critic overflows: its update reports NonFinite, the trainer stops (before,
// every update was skipped silently and training went on without learning).
TEST(HostileRlmpcTrainer, DivergedLearnerUpdateStopsTheRun) {
  auto learner = test::make_learner(RlmpcArchitecture::RlPlusMpc, 1);
  auto& critic = learner->critic(0);
  critic.parameters().setConstant(3e38f);
  const Eigen::VectorXf actor_before = learner->actor().parameters();
  SmallTrainer trainer(test::short_trainer_settings(RlmpcArchitecture::RlPlusMpc), test::lqr_network<float, 32>(12.0f),
                       *learner);
  CorruptiblePlant plant;
  TrainerStep<float> last;
  const int steps = steps_until_stopped(trainer, plant, 20000, last);
  ASSERT_LT(steps, 20000);
  EXPECT_EQ(last.status, TrainerStatus::NonFiniteUpdate);
  EXPECT_EQ(last.voltage, 0.0f);
  EXPECT_EQ(learner->critic_updates(), 0);
  EXPECT_EQ(Eigen::VectorXf(learner->actor().parameters()), actor_before);
  EXPECT_TRUE(learner->critic(0).parameters().allFinite());
}

TEST(HostileRlmpcTrainer, ResetThatNeverSettlesStopsWithRecoveryTimeout) {
  auto learner = test::make_learner(RlmpcArchitecture::RlPlusMpc, 1);
  auto settings = test::short_trainer_settings(RlmpcArchitecture::RlPlusMpc);
  settings.max_recovery_steps = 500;
  settings.supervisor.settle_steps = 100000;  // a dwell the reset can never complete in time
  SmallTrainer trainer(settings, test::lqr_network<float, 32>(12.0f), *learner);
  CorruptiblePlant plant;
  TrainerStep<float> last;
  const int steps = steps_until_stopped(trainer, plant, 20000, last);
  EXPECT_EQ(steps, 501);
  EXPECT_EQ(last.status, TrainerStatus::RecoveryTimeout);
  EXPECT_EQ(last.voltage, 0.0f);
  EXPECT_EQ(trainer.supervisor().counters().episodes, 0);
}

TEST(HostileRlmpcTrainer, SettingsRefuseNonFiniteAndUnboundedValues) {
  auto learner = test::make_learner(RlmpcArchitecture::RlPlusMpc, 1);
  const auto nnmpc = test::lqr_network<float, 32>(12.0f);
  const float inf = std::numeric_limits<float>::infinity();
  const auto refused = [&](auto change) {
    auto s = test::short_trainer_settings(RlmpcArchitecture::RlPlusMpc);
    change(s);
    EXPECT_THROW((void)std::make_unique<SmallTrainer>(s, nnmpc, *learner), std::invalid_argument);
  };
  refused([&](auto& s) { s.reward_scale = inf; });
  refused([&](auto& s) { s.reward_scale = kHostileNaN; });
  refused([&](auto& s) { s.sample_time = inf; });
  refused([&](auto& s) { s.saturation = inf; });
  refused([&](auto& s) { s.reference.amplitude = kHostileNaN; });
  refused([&](auto& s) { s.reference.angular_frequency = inf; });
  refused([&](auto& s) { s.reference.offset = kHostileNaN; });
  refused([&](auto& s) { s.reference.amplitude_spread = inf; });
  refused([&](auto& s) { s.updates_per_step = 1000000; });
  refused([&](auto& s) { s.max_recovery_steps = 0; });
}

}  // namespace
}  // namespace rlmpc
