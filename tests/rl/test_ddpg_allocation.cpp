// Proves that the DDPG hot path allocates nothing: update() (DDPG and TD3, with gradient
// clipping), act(), explore(), observe() and reset_episode() run under ScopedNoAllocation,
// which counts every call of the C allocator, Eigen's included. And that constructing
// the learner allocates nothing either (a microcontroller without a heap places it in static
// memory: embedded/cortex-m/on_device_learning.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <new>

#include "rlmpc/rl/ddpg.hpp"
#include "support/allocation_counter.hpp"

namespace rlmpc {
namespace {

using Actor = DdpgActor<float, 10>;
using Critic = DdpgCritic<float, 10>;
using CriticOne = DdpgCriticOneHidden<float, 10>;

template <typename C, int Batch>
void expect_no_allocation(bool td3) {
  DdpgSettings<float> s;
  s.action_bound = 3.0f;
  s.warmup_steps = 100;
  s.twin_delayed = td3;
  s.gradient_clip_norm = 1.0f;
  s.noise.kind = NoiseKind::OrnsteinUhlenbeck;
  auto learner = std::make_unique<Ddpg<float, Actor, C, 4096, Batch>>(s);  // set-up may allocate
  Eigen::Matrix<float, 10, 1> x = Eigen::Matrix<float, 10, 1>::Constant(0.1f);
  int updated = 0;
  {
    test::ScopedNoAllocation guard;
    for (int k = 0; k < 300; ++k) {
      const auto a = learner->explore(x);
      Eigen::Matrix<float, 10, 1> next = 0.9f * x;
      next(0) += 0.1f * a(0);
      learner->observe(x, a, -x.squaredNorm(), next, k % 50 == 49);
      if (learner->update().status == DdpgStatus::Updated) ++updated;
      x = k % 50 == 49 ? Eigen::Matrix<float, 10, 1>::Constant(0.1f) : next;
      if (k % 50 == 49) learner->reset_episode();
      const auto greedy = learner->act(x);
      EXPECT_TRUE(greedy.allFinite());
    }
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_EQ(updated, 300 - std::max(100, Batch) + 1);  // every step after the warm-up
}

// The learner constructed into storage obtained before the guard: its constructor (the networks'
// seeded initialisation, the replay buffer, the gradients) must not touch the heap.
template <typename C, int Batch>
void expect_construction_without_allocation() {
  using Learner = Ddpg<float, Actor, C, 4096, Batch>;
  DdpgSettings<float> s;
  s.action_bound = 3.0f;
  s.seed = 7;
  test::ConstructedInPlace<Learner> learner(s);
  EXPECT_EQ(learner.allocations(), 0u);
  // Constructed for real: the same networks as a heap-constructed learner with the same seed.
  const auto reference = std::make_unique<Learner>(s);
  EXPECT_EQ(learner->actor().parameters(), reference->actor().parameters());
  EXPECT_EQ(learner->critic().parameters(), reference->critic().parameters());
  EXPECT_EQ(learner->critic_gradient(0).size(), C::kParameterCount);
  EXPECT_EQ(learner->actor_gradient().size(), Actor::kParameterCount);
}

TEST(DdpgAllocation, ConstructionAllocatesNothing) {
  expect_construction_without_allocation<CriticOne, 64>();
  expect_construction_without_allocation<Critic, 64>();
}

TEST(DdpgAllocation, UpdateActExploreAllocateNothing) {
  expect_no_allocation<Critic, 64>(false);
  expect_no_allocation<Critic, 64>(true);
  expect_no_allocation<CriticOne, 128>(false);
}

}  // namespace
}  // namespace rlmpc
