// The library's Algorithm 1 harness (control/rlmpc_experiment_settings.hpp, rlmpc_checkpoint.hpp,
// rlmpc_training_run.hpp, rlmpc_table3.hpp): settings refused naming the field; checkpoint
// selection keeps the actor with the lowest evaluation cost and rolls a drifting learner back to
// the best one (a fake learner whose "actor" is an id with a known cost, then a tiny real run);
// the Table III aggregate is the mean/min/max of the per-seed costs the run returns; its
// baselines are the controllers evaluated on their own; the offset-free MPC row (issue 18) beats
// the nominal MPC on both real-world profiles, and the heavy profile is the lab one made harsher
// in exactly its documented fields; RL on top of the offset-free MPC with a zero actor is the
// offset-free MPC, and its training run deploys the actor scored on that base.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/rlmpc_trainer_fixture.hpp"
#include "rlmpc/control/offset_free_nnmpc.hpp"
#include "rlmpc/control/rlmpc_checkpoint.hpp"
#include "rlmpc/control/rlmpc_experiment_settings.hpp"
#include "rlmpc/control/rlmpc_table3.hpp"
#include "rlmpc/control/rlmpc_training_run.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/qube_offset_free_settings.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"

namespace rlmpc {
namespace experiment_test {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// `change(settings)` makes validate throw std::invalid_argument whose message names `field`.
template <typename Settings, typename Change>
void expect_refused(Change change, const std::string& field) {
  Settings s;
  change(s);
  try {
    validate(s);
    ADD_FAILURE() << field << ": accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(HostileRlmpcExperimentSettings, RefusesBadValuesNamingTheField) {
  using S = RlmpcExperimentSettings;
  EXPECT_NO_THROW(validate(S{}));
  const float inf = std::numeric_limits<float>::infinity();
  expect_refused<S>([](S& s) { s.lab_episodes = 0; }, "lab_episodes");
  expect_refused<S>([](S& s) { s.pretrain_episodes = -1; }, "pretrain_episodes");
  expect_refused<S>([](S& s) { s.critic_layers = 3; }, "critic_layers");
  expect_refused<S>([](S& s) { s.tau = 0; }, "tau");
  expect_refused<S>([](S& s) { s.critic_lr = static_cast<float>(kNaN); }, "critic_lr");
  expect_refused<S>([](S& s) { s.actor_lr = -1e-5f; }, "actor_lr");
  expect_refused<S>([](S& s) { s.warm_actor_lr = 2; }, "warm_actor_lr");
  expect_refused<S>([=](S& s) { s.reward_scale = inf; }, "reward_scale");
  expect_refused<S>([](S& s) { s.anchor = -1; }, "anchor");
  expect_refused<S>([](S& s) { s.updates_per_step = 1001; }, "updates_per_step");
  expect_refused<S>([](S& s) { s.shield_horizon = 0; }, "shield_horizon");
  expect_refused<S>([](S& s) { s.recovery_rate = 0; }, "recovery_rate");
  expect_refused<S>([=](S& s) { s.shield_alpha = inf; }, "shield_alpha");
  expect_refused<S>([](S& s) { s.checkpoint.eval_every = 0; }, "eval_every");
  expect_refused<S>([](S& s) { s.checkpoint.revert_lr = 0; }, "revert_lr");
}

TEST(HostileCheckpointSettings, RefusesBadValuesNamingTheField) {
  using S = CheckpointSettings;
  expect_refused<S>([](S& s) { s.eval_phases = 0; }, "eval_phases");
  expect_refused<S>([](S& s) { s.eval_phase = kNaN; }, "eval_phase");
  expect_refused<S>([](S& s) { s.revert = -0.1; }, "revert");
  expect_refused<S>([](S& s) { s.warm_revert = kNaN; }, "warm_revert");
  expect_refused<S>([](S& s) { s.revert_lr = 1.5; }, "revert_lr");
  expect_refused<S>([](S& s) { s.actor_lr_decay = -1; }, "actor_lr_decay");
  expect_refused<S>([](S& s) { s.selection = static_cast<CheckpointSelection>(7); }, "selection");
}

TEST(HostileRlmpcTable3Settings, RefusesBadValuesNamingTheField) {
  using S = RlmpcTable3Settings;
  expect_refused<S>([](S& s) { s.amplitudes.clear(); }, "amplitudes");
  expect_refused<S>([](S& s) { s.amplitudes.push_back(kNaN); }, "amplitudes");
  expect_refused<S>([](S& s) { s.seeds = 0; }, "seeds");
  expect_refused<S>([](S& s) { s.first_seed = -1; }, "first_seed");
  EXPECT_THROW((void)rlmpc_cost_spread({}, 0), std::invalid_argument);
  EXPECT_THROW((void)rlmpc_cost_spread({{1.0}}, 1), std::invalid_argument);
}

// A learner whose actor is an id (the lab episode that "produced" it), with the checkpoint
// interface of Ddpg: save/restore copy the id, the learning rates are observable.
struct FakeLearner {
  struct Actor {
    int id = 0;
  };
  struct Checkpoint {
    int id = -1;
  };
  struct Settings {
    float actor_learning_rate = 1e-3f;
  };
  Actor current;
  Settings base;
  float actor_lr = 1e-3f;
  float critic_lr = 1e-2f;
  int restores = 0;
  [[nodiscard]] const Actor& actor() const { return current; }
  void save(Checkpoint& c) const { c.id = current.id; }
  void restore(const Checkpoint& c) {
    current.id = c.id;
    ++restores;
  }
  [[nodiscard]] const Settings& settings() const { return base; }
  [[nodiscard]] float critic_learning_rate() const { return critic_lr; }
  void set_learning_rates(float a, float c) {
    actor_lr = a;
    critic_lr = c;
  }
};

struct FakeEpisode {
  double episode_return = 0;
};

// Runs `costs.size() - 1` lab episodes: episode n makes actor n (cost costs[n]); evaluates
// after every episode. Returns the ids evaluated in order.
std::vector<int> fake_run(RlmpcCheckpoint<FakeLearner>& checkpoint, FakeLearner& learner,
                          const std::vector<double>& costs) {
  const auto cost = [&](const FakeLearner::Actor& a) { return costs[static_cast<std::size_t>(a.id)]; };
  std::vector<int> evaluated;
  std::vector<FakeEpisode> history;
  checkpoint.start(cost);
  for (std::size_t n = 1; n < costs.size(); ++n) {
    learner.current.id = static_cast<int>(n);  // this episode's learning
    history.push_back({});
    checkpoint.after_episode(history, cost, [&](long, double, bool, const FakeLearner::Actor& a) { evaluated.push_back(a.id); });
  }
  checkpoint.finish(static_cast<long>(history.size()));
  return evaluated;
}

TEST(RlmpcCheckpoint, EvaluationSelectionKeepsTheLowestCostActor) {
  FakeLearner learner;
  CheckpointSettings s;
  s.eval_every = 1;
  const std::vector<double> costs{1.0, 0.9, 1.2, 0.5, 0.7, 0.6};  // lowest: actor 3
  RlmpcCheckpoint<FakeLearner> checkpoint(s, 0.0, static_cast<long>(costs.size() - 1), learner);
  const auto evaluated = fake_run(checkpoint, learner, costs);
  EXPECT_EQ(evaluated, (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(checkpoint.actor().id, 3);
  EXPECT_EQ(checkpoint.kept_episode(), 3);
  EXPECT_EQ(checkpoint.best_cost(), 0.5);
  EXPECT_EQ(checkpoint.final_cost(), 0.6);
  EXPECT_EQ(checkpoint.reverts(), 0);  // revert 0: never
  EXPECT_EQ(learner.restores, 0);
}

TEST(RlmpcCheckpoint, EvaluatesEveryNEpisodesAndTheLast) {
  FakeLearner learner;
  CheckpointSettings s;
  s.eval_every = 2;
  const std::vector<double> costs{1.0, 0.1, 0.8, 0.9, 0.95, 0.7};  // actor 1 (cheapest) is never evaluated
  RlmpcCheckpoint<FakeLearner> checkpoint(s, 0.0, 5, learner);
  EXPECT_EQ(fake_run(checkpoint, learner, costs), (std::vector<int>{2, 4, 5}));
  EXPECT_EQ(checkpoint.actor().id, 5);
  EXPECT_EQ(checkpoint.best_cost(), 0.7);
}

TEST(RlmpcCheckpoint, RollsBackToTheBestLearnerWhenAnEvaluationCostsMoreThanOnePlusFTimesTheBest) {
  FakeLearner learner;
  CheckpointSettings s;
  s.eval_every = 1;
  s.revert_lr = 0.5;
  // best 0.8 (actor 1): (1 + 0.1) x 0.8 = 0.88; 0.85 is tolerated, 0.95 rolls back.
  const std::vector<double> costs{1.0, 0.8, 0.85, 0.95};
  RlmpcCheckpoint<FakeLearner> checkpoint(s, 0.1, 3, learner);
  fake_run(checkpoint, learner, costs);
  EXPECT_EQ(checkpoint.reverts(), 1);
  EXPECT_EQ(learner.restores, 1);
  EXPECT_EQ(learner.current.id, 1);  // the learner continues from the best one
  EXPECT_EQ(checkpoint.actor().id, 1);
  EXPECT_FLOAT_EQ(learner.actor_lr, 1e-3f * 0.5f);  // the actor's step scaled by revert_lr
  EXPECT_FLOAT_EQ(learner.critic_lr, 1e-2f);        // the critic's unchanged
}

TEST(RlmpcCheckpoint, ReturnSelectionKeepsTheBestTenEpisodeWindowAndLastTheFinalActor) {
  FakeLearner learner;
  CheckpointSettings s;
  s.selection = CheckpointSelection::Return;
  RlmpcCheckpoint<FakeLearner> checkpoint(s, 0.1, 14, learner);
  const auto no_cost = [](const FakeLearner::Actor&) -> double { throw std::logic_error("Return never evaluates"); };
  checkpoint.start(no_cost);
  std::vector<FakeEpisode> history;
  const std::vector<double> returns{-5, -5, -5, -5, -5, -5, -5, -5, -5, -5, -1, -9, -9, -9};  // best window ends at 11
  for (std::size_t n = 0; n < returns.size(); ++n) {
    learner.current.id = static_cast<int>(n + 1);
    history.push_back({returns[n]});
    checkpoint.after_episode(history, no_cost, [](long, double, bool, const FakeLearner::Actor&) {});
  }
  checkpoint.finish(14);
  EXPECT_EQ(checkpoint.kept_episode(), 11);
  EXPECT_EQ(checkpoint.actor().id, 11);
  EXPECT_TRUE(std::isnan(checkpoint.best_cost()));

  FakeLearner last_learner;
  s.selection = CheckpointSelection::Last;
  RlmpcCheckpoint<FakeLearner> last(s, 0.0, 3, last_learner);
  fake_run(last, last_learner, {1.0, 0.1, 0.2, 0.3});
  EXPECT_EQ(last.actor().id, 3);
  EXPECT_EQ(last.kept_episode(), 3);
}

// A tiny real run: 1 pre-training + 3 lab episodes on the small learner of the trainer tests,
// an evaluation after every lab episode; the observer records every evaluation.
struct RecordingObserver : RlmpcTable3Observer {
  std::map<long, double> evaluations;  // lab episode -> cost (per run: cleared at on_run_start)
  std::vector<std::vector<double>> run_costs;
  std::vector<test::SmallActor> run_actors;
  void on_run_start(RlmpcArchitecture, std::uint64_t) { evaluations.clear(); }
  void on_evaluation(long episode, double cost, bool, const test::SmallActor&) { evaluations[episode] = cost; }
  void on_run(RlmpcArchitecture, std::uint64_t, const RlmpcTrainingRun<test::SmallActor>& run,
              const std::vector<double>& costs) {
    run_costs.push_back(costs);
    run_actors.push_back(run.actor);
  }
};

RlmpcExperimentSettings tiny_settings() {
  RlmpcExperimentSettings s;
  s.pretrain_episodes = 1;
  s.lab_episodes = 3;
  s.checkpoint.eval_every = 1;
  s.checkpoint.eval_phases = 1;
  return s;
}

TEST(RlmpcTrainingRun, DeploysTheActorWithTheLowestEvaluationCost) {
  const auto nnmpc = test::lqr_network<float, 32>(12.0f);
  const auto observations = nnmpc_closed_loop_observations(nnmpc);
  const RlmpcExperimentSettings s = tiny_settings();
  RecordingObserver observer;
  const auto run = run_rlmpc_training<test::SmallLearner>(RlmpcArchitecture::RlPlusMpc, nnmpc, observations, s, 3,
                                                          observer);
  ASSERT_FALSE(run.fault);
  ASSERT_EQ(run.lab_returns.size(), 3U);
  ASSERT_EQ(observer.evaluations.size(), 4U);  // the initial actor and after each lab episode
  const auto best = std::min_element(observer.evaluations.begin(), observer.evaluations.end(),
                                     [](const auto& a, const auto& b) { return a.second < b.second; });
  EXPECT_EQ(run.best_cost, best->second);
  EXPECT_EQ(run.kept_episode, best->first);
  EXPECT_EQ(run.final_cost, observer.evaluations.rbegin()->second);
  // The deployed actor is the one that was scored: evaluated again, the same cost.
  EXPECT_EQ(rlmpc_selection_cost(RlmpcArchitecture::RlPlusMpc, nnmpc, run.actor, s), run.best_cost);
}

TEST(RlmpcTable3, AggregateIsTheMeanMinAndMaxOfThePerSeedCosts) {
  // By hand: seeds {1, 2}, {3, 6}, {2, 1}: amplitude 1 has mean 3, min 1, max 6.
  const CostSpread hand = rlmpc_cost_spread({{1, 2}, {3, 6}, {2, 1}}, 1);
  EXPECT_DOUBLE_EQ(hand.mean, 3.0);
  EXPECT_EQ(hand.min, 1.0);
  EXPECT_EQ(hand.max, 6.0);

  const auto nnmpc = test::lqr_network<float, 32>(12.0f);
  const auto observations = nnmpc_closed_loop_observations(nnmpc);
  RlmpcExperimentSettings s = tiny_settings();
  s.pretrain_episodes = 0;
  s.lab_episodes = 1;
  RlmpcTable3Settings table;
  table.amplitudes = {0.5, 1.0};
  table.seeds = 2;
  RecordingObserver observer;
  const RlmpcTable3Result t = run_rlmpc_table3<test::SmallLearner>(nnmpc, observations, s, table, {}, observer);
  ASSERT_EQ(t.runs, 4);
  ASSERT_EQ(observer.run_costs.size(), 4U);  // Warm Start RL seeds 1, 2, then RL + MPC seeds 1, 2
  ASSERT_EQ(t.mpc.size(), 2U);
  ASSERT_EQ(t.nnmpc.size(), 2U);
  for (const RlmpcArchitecture a : {RlmpcArchitecture::WarmStartRl, RlmpcArchitecture::RlPlusMpc}) {
    const auto& per_seed = t.rl[RlmpcTable3Result::index(a)];
    ASSERT_EQ(per_seed.size(), 2U);
    const std::size_t first_run = a == RlmpcArchitecture::WarmStartRl ? 0 : 2;
    for (std::size_t i = 0; i < 2; ++i) {
      const double c0 = per_seed[0][i];
      const double c1 = per_seed[1][i];
      EXPECT_EQ(c0, observer.run_costs[first_run][i]);
      EXPECT_EQ(c1, observer.run_costs[first_run + 1][i]);
      // The per-seed cost is the deployed actor's J_ac on that amplitude.
      EXPECT_EQ(c0, evaluate_rl_actor(a, nnmpc, observer.run_actors[first_run], table.amplitudes[i], nullptr));
      const CostSpread spread = t.spread(a, i);
      EXPECT_DOUBLE_EQ(spread.mean, (c0 + c1) / 2);
      EXPECT_EQ(spread.min, std::min(c0, c1));
      EXPECT_EQ(spread.max, std::max(c0, c1));
    }
  }
  EXPECT_GT(t.mpc[1], t.mpc[0]);  // a larger amplitude costs the MPC more (J_ac is a tracking cost)
  // The baseline columns are the controllers themselves, built and evaluated again here.
  ASSERT_EQ(t.offset_free.size(), 2U);
  const auto model = discretize_zoh(QubeServo2<double>(s.simulation.parameters).linearized(), kLabSampleTime);
  auto mpc = std::make_unique<Mpc<4, 1, 50>>(model, qube_paper_mpc_settings<double>());
  auto offset_free = make_qube_offset_free_mpc(s);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(t.mpc[i], evaluate_mpc_on_lab(*mpc, table.amplitudes[i], nullptr, s.lab));
    EXPECT_EQ(t.offset_free[i], evaluate_mpc_on_lab(*offset_free, table.amplitudes[i], nullptr, s.lab));
    EXPECT_EQ(t.nnmpc[i], evaluate_nnmpc(nnmpc, table.amplitudes[i], nullptr, s.lab));
  }
  ASSERT_EQ(t.offset_free_nnmpc.size(), 2U);
  OffsetFreeNnmpc<test::SmallActor> offset_free_nnmpc(nnmpc, input_disturbance_model(model), s.offset_free);
  EXPECT_EQ(t.offset_free_nnmpc[1], evaluate_points_policy_on_lab(offset_free_nnmpc, table.amplitudes[1], nullptr, s.lab));
}

// The offset-free NNMPC (control/offset_free_nnmpc.hpp) is the network on the shifted estimate
// plus the input shift, checked step by step on 14 s of the lab plant (the tests' LQR network as
// the NNMPC); the lab mismatch moves d^; bad input fails safe, a bad limit is refused.
TEST(OffsetFreeNnmpc, IsTheNetworkOnTheShiftedStatePlusTheInputShift) {
  const auto nnmpc = test::lqr_network<float, 32>(12.0f);
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), kLabSampleTime);
  const RlmpcExperimentSettings s;
  OffsetFreeNnmpc<test::SmallActor> policy(nnmpc, input_disturbance_model(model), s.offset_free);
  int checked = 0;
  double largest_shift = 0;
  evaluate_on_lab(
      [&](const Eigen::Vector4d& x, double t, const SineReference<double>& ref) {
        OffsetFreeNnmpc<test::SmallActor>::Points points;
        for (int j = 0; j < 6; ++j) points(j) = static_cast<float>(ref.value(t + j * 10 * kLabSampleTime));
        const auto a = policy.act_from_points(x, points);
        // u = sat_12(network([x^ - x_d, C]) + u_d), recomputed from the policy's own estimate.
        test::SmallActor::Input s;
        s.head<4>() = (policy.state_estimate() - policy.state_shift()).cast<float>();
        s.tail<6>() = points;
        EXPECT_EQ(a.status, PolicyStatus::Ok);
        EXPECT_EQ(a.u(0), std::clamp(static_cast<double>(nnmpc.forward(s)(0)) + policy.input_shift()(0), -12.0, 12.0));
        // For the QUBE's input disturbance x_d = 0 and u_d = -d^ (an integrator in theta).
        EXPECT_LE(policy.state_shift().norm(), 1e-12);  // rounding of the inverted target matrix
        EXPECT_NEAR(policy.input_shift()(0), -policy.disturbance_estimate()(0), 1e-12);
        largest_shift = std::max(largest_shift, std::abs(policy.input_shift()(0)));
        ++checked;
        policy.set_last_input(a.u);
        return a;
      },
      1.0, nullptr);
  EXPECT_EQ(checked, kLabEvaluationSteps);
  EXPECT_GT(largest_shift, 1e-3);  // the lab mismatch moves d^: the test sees the shift act

  policy.reset();
  OffsetFreeNnmpc<test::SmallActor>::Points points = OffsetFreeNnmpc<test::SmallActor>::Points::Zero();
  const auto bad = policy.act_from_points(Eigen::Vector4d::Constant(std::nan("")), points);
  EXPECT_EQ(bad.status, PolicyStatus::InvalidInput);
  EXPECT_EQ(bad.u(0), 0.0);
  EXPECT_THROW(OffsetFreeNnmpc<test::SmallActor>(nnmpc, input_disturbance_model(model), s.offset_free, 0.0),
               std::invalid_argument);
}

// The claim of docs/rlmpc.md's extended table, on 1.0 sin(t): the shipped offset-free design
// (qube_offset_free_settings) costs less than the nominal MPC on the lab plant and on the
// heavy plant it was not tuned on, and the heavy plant costs the MPC more than the lab plant.
TEST(RlmpcTable3, OffsetFreeMpcBeatsTheNominalMpcOnBothRealWorlds) {
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), kLabSampleTime);
  auto mpc = std::make_unique<Mpc<4, 1, 50>>(model, qube_paper_mpc_settings<double>());
  auto offset_free = std::make_unique<QubeOffsetFreeMpc>(input_disturbance_model(model), qube_paper_mpc_settings<double>(),
                                                         qube_offset_free_settings<double>());
  const double mpc_lab = evaluate_mpc_on_lab(*mpc, 1.0, nullptr, lab_profile<double>());
  const double mpc_heavy = evaluate_mpc_on_lab(*mpc, 1.0, nullptr, heavy_lab_profile<double>());
  EXPECT_LT(evaluate_mpc_on_lab(*offset_free, 1.0, nullptr, lab_profile<double>()), mpc_lab);
  EXPECT_LT(evaluate_mpc_on_lab(*offset_free, 1.0, nullptr, heavy_lab_profile<double>()), mpc_heavy);
  EXPECT_GT(mpc_heavy, mpc_lab);
}

