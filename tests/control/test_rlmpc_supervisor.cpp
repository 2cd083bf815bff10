// The RLMPC reward/penalty against the paper's formula written out here, the constraint table's
// zones at and around each boundary, and every transition of the safety supervisor's state
// machine (soft violation -> recovering -> settling -> new episode; hard violation and NaN ->
// fault, absorbing).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "rlmpc/control/reward.hpp"
#include "rlmpc/control/safety_supervisor.hpp"

namespace rlmpc {
namespace {

using State = Eigen::Vector4d;
using Input = Eigen::Matrix<double, 1, 1>;

TEST(RlmpcReward, InsideTheSoftRangeIsTheNegatedPaperCost) {
  const State x(0.3, -0.2, 1.0, -2.0);
  const Input u(2.5);
  const double c1 = 0.7;
  const auto r = rlmpc_reward(x, u, c1);
  const double paper = -5 * (0.3 - 0.7) * (0.3 - 0.7) - 5 * 0.2 * 0.2 - 0.5 * 2.5 * 2.5;
  EXPECT_NEAR(r.reward, paper, 1e-14);
  EXPECT_FALSE(r.terminal);
}

TEST(RlmpcReward, SoftViolationGivesThePenaltyAndEndsTheEpisode) {
  const Input u(1.0);
  for (const State& x : {State(0.0, 0.4, 0, 0), State(0.0, -0.45, 0, 0), State(1.5, 0.0, 0, 0),
                         State(-1.7, 0.1, 0, 0), State(0.0, 0.6, 0, 0)}) {
    const auto r = rlmpc_reward(x, u, 0.0);
    EXPECT_EQ(r.reward, -1000.0) << x.transpose();
    EXPECT_TRUE(r.terminal);
  }
  const auto just_inside = rlmpc_reward(State(1.4999, 0.3999, 0, 0), u, 0.0);
  EXPECT_FALSE(just_inside.terminal);
  EXPECT_NEAR(just_inside.reward, -(5 * 1.4999 * 1.4999 + 5 * 0.3999 * 0.3999 + 0.5), 1e-12);
  // The paper's rule Penalty > |-5 (alpha_2 - c1)^2 - 5 beta_2^2| holds for its table.
  EXPECT_GT(-just_inside.reward, 0.0);
  EXPECT_LT(-just_inside.reward, 1000.0);
}

TEST(RlmpcReward, ZonesFollowTheConstraintTable) {
  const RlmpcConstraints<double> c;
  EXPECT_EQ(classify(State(0.19, 0.09, 5, 5), c), ConstraintZone::Reset);
  EXPECT_EQ(classify(State(0.2, 0.0, 0, 0), c), ConstraintZone::Soft);
  EXPECT_EQ(classify(State(0.0, -0.1, 0, 0), c), ConstraintZone::Soft);
  EXPECT_EQ(classify(State(1.49, 0.39, 0, 0), c), ConstraintZone::Soft);
  EXPECT_EQ(classify(State(1.5, 0.0, 0, 0), c), ConstraintZone::SoftViolation);
  EXPECT_EQ(classify(State(0.0, 0.49, 0, 0), c), ConstraintZone::SoftViolation);
  EXPECT_EQ(classify(State(0.0, 0.5, 0, 0), c), ConstraintZone::HardViolation);
  EXPECT_EQ(classify(State(-2.0, 0.0, 0, 0), c), ConstraintZone::HardViolation);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(classify(State(0.0, 0.0, nan, 0), c), ConstraintZone::NonFinite);
  EXPECT_EQ(classify(State(std::numeric_limits<double>::infinity(), 0, 0, 0), c), ConstraintZone::NonFinite);
}

TEST(RlmpcReward, LookaheadEndsFastMotionsEarly) {
  RlmpcConstraints<double> c;
  const State falling(0.0, 0.3, 0.0, 3.0);  // alpha 0.3 rad, falling at 3 rad/s
  EXPECT_EQ(classify(falling, c), ConstraintZone::Soft);  // the paper's table: still inside
  c.soft_lookahead = 0.05;                               // 0.3 + 0.05 * 3 = 0.45 >= 0.4
  EXPECT_EQ(classify(falling, c), ConstraintZone::SoftViolation);
  EXPECT_EQ(classify(State(0.0, 0.3, 0.0, 1.0), c), ConstraintZone::Soft);  // 0.35 < 0.4
  EXPECT_EQ(classify(State(1.2, 0.0, 7.0, 0.0), c), ConstraintZone::SoftViolation);  // 1.55 >= 1.5
  EXPECT_EQ(classify(State(0.0, 0.0, 7.0, 0.0), c), ConstraintZone::Reset);  // only the soft check looks ahead
  c.soft_lookahead = -1;
  EXPECT_THROW(validate(c), std::invalid_argument);
}

TEST(RlmpcReward, InvalidTablesAreRejected) {
  RlmpcConstraints<double> c;
  c.soft_alpha = 0.05;  // below the reset range
  EXPECT_THROW(validate(c), std::invalid_argument);
  c = {};
  c.penalty = 10;  // smaller than the cost at the soft boundary (5 1.5^2 + 5 0.4^2 = 12.05)
  EXPECT_THROW(validate(c), std::invalid_argument);
  EXPECT_NO_THROW(validate(RlmpcConstraints<double>{}));
}

SupervisorSettings<double> short_settings() {
  SupervisorSettings<double> s;
  s.episode_steps = 5;
  s.settle_steps = 3;
  return s;
}

// Feeds `steps` copies of x and returns the last decision.
SupervisorDecision feed(SafetySupervisor<double>& sup, const State& x, int steps) {
  SupervisorDecision d;
  for (int i = 0; i < steps; ++i) d = sup.update(x);
  return d;
}

TEST(SafetySupervisor, StartsRecoveringAndStartsAnEpisodeAfterTheDwell) {
  SafetySupervisor<double> sup(short_settings());
  EXPECT_EQ(sup.mode(), SupervisorMode::Recovering);
  auto d = sup.update(State(0.5, 0.2, 0, 0));  // outside the reset range
  EXPECT_EQ(d.mode, SupervisorMode::Recovering);
  EXPECT_EQ(d.event, SupervisorEvent::None);
  d = sup.update(State(0.1, 0.05, 0, 0));
  EXPECT_EQ(d.event, SupervisorEvent::ReachedReset);
  EXPECT_EQ(d.mode, SupervisorMode::Settling);  // 1 of 3 dwell steps
  d = sup.update(State(0.1, 0.05, 0, 0));
  EXPECT_EQ(d.mode, SupervisorMode::Settling);
  d = sup.update(State(0.1, 0.05, 0, 0));
  EXPECT_EQ(d.event, SupervisorEvent::EpisodeStarted);
  EXPECT_EQ(d.mode, SupervisorMode::Training);
  EXPECT_EQ(sup.counters().episodes, 1);
}

TEST(SafetySupervisor, LeavingTheResetRangeOrMovingFastRestartsTheDwell) {
  SafetySupervisor<double> sup(short_settings());
  feed(sup, State(0.0, 0.0, 0, 0), 2);  // reached + 1 dwell step... 2 of 3
  auto d = sup.update(State(0.3, 0.0, 0, 0));
  EXPECT_EQ(d.event, SupervisorEvent::LeftReset);
  EXPECT_EQ(d.mode, SupervisorMode::Recovering);
  d = feed(sup, State(0.0, 0.0, 0, 0), 2);
  EXPECT_EQ(d.mode, SupervisorMode::Settling);
  d = sup.update(State(0.0, 0.0, 3.0, 0));  // in range but the arm still moves at 3 rad/s
  EXPECT_EQ(d.mode, SupervisorMode::Settling);
  d = feed(sup, State(0.0, 0.0, 0, 0), 2);
  EXPECT_EQ(d.mode, SupervisorMode::Settling);  // the fast sample reset the count
  d = sup.update(State(0.0, 0.0, 0, 0));
  EXPECT_EQ(d.event, SupervisorEvent::EpisodeStarted);
}

TEST(SafetySupervisor, SoftViolationRecoversSettlesAndStartsANewEpisode) {
  SafetySupervisor<double> sup(short_settings());
  auto d = feed(sup, State::Zero(), 3);
  ASSERT_EQ(d.event, SupervisorEvent::EpisodeStarted);
  d = sup.update(State(0.8, 0.3, 0, 0));  // soft range: training continues
  EXPECT_EQ(d.mode, SupervisorMode::Training);
  EXPECT_EQ(d.event, SupervisorEvent::None);
  d = sup.update(State(0.8, 0.42, 0, 0));  // soft violation
  EXPECT_EQ(d.event, SupervisorEvent::SoftViolation);
  EXPECT_EQ(d.mode, SupervisorMode::Recovering);
  EXPECT_EQ(d.zone, ConstraintZone::SoftViolation);
  EXPECT_EQ(sup.counters().soft_violations, 1);
  d = sup.update(State(0.5, 0.45, 0, 0));  // still violating the soft range while recovering: no new event
  EXPECT_EQ(d.mode, SupervisorMode::Recovering);
  EXPECT_EQ(d.event, SupervisorEvent::None);
  EXPECT_EQ(sup.counters().soft_violations, 1);
  d = sup.update(State(0.05, 0.0, 0, 0));
  EXPECT_EQ(d.event, SupervisorEvent::ReachedReset);
  d = feed(sup, State(0.05, 0.0, 0, 0), 2);
  EXPECT_EQ(d.event, SupervisorEvent::EpisodeStarted);
  EXPECT_EQ(sup.counters().episodes, 2);
}

TEST(SafetySupervisor, InterveneEndsTheEpisodeLikeASoftViolationOnlyWhileTraining) {
  SafetySupervisor<double> sup(short_settings());
  // Outside Training the shield's edge does not exist: nothing changes.
  auto d = sup.intervene(ConstraintZone::Soft);
  EXPECT_EQ(d.event, SupervisorEvent::None);
  EXPECT_EQ(d.mode, SupervisorMode::Recovering);
  d = feed(sup, State::Zero(), 3);
  ASSERT_EQ(d.event, SupervisorEvent::EpisodeStarted);
  d = sup.update(State(0.8, 0.3, 0, 0));
  ASSERT_EQ(d.mode, SupervisorMode::Training);
  const long training_steps = sup.counters().training_steps;
  d = sup.intervene(d.zone);
  EXPECT_EQ(d.event, SupervisorEvent::PredictedViolation);
  EXPECT_EQ(d.mode, SupervisorMode::Recovering);
  EXPECT_EQ(sup.counters().predicted_violations, 1);
  EXPECT_EQ(sup.counters().soft_violations, 0);
  EXPECT_EQ(sup.counters().training_steps, training_steps - 1) << "the step became the fallback's";
  EXPECT_EQ(sup.episode_step(), 0);
  // From there the normal cycle: settle and start a new episode.
  d = feed(sup, State::Zero(), 3);
  EXPECT_EQ(d.event, SupervisorEvent::EpisodeStarted);
  EXPECT_EQ(sup.counters().episodes, 2);
}

TEST(SafetySupervisor, EpisodeEndsAfterEpisodeStepsWithoutPenalty) {
  SafetySupervisor<double> sup(short_settings());
  ASSERT_EQ(feed(sup, State::Zero(), 3).event, SupervisorEvent::EpisodeStarted);
  for (int k = 1; k < 5; ++k) {
    const auto d = sup.update(State(0.5, 0.0, 0, 0));
    ASSERT_EQ(d.mode, SupervisorMode::Training) << k;
    EXPECT_EQ(sup.episode_step(), k);
  }
  auto d = sup.update(State(0.5, 0.0, 0, 0));  // the 5th transition
  EXPECT_EQ(d.event, SupervisorEvent::EpisodeComplete);
  EXPECT_EQ(d.mode, SupervisorMode::Recovering);  // outside the reset range
  EXPECT_EQ(sup.counters().soft_violations, 0);
  // Ending inside the reset range goes straight to settling.
  ASSERT_EQ(feed(sup, State::Zero(), 3).event, SupervisorEvent::EpisodeStarted);
  d = feed(sup, State::Zero(), 5);
  EXPECT_EQ(d.event, SupervisorEvent::EpisodeComplete);
  EXPECT_EQ(d.mode, SupervisorMode::Settling);
}

TEST(SafetySupervisor, HardViolationFaultsFromEveryModeAndStays) {
  for (int start_mode = 0; start_mode < 3; ++start_mode) {
    SafetySupervisor<double> sup(short_settings());
    if (start_mode >= 1) feed(sup, State::Zero(), 1);  // settling
    if (start_mode >= 2) feed(sup, State::Zero(), 2);  // training
    ASSERT_EQ(static_cast<int>(sup.mode()), start_mode == 0 ? 0 : start_mode == 1 ? 1 : 2);
    auto d = sup.update(State(0.0, 0.5, 0, 0));
    EXPECT_EQ(d.event, SupervisorEvent::HardViolation);
    EXPECT_EQ(d.mode, SupervisorMode::Fault);
    EXPECT_TRUE(d.fault());
    d = feed(sup, State::Zero(), 10);  // absorbing, even back in the reset range
    EXPECT_EQ(d.mode, SupervisorMode::Fault);
    EXPECT_EQ(d.event, SupervisorEvent::None);
    EXPECT_EQ(sup.counters().hard_violations, 1);
  }
}

TEST(SafetySupervisor, NonFiniteObservationFaults) {
  SafetySupervisor<double> sup(short_settings());
  feed(sup, State::Zero(), 3);
  ASSERT_EQ(sup.mode(), SupervisorMode::Training);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto d = sup.update(State(0.0, 0.0, 0.0, nan));
  EXPECT_EQ(d.event, SupervisorEvent::NonFinite);
  EXPECT_EQ(d.mode, SupervisorMode::Fault);
  EXPECT_EQ(sup.counters().non_finite, 1);
  EXPECT_EQ(feed(sup, State::Zero(), 5).mode, SupervisorMode::Fault);
  sup.reset();  // an operator clears the fault
  EXPECT_EQ(sup.mode(), SupervisorMode::Recovering);
}

TEST(SafetySupervisor, InvalidSettingsAreRejected) {
  SupervisorSettings<double> s;
  s.episode_steps = 0;
  EXPECT_THROW(SafetySupervisor<double>{s}, std::invalid_argument);
  s = {};
  s.settle_velocity = 0;
  EXPECT_THROW(SafetySupervisor<double>{s}, std::invalid_argument);
}

// docs/reliability.md: a run-time sized observation of the wrong size is a Fault (the caller
// commands 0 V and stops), read nowhere out of bounds, from every mode, and stays a Fault.
TEST(HostileSafetySupervisor, WrongSizedDynamicObservationFaultsWithoutReadingIt) {
  for (const int size : {0, 2, 3, 5, 40}) {
    SafetySupervisor<double> sup(short_settings());
    feed(sup, State::Zero(), 3);
    ASSERT_EQ(sup.mode(), SupervisorMode::Training);
    const Eigen::VectorXd x = Eigen::VectorXd::Zero(size);
    const SupervisorDecision d = sup.update(x);
    EXPECT_EQ(d.zone, ConstraintZone::WrongSize) << size;
    EXPECT_EQ(d.event, SupervisorEvent::WrongSize) << size;
    EXPECT_TRUE(d.fault()) << size;
    EXPECT_FALSE(d.training()) << size;
    EXPECT_EQ(sup.counters().non_finite, 1) << size;
    EXPECT_EQ(feed(sup, State::Zero(), 3).mode, SupervisorMode::Fault) << size;
  }
  // The right run-time size is served as the fixed one.
  SafetySupervisor<double> sup(short_settings());
  const Eigen::VectorXd ok = Eigen::VectorXd::Zero(4);
  EXPECT_EQ(sup.update(ok).zone, ConstraintZone::Reset);
  EXPECT_EQ(classify(Eigen::VectorXd::Zero(3), RlmpcConstraints<double>{}), ConstraintZone::WrongSize);
  EXPECT_TRUE(rlmpc_reward(Eigen::VectorXd::Zero(2), Input(0.0), 0.0).terminal);
}

// hard_theta = Inf and penalty = Inf (and every other non-finite limit) are refused at
// construction with a message naming the rule.
TEST(HostileSafetySupervisor, NonFiniteConstraintsAndSettingsAreRefused) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto expect_refused = [](const SupervisorSettings<double>& s, const char* what) {
    try {
      SafetySupervisor<double> sup(s);
      ADD_FAILURE() << what << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("RlmpcConstraints"), std::string::npos) << e.what();
    }
  };
  SupervisorSettings<double> s;
  s.constraints.hard_theta = inf;
  expect_refused(s, "hard_theta = inf");
  s = {};
  s.constraints.penalty = inf;
  expect_refused(s, "penalty = inf");
  s = {};
  s.constraints.hard_alpha = inf;
  expect_refused(s, "hard_alpha = inf");
  s = {};
  s.constraints.soft_lookahead = inf;
  expect_refused(s, "soft_lookahead = inf");
  s = {};
  s.constraints.reset_theta = nan;
  expect_refused(s, "reset_theta = nan");
  s = {};
  s.settle_velocity = nan;
  EXPECT_THROW(SafetySupervisor<double>{s}, std::invalid_argument);
  s = {};
  s.settle_steps = -3;
  EXPECT_THROW(SafetySupervisor<double>{s}, std::invalid_argument);
  s = {};
  s.settle_velocity = inf;  // documented: disables the velocity check
  EXPECT_NO_THROW(SafetySupervisor<double>{s});
}

}  // namespace
}  // namespace rlmpc
