// Ddpg: TD targets and soft updates against hand computation, critic and actor gradients
// against central finite differences, TD3's delayed updates, warm-up, non-finite guard, warm
// start, exploration bounds, determinism under a fixed seed and the floating-point mode.
// Hostile*: non-finite networks, normalisations and transitions are refused; a NaN in the
// data or an overflow never reaches the learned weights.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "rlmpc/rl/ddpg.hpp"

namespace rlmpc {
namespace {

constexpr int kS = 3;
constexpr int kBatch = 6;
using Actor = DdpgActor<double, kS, 1, 8>;
using Critic = DdpgCritic<double, kS, 1, 8>;
using Learner = Ddpg<double, Actor, Critic, 64, kBatch>;
// The one-hidden-layer critic: its backward runs Mlp's fused hidden-layer kernels.
using CriticOneHidden = DdpgCriticOneHidden<double, kS, 1, 8>;
using LearnerOneHidden = Ddpg<double, Actor, CriticOneHidden, 64, kBatch>;
using Vec = Eigen::VectorXd;

DdpgSettings<double> small_settings() {
  DdpgSettings<double> s;
  s.action_bound = 2.0;
  s.warmup_steps = 0;
  s.target_smoothing = 0.1;
  s.actor_learning_rate = 1e-2;
  s.critic_learning_rate = 1e-2;
  s.discount = 0.9;
  s.final_layer_init = 0;  // full-size last layers: non-trivial Q and mu for the checks
  s.seed = 17;
  return s;
}

Learner::Sample make_batch(std::uint64_t seed) {
  RandomEngine rng(seed);
  Learner::Sample b;
  for (int j = 0; j < kBatch; ++j) {
    for (int i = 0; i < kS; ++i) {
      b.states(i, j) = 2 * rng.uniform() - 1;
      b.next_states(i, j) = 2 * rng.uniform() - 1;
    }
    b.actions(0, j) = 4 * rng.uniform() - 2;
    b.rewards(j) = -rng.uniform();
    b.not_done(j) = j % 3 == 1 ? 0.0 : 1.0;
  }
  return b;
}

Eigen::Vector4d join(const Eigen::Vector3d& s, double a) { return {s(0), s(1), s(2), a}; }

// The TD loss 1/M sum (Q(s_i, a_i) - y_i)^2 evaluated sample by sample with forward(x).
// Worst relative error of `analytic` against central differences (step h) of loss(net) over
// every parameter of `net` (perturbed in place and restored).
template <typename Net, typename Loss>
double worst_finite_difference_error(Net net, const Vec& analytic, Loss&& loss) {
  const double h = 1e-6;
  double worst = 0;
  for (int k = 0; k < Net::kParameterCount; ++k) {
    const double p = net.parameters()(k);
    net.parameters()(k) = p + h;
    const double up = loss(net);
    net.parameters()(k) = p - h;
    const double down = loss(net);
    net.parameters()(k) = p;
    const double numeric = (up - down) / (2 * h);
    worst = std::max(worst, std::abs(numeric - analytic(k)) / (1e-6 + std::abs(numeric)));
  }
  return worst;
}

template <typename CriticNet>
double td_loss(const CriticNet& critic, const Learner::Sample& b, const Learner::Row& y) {
  double loss = 0;
  for (int j = 0; j < kBatch; ++j) {
    const double e = critic.forward(join(b.states.col(j), b.actions(0, j)))(0) - y(j);
    loss += e * e;
  }
  return loss / kBatch;
}

// -J = -1/M sum Q(s_i, mu(s_i)), sample by sample.
template <typename CriticNet>
double negative_objective(const Actor& actor, const CriticNet& critic, const Learner::StateBatch& s) {
  double sum = 0;
  for (int j = 0; j < kBatch; ++j) {
    const Eigen::Vector3d sj = s.col(j);
    sum += critic.forward(join(sj, actor.forward(sj)(0)))(0);
  }
  return -sum / kBatch;
}

// A few updates so that the online networks and their targets differ.
template <typename AnyLearner>
void diverge_targets(AnyLearner& learner) {
  for (int k = 0; k < 3; ++k) learner.update(make_batch(100 + static_cast<std::uint64_t>(k)));
  ASSERT_FALSE(learner.actor() == learner.target_actor());
  ASSERT_FALSE(learner.critic() == learner.target_critic());
}

TEST(Ddpg, TdTargetMatchesHandComputationWithTargetNetworks) {
  auto learner = std::make_unique<Learner>(small_settings());
  diverge_targets(*learner);
  const auto b = make_batch(1);
  learner->compute_td_targets(b);
  for (int j = 0; j < kBatch; ++j) {
    const Eigen::Vector3d s2 = b.next_states.col(j);
    const double a2 = learner->target_actor().forward(s2)(0);
    const double q2 = learner->target_critic().forward(join(s2, a2))(0);
    const double y = b.rewards(j) + 0.9 * b.not_done(j) * q2;
    EXPECT_NEAR(learner->targets()(j), y, 1e-12) << "sample " << j;
    if (b.not_done(j) == 0.0) {
      EXPECT_EQ(learner->targets()(j), b.rewards(j));
    }
  }
}

TEST(Ddpg, Td3TargetTakesTheMinimumOfBothTargetCritics) {
  auto s = small_settings();
  s.twin_delayed = true;
  s.target_noise_clip = 0;  // smoothing noise clipped to zero: a' = mu'(s') exactly
  s.target_policy_noise = 5;
  auto learner = std::make_unique<Learner>(s);
  diverge_targets(*learner);
  ASSERT_FALSE(learner->target_critic(0) == learner->target_critic(1));
  const auto b = make_batch(2);
  learner->compute_td_targets(b);
  int first_smaller = 0;  // the minimum must pick each critic somewhere for the test to bite
  for (int j = 0; j < kBatch; ++j) {
    const Eigen::Vector3d s2 = b.next_states.col(j);
    const double a2 = learner->target_actor().forward(s2)(0);
    const double q1 = learner->target_critic(0).forward(join(s2, a2))(0);
    const double q2 = learner->target_critic(1).forward(join(s2, a2))(0);
    if (q1 < q2) ++first_smaller;
    EXPECT_NEAR(learner->targets()(j), b.rewards(j) + 0.9 * b.not_done(j) * std::min(q1, q2), 1e-12);
  }
  EXPECT_GT(first_smaller, 0);
  EXPECT_LT(first_smaller, kBatch);
}

TEST(Ddpg, Td3SmoothingNoiseStaysWithinItsClip) {
  // With clip c, the smoothed action lies in [mu' - c b, mu' + c b] and so the target lies
  // between the extremes of min(Q'_1, Q'_2) over that interval, bounded here by a fine scan.
  auto s = small_settings();
  s.twin_delayed = true;
  s.target_policy_noise = 0.3;
  s.target_noise_clip = 0.05;
  auto learner = std::make_unique<Learner>(s);
  diverge_targets(*learner);
  const auto b = make_batch(3);
  learner->compute_td_targets(b);
  for (int j = 0; j < kBatch; ++j) {
    const Eigen::Vector3d s2 = b.next_states.col(j);
    const double a2 = learner->target_actor().forward(s2)(0);
    double lo = 1e300, hi = -1e300;
    for (int k = 0; k <= 2000; ++k) {
      const double a = std::clamp(a2 + (k / 1000.0 - 1.0) * 0.05 * 2.0, -2.0, 2.0);
      const double q = std::min(learner->target_critic(0).forward(join(s2, a))(0),
                                learner->target_critic(1).forward(join(s2, a))(0));
      lo = std::min(lo, q);
      hi = std::max(hi, q);
    }
    const double y = learner->targets()(j);
    const double f = 0.9 * b.not_done(j);
    EXPECT_GE(y, b.rewards(j) + f * lo - 1e-9);
    EXPECT_LE(y, b.rewards(j) + f * hi + 1e-9);
  }
}

TEST(Ddpg, SoftUpdateMatchesHandComputation) {
  auto learner = std::make_unique<Learner>(small_settings());
  diverge_targets(*learner);
  const Vec actor_target_before = learner->target_actor().parameters();
  const Vec critic_target_before = learner->target_critic().parameters();
  const auto d = learner->update(make_batch(4));
  ASSERT_EQ(d.status, DdpgStatus::Updated);
  ASSERT_TRUE(d.actor_updated);
  const double tau = 0.1;
  const Vec expected_actor = tau * Vec(learner->actor().parameters()) + (1 - tau) * actor_target_before;
  const Vec expected_critic = tau * Vec(learner->critic().parameters()) + (1 - tau) * critic_target_before;
  EXPECT_LT((Vec(learner->target_actor().parameters()) - expected_actor).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((Vec(learner->target_critic().parameters()) - expected_critic).cwiseAbs().maxCoeff(), 1e-15);
}

// The gradient checks for both critic shapes: the two-hidden-layer critic runs Mlp's general
// backward, the one-hidden-layer critic its fused hidden-layer kernels.
template <typename AnyLearner>
class DdpgGradient : public ::testing::Test {};
using BothCriticShapes = ::testing::Types<Learner, LearnerOneHidden>;
TYPED_TEST_SUITE(DdpgGradient, BothCriticShapes);

TYPED_TEST(DdpgGradient, CriticGradientMatchesFiniteDifferencesOfTheTdLoss) {
  using CriticNet = typename TypeParam::CriticNetwork;
  auto learner = std::make_unique<TypeParam>(small_settings());
  diverge_targets(*learner);
  const auto b = make_batch(5);
  learner->compute_td_targets(b);
  const Learner::Row y = learner->targets();
  const double loss = learner->compute_critic_gradient(0, b);
  EXPECT_NEAR(loss, td_loss(learner->critic(), b, y), 1e-12);
  const Vec analytic = learner->critic_gradient(0);
  const double worst = worst_finite_difference_error(learner->critic(), analytic, [&](const CriticNet& net) {
    return td_loss(net, b, y);
  });
  EXPECT_LT(worst, 1e-5);
}

TYPED_TEST(DdpgGradient, ActorGradientMatchesFiniteDifferencesOfQOfMu) {
  auto learner = std::make_unique<TypeParam>(small_settings());
  diverge_targets(*learner);
  const auto b = make_batch(6);
  const double objective = learner->compute_actor_gradient(b.states);
  EXPECT_NEAR(-objective, negative_objective(learner->actor(), learner->critic(), b.states), 1e-12);
  const Vec analytic = learner->actor_gradient();
  ASSERT_GT(analytic.norm(), 1e-6);  // a vanishing gradient would pass trivially
  const double worst = worst_finite_difference_error(learner->actor(), analytic, [&](const Actor& net) {
    return negative_objective(net, learner->critic(), b.states);
  });
  EXPECT_LT(worst, 1e-5);
}

// The anchor term w / (M b^2) sum ||mu(s_i) - mu_0(s_i)||^2 (DdpgSettings::anchor_weight).
double anchor_term(const Actor& actor, const Actor& anchor, const Learner::StateBatch& s, double w, double b) {
  double sum = 0;
  for (int j = 0; j < kBatch; ++j) {
    const Eigen::Vector3d sj = s.col(j);
    const double d = actor.forward(sj)(0) - anchor.forward(sj)(0);
    sum += d * d;
  }
  return w * sum / (kBatch * b * b);
}

TEST(Ddpg, AnchorGradientMatchesFiniteDifferencesOfTheFullActorLoss) {
  auto s = small_settings();
  s.anchor_weight = 3.0;
  auto learner = std::make_unique<Learner>(s);
  diverge_targets(*learner);
  // An anchor that differs from the actor everywhere (another seed's network, same bound).
  auto other_settings = small_settings();
  other_settings.seed = 99;
  const Learner other(other_settings);
  learner->set_anchor(other.actor());
  const auto b = make_batch(8);
  learner->compute_actor_gradient(b.states);
  const Vec analytic = learner->actor_gradient();
  const double expected_anchor = anchor_term(learner->actor(), other.actor(), b.states, 3.0, 2.0);
  ASSERT_GT(expected_anchor, 1e-3);  // a vanishing anchor term would pass trivially
  EXPECT_NEAR(learner->anchor_loss(), expected_anchor, 1e-12);
  auto loss = [&](const Actor& a) {
    return negative_objective(a, learner->critic(), b.states) + anchor_term(a, other.actor(), b.states, 3.0, 2.0);
  };
  const double worst = worst_finite_difference_error(learner->actor(), analytic, [&](const Actor& net) {
    return loss(net);
  });
  EXPECT_LT(worst, 1e-5);
  // The same networks and anchor with anchor_weight 0: the paper's DDPG gradient, which differs.
  auto plain = std::make_unique<Learner>(small_settings());
  plain->set_actor(learner->actor());
  plain->set_critic(learner->critic());
  plain->set_anchor(other.actor());
  plain->compute_actor_gradient(b.states);
  EXPECT_EQ(plain->anchor_loss(), 0.0);
  EXPECT_GT((plain->actor_gradient() - analytic).norm(), 1e-6) << "the anchor term must change the gradient";
}

TEST(Ddpg, AnchorPullsTheActorBackToTheAnchorWhenTheCriticIsFlat) {
  auto s = small_settings();
  s.anchor_weight = 10.0;
  s.twin_delayed = false;
  auto learner = std::make_unique<Learner>(s);
  const Actor start = learner->actor();
  // Move the actor away from its anchor (= the initial actor), then flatten the critic: only
  // the anchor term drives the actor, which must return towards mu_0.
  learner->actor().parameters().array() += 0.05;
  learner->critic().weights<2>().setZero();
  learner->critic().bias<2>().setZero();
  const auto b = make_batch(9);
  const double before = anchor_term(learner->actor(), start, b.states, 10.0, 2.0);
  for (int k = 0; k < 200; ++k) {
    learner->compute_actor_gradient(b.states);
    learner->actor().parameters() -= 1e-2 * learner->actor_gradient();
  }
  const double after = anchor_term(learner->actor(), start, b.states, 10.0, 2.0);
  EXPECT_LT(after, 0.1 * before);
}

TEST(Ddpg, Td3DelaysTheActorAndTargetUpdates) {
  auto s = small_settings();
  s.twin_delayed = true;
  s.policy_delay = 3;
  auto learner = std::make_unique<Learner>(s);
  for (int k = 1; k <= 9; ++k) {
    const Actor actor_before = learner->actor();
    const Critic target_before = learner->target_critic(1);
    const Critic critic2_before = learner->critic(1);
    const auto d = learner->update(make_batch(static_cast<std::uint64_t>(200 + k)));
    ASSERT_EQ(d.status, DdpgStatus::Updated);
    EXPECT_FALSE(learner->critic(1) == critic2_before) << "both critics learn every step";
    const bool due = k % 3 == 0;
    EXPECT_EQ(d.actor_updated, due) << "update " << k;
    EXPECT_EQ(learner->actor() == actor_before, !due) << "update " << k;
    EXPECT_EQ(learner->target_critic(1) == target_before, !due) << "update " << k;
  }
  EXPECT_EQ(learner->critic_updates(), 9);
  EXPECT_EQ(learner->actor_updates(), 3);
}

TEST(Ddpg, WaitsForTheWarmUpThenUpdates) {
  auto s = small_settings();
  s.warmup_steps = 10;
  auto learner = std::make_unique<Learner>(s);
  const Actor initial = learner->actor();
  const Eigen::Vector3d x(0.1, 0.2, 0.3);
  for (int k = 0; k < 9; ++k) {
    learner->observe(x, learner->explore(x), -1.0, x, false);
    EXPECT_EQ(learner->update().status, DdpgStatus::WarmingUp);
  }
  EXPECT_TRUE(learner->actor() == initial);
  learner->observe(x, learner->explore(x), -1.0, x, false);
  const auto d = learner->update();
  EXPECT_EQ(d.status, DdpgStatus::Updated);
  EXPECT_TRUE(std::isfinite(d.critic_loss));
  EXPECT_FALSE(learner->actor() == initial);
}

// set_learning_rates is a schedule's hook: Adam's step is linear in its rate, so on the same
// batch half the actor rate moves the actor half as far, an actor rate of 0 freezes it, and the
// critic (same rate in both) moves identically.
TEST(Ddpg, SetLearningRatesScalesTheNextAdamSteps) {
  const auto b = make_batch(11);
  auto reference = std::make_unique<Learner>(small_settings());
  auto halved = std::make_unique<Learner>(small_settings());
  auto frozen = std::make_unique<Learner>(small_settings());
  const Actor initial = reference->actor();
  halved->set_learning_rates(0.5 * small_settings().actor_learning_rate, small_settings().critic_learning_rate);
  frozen->set_learning_rates(0.0, small_settings().critic_learning_rate);
  EXPECT_EQ(halved->actor_learning_rate(), 0.5 * small_settings().actor_learning_rate);
  EXPECT_EQ(halved->critic_learning_rate(), small_settings().critic_learning_rate);
  EXPECT_EQ(halved->settings().actor_learning_rate, small_settings().actor_learning_rate);
  for (auto* l : {reference.get(), halved.get(), frozen.get()}) ASSERT_EQ(l->update(b).status, DdpgStatus::Updated);
  const Vec step = reference->actor().parameters() - initial.parameters();
  const Vec half_step = halved->actor().parameters() - initial.parameters();
  ASSERT_GT(step.norm(), 0.0);
  EXPECT_LT((half_step - 0.5 * step).norm(), 1e-9 * step.norm());
  EXPECT_TRUE(frozen->actor() == initial);
  EXPECT_TRUE(halved->critic() == reference->critic());
  EXPECT_TRUE(frozen->critic() == reference->critic());
  EXPECT_THROW(halved->set_learning_rates(-1e-3, 1e-3), std::invalid_argument);
  EXPECT_THROW(halved->set_learning_rates(1e-3, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(halved->set_learning_rates(std::numeric_limits<double>::infinity(), 1e-3), std::invalid_argument);
  EXPECT_EQ(halved->actor_learning_rate(), 0.5 * small_settings().actor_learning_rate);  // unchanged by a refusal
}

// Rolling back (train_rlmpc --revert): after restore() the learner continues exactly as one that
// never took the steps in between, with the learning rates in force at the restore. TD3 with its
// smoothing noise clipped to 0 (deterministic targets) covers both critics, their targets and
// Adam moments; an even number of steps in between keeps the policy delay's phase.
TEST(Ddpg, RestoreReturnsToTheSavedLearner) {
  auto s = small_settings();
  s.twin_delayed = true;
  s.target_noise_clip = 0;
  auto rolled_back = std::make_unique<Learner>(s);
  auto straight = std::make_unique<Learner>(s);
  auto checkpoint = std::make_unique<Learner::Checkpoint>();
  for (std::uint64_t k = 0; k < 3; ++k) {
    for (auto* l : {rolled_back.get(), straight.get()}) ASSERT_EQ(l->update(make_batch(200 + k)).status, DdpgStatus::Updated);
  }
  rolled_back->save(*checkpoint);
  for (std::uint64_t k = 0; k < 4; ++k) ASSERT_EQ(rolled_back->update(make_batch(300 + k)).status, DdpgStatus::Updated);
  ASSERT_FALSE(rolled_back->actor() == straight->actor());
  ASSERT_FALSE(rolled_back->critic(1) == straight->critic(1));
  rolled_back->set_learning_rates(0.5 * s.actor_learning_rate, 0.25 * s.critic_learning_rate);
  straight->set_learning_rates(0.5 * s.actor_learning_rate, 0.25 * s.critic_learning_rate);
  rolled_back->restore(*checkpoint);
  EXPECT_EQ(rolled_back->actor_learning_rate(), 0.5 * s.actor_learning_rate);
  EXPECT_EQ(rolled_back->critic_learning_rate(), 0.25 * s.critic_learning_rate);
  for (std::uint64_t k = 0; k < 2; ++k) {
    for (auto* l : {rolled_back.get(), straight.get()}) ASSERT_EQ(l->update(make_batch(400 + k)).status, DdpgStatus::Updated);
  }
  EXPECT_TRUE(rolled_back->actor() == straight->actor());
  EXPECT_TRUE(rolled_back->target_actor() == straight->target_actor());
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(rolled_back->critic(i) == straight->critic(i)) << "critic " << i;
    EXPECT_TRUE(rolled_back->target_critic(i) == straight->target_critic(i)) << "target critic " << i;
  }
}

TEST(Ddpg, NonFiniteBatchChangesNothing) {
  auto learner = std::make_unique<Learner>(small_settings());
  auto b = make_batch(7);
  b.rewards(2) = std::nan("");
  const Actor actor = learner->actor();
  const Critic critic = learner->critic();
  const auto d = learner->update(b);
  EXPECT_EQ(d.status, DdpgStatus::NonFinite);
  EXPECT_TRUE(learner->actor() == actor);
  EXPECT_TRUE(learner->critic() == critic);
  EXPECT_TRUE(learner->target_critic() == critic);
  EXPECT_EQ(learner->critic_updates(), 0);
}

// update() flushes subnormals only while it runs (settings.flush_denormals): the caller's mode
// is the same before and after, whether the caller flushes or not.
TEST(Ddpg, UpdateRestoresTheCallersFloatingPointMode) {
  for (const bool flush : {true, false}) {
    auto s = small_settings();
    s.flush_denormals = flush;
    auto learner = std::make_unique<Learner>(s);
    ASSERT_FALSE(ScopedFlushDenormals::active());
    EXPECT_EQ(learner->update(make_batch(3)).status, DdpgStatus::Updated);
    EXPECT_FALSE(ScopedFlushDenormals::active());
    if (!ScopedFlushDenormals::kSupported) continue;
    const ScopedFlushDenormals caller_flushes;
    EXPECT_EQ(learner->update(make_batch(4)).status, DdpgStatus::Updated);
    EXPECT_TRUE(ScopedFlushDenormals::active());
  }
}

TEST(Ddpg, GradientClippingBoundsTheAppliedGradient) {
  auto s = small_settings();
  s.gradient_clip_norm = 1e-3;
  auto learner = std::make_unique<Learner>(s);
  const auto b = make_batch(8);
  learner->compute_td_targets(b);
  learner->compute_critic_gradient(0, b);
  const Vec raw = learner->critic_gradient(0);
  ASSERT_GT(raw.norm(), 1e-3);
  const auto d = learner->update(b);
  EXPECT_NEAR(d.critic_gradient_norm, raw.norm(), 1e-12);
  EXPECT_NEAR(learner->critic_gradient(0).norm(), 1e-3, 1e-12);
  EXPECT_NEAR(learner->critic_gradient(0).dot(raw) / (1e-3 * raw.norm()), 1.0, 1e-12);
}

TEST(Ddpg, ExploreStaysWithinTheBoundAndActIsDeterministic) {
  auto s = small_settings();
  s.noise.kind = NoiseKind::Gaussian;
  s.noise.scale = 3.0;  // 3 bounds: most samples saturate
  auto learner = std::make_unique<Learner>(s);
  RandomEngine rng(9);
  int saturated = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d x(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    const double a = learner->explore(x)(0);
    EXPECT_LE(std::abs(a), 2.0);
    if (std::abs(a) == 2.0) ++saturated;
    EXPECT_LE(std::abs(learner->act(x)(0)), 2.0);
    EXPECT_EQ(learner->act(x), learner->act(x));
  }
  EXPECT_GT(saturated, 50);

  s.noise.kind = NoiseKind::None;
  auto quiet = std::make_unique<Learner>(s);
  const Eigen::Vector3d x(0.3, -0.2, 0.1);
  EXPECT_EQ(quiet->explore(x), quiet->act(x));
}

TEST(Ddpg, NoiseScaleIsAFractionOfTheBound) {
  auto s = small_settings();
  s.noise.kind = NoiseKind::Gaussian;
  s.noise.scale = 0.25;
  auto learner = std::make_unique<Learner>(s);
  EXPECT_DOUBLE_EQ(learner->noise().scale(), 0.5);
}

TEST(Ddpg, WarmStartCopiesTheSourceExactly) {
  auto learner = std::make_unique<Learner>(small_settings());
  Actor nnmpc;
  nnmpc.initialize(99);
  nnmpc.output_scale().setConstant(2.0);
  nnmpc.input_offset() << 0.1, 0.2, 0.3;
  nnmpc.input_scale() << 2.0, 3.0, 4.0;
  learner->set_actor(nnmpc);
  const Eigen::Vector3d x(0.4, -0.5, 0.6);
  EXPECT_EQ(learner->act(x), nnmpc.forward(x));
  EXPECT_TRUE(learner->target_actor() == nnmpc);
  nnmpc.output_scale().setConstant(3.0);
  EXPECT_THROW(learner->set_actor(nnmpc), std::invalid_argument);
}

TEST(Ddpg, ActorOutputScaleIsTheBoundAndFinalLayerStartsSmall) {
  auto s = small_settings();
  s.final_layer_init = 3e-3;
  auto learner = std::make_unique<Learner>(s);
  EXPECT_EQ(learner->actor().output_scale()(0), 2.0);
  EXPECT_EQ(learner->critic().input_scale()(kS), 0.5);
  // |mu(s)| <= b * |w . h + c| <= b * 3e-3 (||h||_1 + 1): tiny for |s| <= 1.
  const Eigen::Vector3d x(0.5, -0.5, 0.5);
  EXPECT_LT(std::abs(learner->act(x)(0)), 0.2);
  EXPECT_LE(learner->actor().bias<1>().cwiseAbs().maxCoeff(), 3e-3);
  EXPECT_LE(learner->critic().weights<2>().cwiseAbs().maxCoeff(), 3e-3);
}

TEST(Ddpg, RejectsInvalidSettings) {
  auto s = small_settings();
  s.discount = 1.5;
  EXPECT_THROW(Learner{s}, std::invalid_argument);
  s = small_settings();
  s.target_smoothing = 0;
  EXPECT_THROW(Learner{s}, std::invalid_argument);
  s = small_settings();
  s.action_bound = -1;
  EXPECT_THROW(Learner{s}, std::invalid_argument);
  s = small_settings();
  s.policy_delay = 0;
  EXPECT_THROW(Learner{s}, std::invalid_argument);
  s = small_settings();
  s.anchor_weight = -1;
  EXPECT_THROW(Learner{s}, std::invalid_argument);
  s.anchor_weight = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Learner{s}, std::invalid_argument);
  Learner ok(small_settings());
  Actor wrong_bound = ok.actor();
  wrong_bound.output_scale().setConstant(5.0);
  EXPECT_THROW(ok.set_anchor(wrong_bound), std::invalid_argument);
}

// Runs a seeded learner on a deterministic toy environment; returns it after `steps` steps.
template <typename L>
std::unique_ptr<L> run_toy(const DdpgSettings<double>& s, int steps) {
  auto learner = std::make_unique<L>(s);
  Eigen::Vector3d x(0.5, -0.3, 0.2);
  for (int k = 0; k < steps; ++k) {
    const double a = learner->explore(x)(0);
    Eigen::Vector3d next(0.9 * x(0) + 0.1 * a, x(0), 0.5 * x(2) + 0.05 * a);
    const double r = -x.squaredNorm() - 0.1 * a * a;
    learner->observe(x, Eigen::Matrix<double, 1, 1>(a), r, next, false);
    learner->update();
    x = next;
  }
  return learner;
}

TEST(Ddpg, SameSeedGivesIdenticalParameters) {
  for (const bool td3 : {false, true}) {
    auto s = small_settings();
    s.twin_delayed = td3;
    s.noise.kind = NoiseKind::OrnsteinUhlenbeck;
    const auto a = run_toy<Learner>(s, 120);
    const auto b = run_toy<Learner>(s, 120);
    EXPECT_GT(a->critic_updates(), 100);
    EXPECT_TRUE(a->actor() == b->actor());
    EXPECT_TRUE(a->critic() == b->critic());
    EXPECT_TRUE(a->critic(1) == b->critic(1));
    EXPECT_TRUE(a->target_actor() == b->target_actor());
    s.seed += 1;
    const auto c = run_toy<Learner>(s, 120);
    EXPECT_FALSE(a->actor() == c->actor());
  }
}


TEST(HostileDdpg, NonFiniteNetworksAndNormalisationsAreRefusedNamingTheLayer) {
  auto learner = std::make_unique<Learner>(small_settings());
  const auto before = std::make_unique<Learner>(*learner);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Actor actor = learner->actor();
  actor.bias<1>()(0) = nan;
  try {
    learner->set_actor(actor);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Ddpg::set_actor: layer 1 bias 0 is NaN"), std::string::npos) << e.what();
  }
  EXPECT_THROW(learner->set_anchor(actor), std::invalid_argument);
  Critic critic = learner->critic();
  critic.weights<1>()(2, 3) = std::numeric_limits<double>::infinity();
  try {
    learner->set_critic(critic);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("layer 1 weight"), std::string::npos) << e.what();
  }
  EXPECT_THROW(learner->set_observation_normalization(Eigen::Vector3d(0, nan, 0), Eigen::Vector3d::Ones()),
               std::invalid_argument);
  EXPECT_THROW(learner->set_observation_normalization(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 1)),
               std::invalid_argument);
  EXPECT_TRUE(learner->actor() == before->actor());
  EXPECT_TRUE(learner->anchor() == before->anchor());
  EXPECT_TRUE(learner->critic() == before->critic());
}

TEST(HostileDdpg, NonFiniteTransitionsAreNotStored) {
  auto learner = std::make_unique<Learner>(small_settings());
  const Eigen::Vector3d x(0.1, 0.2, 0.3);
  const Eigen::Matrix<double, 1, 1> a(0.5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(learner->observe(Eigen::Vector3d(nan, 0, 0), a, -1.0, x, false));
  EXPECT_FALSE(learner->observe(x, Eigen::Matrix<double, 1, 1>(inf), -1.0, x, false));
  EXPECT_FALSE(learner->observe(x, a, nan, x, false));
  EXPECT_FALSE(learner->observe(x, a, -inf, x, true));
  EXPECT_FALSE(learner->observe(x, a, -1.0, Eigen::Vector3d(0, 0, inf), false));
  EXPECT_EQ(learner->buffer().size(), 0);
  EXPECT_EQ(learner->buffer().refused(), 5);
  EXPECT_TRUE(learner->observe(x, a, -1.0, x, false));
  EXPECT_EQ(learner->buffer().size(), 1);
}

// A batch with a NaN reward or an overflowing critic: NonFinite, nothing learned.
TEST(HostileDdpg, NaNBatchOrOverflowingCriticNeverReachesTheWeights) {
  auto learner = std::make_unique<Learner>(small_settings());
  const auto before = std::make_unique<Learner>(*learner);
  auto batch = make_batch(5);
  batch.rewards(2) = std::numeric_limits<double>::quiet_NaN();
  const auto d = learner->update(batch);
  EXPECT_EQ(d.status, DdpgStatus::NonFinite);
  EXPECT_TRUE(learner->critic() == before->critic());
  EXPECT_TRUE(learner->actor() == before->actor());
  EXPECT_EQ(learner->critic_updates(), 0);

  learner->critic(0).parameters().setConstant(1e300);
  const auto overflow = learner->update(make_batch(6));
  EXPECT_EQ(overflow.status, DdpgStatus::NonFinite);
  EXPECT_TRUE(learner->actor() == before->actor());
  EXPECT_TRUE(learner->critic(0).parameters().allFinite());
  EXPECT_TRUE(learner->target_critic(0) == before->target_critic(0));
}

}  // namespace
}  // namespace rlmpc