// RL on top of the offset-free MPC: with a zero actor, u = the offset-free MPC's own u at every
// step (the same J_ac as the controller alone); a tiny real run deploys the actor whose
// evaluation on that base scored best, and the base is in use (another cost than on the NNMPC).
TEST(RlOnOffsetFreeMpc, ZeroActorIsTheOffsetFreeMpc) {
  const test::SmallActor zero;  // all weights 0: the correction is exactly 0 V
  ASSERT_EQ(zero.forward(test::SmallActor::Input::Ones())(0), 0.0f);
  const RlmpcExperimentSettings s;
  auto a = make_qube_offset_free_mpc(s);
  auto b = make_qube_offset_free_mpc(s);
  LabLog on_base;
  LabLog alone;
  EXPECT_EQ(evaluate_rl_on_mpc(zero, *a, 1.0, &on_base), evaluate_mpc_on_lab(*b, 1.0, &alone));
  ASSERT_EQ(on_base.steps, alone.steps);
  ASSERT_GT(alone.steps, 0);
  EXPECT_TRUE(on_base.input.leftCols(alone.steps) == alone.input.leftCols(alone.steps));
}

TEST(RlOnOffsetFreeMpc, TinyRunDeploysTheBestActorEvaluatedOnTheOffsetFreeBase) {
  const auto nnmpc = test::lqr_network<float, 32>(12.0f);
  const auto observations = nnmpc_closed_loop_observations(nnmpc);
  RlmpcExperimentSettings s = tiny_settings();
  s.offset_free_base = true;
  RecordingObserver observer;
  const auto run = run_rlmpc_training<test::SmallLearner>(RlmpcArchitecture::RlPlusMpc, nnmpc, observations, s, 3,
                                                          observer);
  ASSERT_FALSE(run.fault);
  ASSERT_EQ(run.lab_returns.size(), 3U);
  ASSERT_EQ(observer.evaluations.size(), 4U);
  const double cost = rlmpc_selection_cost(RlmpcArchitecture::RlPlusMpc, nnmpc, run.actor, s);
  EXPECT_EQ(cost, run.best_cost);
  RlmpcExperimentSettings on_nnmpc = s;
  on_nnmpc.offset_free_base = false;
  EXPECT_NE(rlmpc_selection_cost(RlmpcArchitecture::RlPlusMpc, nnmpc, run.actor, on_nnmpc), cost);
}

