// The RLMPC hot paths allocate nothing: act() of Warm Start RL and RL + MPC (float, the paper's
// 10-128-1 networks) and whole trainer steps (read, estimate, supervisor, act with exploration,
// observe, DDPG update, plant step) through training, an episode end, recovery and settling,
// under ScopedNoAllocation (every call of the C allocator counted, Eigen's included).
#include <gtest/gtest.h>

#include <memory>

#include "control/rlmpc_trainer_fixture.hpp"
#include "rlmpc/control/offset_free_nnmpc.hpp"
#include "rlmpc/control/rl_base_input.hpp"
#include "rlmpc/control/rl_plus_mpc.hpp"
#include "rlmpc/control/warm_start_rl.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"
#include "rlmpc/mpc/qube_offset_free_settings.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "support/allocation_counter.hpp"

namespace rlmpc {
namespace {

using Net = DdpgActor<float, 10>;

TEST(RlmpcAllocation, ActOfBothArchitecturesAllocatesNothing) {
  Net nnmpc;
  nnmpc.initialize(1, Initialization::PerActivation);
  nnmpc.output_scale().setConstant(12.0f);
  Net actor;
  actor.initialize(2, Initialization::PerActivation);
  actor.output_scale().setConstant(3.0f);
  auto warm = std::make_unique<WarmStartRl<Net>>(nnmpc);
  auto plus = std::make_unique<RlPlusMpc<Net, Net>>(nnmpc, actor);
  Eigen::Matrix<float, 4, 51> window;
  fill_horizon_window(SineReference<float>{}, 0.5f, 0.01f, window);
  Eigen::Vector4f x(0.1f, 0.02f, -0.3f, 0.1f);
  float sum = 0;
  {
    test::ScopedNoAllocation guard;
    for (int k = 0; k < 100; ++k) {
      x(0) = 0.001f * static_cast<float>(k);
      sum += warm->act(x, window).u(0) + plus->act(x, window).u(0);
    }
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(RlmpcAllocation, TrainerStepsAllocateNothing) {
  // Also with the recovery shield and the actor's anchor term (their hot paths).
  for (bool safe : {false, true}) {
  for (auto arch : {RlmpcArchitecture::RlPlusMpc, RlmpcArchitecture::WarmStartRl}) {
    auto learner_settings = test::small_learner_settings(arch, 9);
    learner_settings.anchor_weight = safe ? 1.0f : 0.0f;
    auto learner = std::make_unique<test::SmallLearner>(learner_settings);
    if (arch == RlmpcArchitecture::WarmStartRl) learner->set_actor(test::SmallActor(test::lqr_network<float, 32>(15.0f)));
    auto settings = test::short_trainer_settings(arch);
    settings.shield.enabled = safe;
    const auto model = discretize_zoh(QubeServo2<double>().linearized(), 0.01).cast<float>();
    settings.shield.a = model.A;
    settings.shield.b = model.B;
    auto trainer = std::make_unique<test::SmallTrainer>(settings, test::lqr_network<float, 32>(12.0f), *learner);
    auto plant = std::make_unique<test::CorruptiblePlant>();
    trainer->begin(*plant);
    int training = 0, finished = 0, recovery = 0;
    {
      test::ScopedNoAllocation guard;
      for (int k = 0; k < 400; ++k) {
        const auto s = trainer->step(*plant);
        training += s.decision.training();
        recovery += !s.decision.training();
        finished += s.episode_finished;
      }
      EXPECT_EQ(guard.allocations(), 0u);
    }
    EXPECT_GT(training, 100);
    EXPECT_GE(finished, 2);
    EXPECT_GT(recovery, 0);
    EXPECT_GT(learner->critic_updates(), 0);
  }
  }
}

// RL + MPC on the offset-free MPC (control/rl_base_input.hpp): its step in training and its
// track/applied hooks in recovery and settling allocate nothing either.
TEST(RlmpcAllocation, TrainerStepsOnTheOffsetFreeBaseAllocateNothing) {
  const auto arch = RlmpcArchitecture::RlPlusMpc;
  auto learner = std::make_unique<test::SmallLearner>(test::small_learner_settings(arch, 9));
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), 0.01);
  auto offset_free = std::make_unique<QubeOffsetFreeMpc>(input_disturbance_model(model), qube_paper_mpc_settings<double>(),
                                                         qube_offset_free_settings<double>());
  auto base = std::make_unique<MpcBaseInput<QubeOffsetFreeMpc>>(*offset_free, 0.01);
  auto trainer = std::make_unique<test::SmallTrainer>(test::short_trainer_settings(arch),
                                                      test::lqr_network<float, 32>(12.0f), *learner);
  trainer->set_base_input(base.get());
  auto plant = std::make_unique<test::CorruptiblePlant>();
  trainer->begin(*plant);
  int training = 0, recovery = 0;
  float last_voltage = 0;
  {
    test::ScopedNoAllocation guard;
    for (int k = 0; k < 400; ++k) {
      const auto s = trainer->step(*plant);
      training += s.decision.training();
      recovery += !s.decision.training();
      last_voltage = s.voltage;
    }
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_GT(training, 100);
  EXPECT_GT(recovery, 0);
  // The base was told the applied voltages: its last input is the trainer's last voltage.
  EXPECT_EQ(static_cast<float>(offset_free->last_input()(0)), last_voltage);
}

// The offset-free NNMPC's step (estimator, target, network) on the paper's 10-128-1 network.
TEST(RlmpcAllocation, OffsetFreeNnmpcActAllocatesNothing) {
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), 0.01);
  Net nnmpc;
  nnmpc.initialize(1, Initialization::PerActivation);
  nnmpc.output_scale().setConstant(12.0f);
  auto policy = std::make_unique<OffsetFreeNnmpc<Net>>(nnmpc, input_disturbance_model(model),
                                                       qube_offset_free_settings<double>());
  OffsetFreeNnmpc<Net>::Points points = OffsetFreeNnmpc<Net>::Points::Constant(0.5f);
  Eigen::Vector4d y(0.1, 0.01, 0.0, 0.0);
  double u = 0;
  {
    test::ScopedNoAllocation guard;
    for (int k = 0; k < 200; ++k) {
      const auto a = policy->act_from_points(y, points);
      u += a.u(0);
      y(0) += 1e-3;
    }
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_NE(u, 0.0);
}

}  // namespace
}  // namespace rlmpc