TEST(LabProfiles, HeavyIsTheLabProfileWithItsDocumentedChanges) {
  const auto lab = lab_profile<double>();
  const auto heavy = heavy_lab_profile<double>();
  const QubeServo2Parameters<double> nominal{};
  EXPECT_DOUBLE_EQ(heavy.parameters.pendulum_mass, 1.15 * nominal.pendulum_mass);
  EXPECT_DOUBLE_EQ(heavy.arm_viscous_friction, nominal.arm_damping);
  EXPECT_DOUBLE_EQ(heavy.arm_coulomb_friction, 0.0009);
  EXPECT_EQ(heavy.actuation_delay, 2);
  EXPECT_GT(heavy.parameters.pendulum_mass, lab.parameters.pendulum_mass);
  EXPECT_GT(heavy.arm_viscous_friction, lab.arm_viscous_friction);
  EXPECT_GT(heavy.arm_coulomb_friction, lab.arm_coulomb_friction);
  EXPECT_GT(heavy.actuation_delay, lab.actuation_delay);
  // Everything else as the lab profile.
  const auto& same = heavy;
  EXPECT_EQ(same.parameters.arm_mass, lab.parameters.arm_mass);
  EXPECT_EQ(same.parameters.motor_resistance, lab.parameters.motor_resistance);
  EXPECT_EQ(same.parameters.torque_constant, lab.parameters.torque_constant);
  EXPECT_EQ(same.parameters.back_emf_constant, lab.parameters.back_emf_constant);
  EXPECT_EQ(same.parameters.pendulum_damping, lab.parameters.pendulum_damping);
  EXPECT_EQ(same.encoder_resolution, lab.encoder_resolution);
  EXPECT_EQ(same.seed, lab.seed);
}

}  // namespace experiment_test
}  // namespace rlmpc
