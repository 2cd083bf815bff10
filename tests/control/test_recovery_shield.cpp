// The recovery shield (control/recovery_shield.hpp): its prediction against the nominal linear
// model written out here, fast motions towards the soft edge rejected while the same position at
// rest is accepted, the actuation delay replayed, and the property it exists for: from every
// sampled state it accepts, the fallback really keeps the nonlinear plant inside the hard range.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "control/rlmpc_fixture.hpp"
#include "rlmpc/control/recovery_shield.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/rl/random.hpp"

namespace rlmpc {
namespace {

using Fallback = DdpgActor<double, 10, 1, 32>;
using Shield = RecoveryShield<Fallback>;
using State = Eigen::Vector4d;

RecoveryShieldSettings<double> nominal_shield(int delay = 0) {
  RecoveryShieldSettings<double> s;
  s.enabled = true;
  s.actuation_delay = delay;
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), 0.01);
  s.a = model.A;
  s.b = model.B;
  return s;
}

constexpr double kRate = 0.5;  // [rad/s] recovery reference speed (the example's)
constexpr double kTs = 0.01;

// The prediction of the header comment, written out: u first, then the fallback on
// [x; C_rec] with the arm reference starting at the first predicted angle and moving to 0 at
// `rate` (the C points 10 samples apart).
bool predicted_inside(const RecoveryShieldSettings<double>& s, const Fallback& fallback, State x, double u,
                      double previous, double rate = kRate) {
  Eigen::Matrix<double, 10, 1> obs;
  double next_command = u;
  double reference = 0;
  auto toward_zero = [](double r, double by) { return r > by ? r - by : (r < -by ? r + by : 0.0); };
  for (int i = 0; i < s.horizon; ++i) {
    const double applied = s.actuation_delay == 1 ? previous : next_command;
    previous = next_command;
    x = s.a * x + s.b * applied;
    if (std::abs(x(0)) >= s.theta_limit || std::abs(x(1)) >= s.alpha_limit) return false;
    reference = i == 0 ? x(0) : (std::isinf(rate) ? 0.0 : toward_zero(reference, rate * kTs));
    obs.head<4>() = x;
    for (int j = 0; j < 6; ++j) obs(4 + j) = std::isinf(rate) ? 0.0 : toward_zero(reference, rate * j * 10 * kTs);
    next_command = fallback.forward(obs)(0);
  }
  return true;
}

TEST(RecoveryShield, RecoveryReferenceMovesToZeroAtTheRate) {
  EXPECT_DOUBLE_EQ(recovery_reference(1.3, 0.5, 1.0), 0.8);
  EXPECT_DOUBLE_EQ(recovery_reference(-1.3, 0.5, 1.0), -0.8);
  EXPECT_DOUBLE_EQ(recovery_reference(0.3, 0.5, 1.0), 0.0);  // never overshoots 0
  EXPECT_DOUBLE_EQ(recovery_reference(1.3, std::numeric_limits<double>::infinity(), 0.0), 0.0);  // the paper
}

TEST(RecoveryShield, RejectsAFastMotionTowardsTheSoftEdgeButNotTheSameStateAtRest) {
  const Fallback fallback = test::lqr_network<double, 32>(12.0);
  const Shield shield(nominal_shield(), kRate, kTs);
  EXPECT_TRUE(shield.recoverable(fallback, State::Zero(), 0.0));
  EXPECT_TRUE(shield.recoverable(fallback, State(0.0, 0.3, 0.0, 0.0), 0.0));
  // The pendulum at 0.3 rad falling at 6 rad/s: inside the soft range (and the paper's
  // supervisor would keep training), but the fallback cannot catch it before 0.45 rad.
  EXPECT_FALSE(shield.recoverable(fallback, State(0.0, 0.3, 0.0, 6.0), 0.0));
  // The arm at 1.2 rad moving outwards at 9 rad/s (the faults of docs/rlmpc.md).
  EXPECT_FALSE(shield.recoverable(fallback, State(1.2, 0.0, 9.0, 0.0), 0.0));
  EXPECT_TRUE(shield.recoverable(fallback, State(1.2, 0.0, 0.0, 0.0), 0.0));
}

TEST(RecoveryShield, MatchesThePredictionWrittenOutIncludingTheDelay) {
  const Fallback fallback = test::lqr_network<double, 32>(12.0);
  RandomEngine rng(11);
  int accepted = 0, rejected = 0;
  for (int delay = 0; delay <= 1; ++delay) {
    const auto settings = nominal_shield(delay);
    for (double rate : {kRate, std::numeric_limits<double>::infinity()}) {
      const Shield shield(settings, rate, kTs);
      for (int k = 0; k < 200; ++k) {
        const State x(2.4 * rng.uniform() - 1.2, 0.6 * rng.uniform() - 0.3, 12 * rng.uniform() - 6, 12 * rng.uniform() - 6);
        const double u = 30 * rng.uniform() - 15;
        const double previous = 30 * rng.uniform() - 15;
        const bool expected = predicted_inside(settings, fallback, x, u, previous, rate);
        EXPECT_EQ(shield.recoverable(fallback, x, u, previous), expected) << x.transpose() << " u " << u;
        (expected ? accepted : rejected) += 1;
      }
    }
  }
  EXPECT_GT(accepted, 50);  // both verdicts are exercised
  EXPECT_GT(rejected, 50);
}

TEST(RecoveryShield, AcceptedStatesAreRecoveredOnTheNonlinearPlant) {
  // The guarantee the trainer relies on, on the nominal plant with the nonlinear prediction
  // model: after an accepted u, the fallback keeps |alpha| < 0.5 and |theta| < 2. (The linear
  // model fails this: it accepts x = [-1.06 -0.28 1.11 -2.08], u = 0.81 V, from which the
  // plant reaches |alpha| = 0.518.)
  const Fallback fallback = test::lqr_network<double, 32>(12.0);
  auto settings = nominal_shield();
  settings.nonlinear = true;
  const Shield shield(settings, kRate, kTs);
  RandomEngine rng(5);
  int accepted = 0;
  for (int k = 0; k < 300; ++k) {
    const State x(2.4 * rng.uniform() - 1.2, 0.7 * rng.uniform() - 0.35, 10 * rng.uniform() - 5, 10 * rng.uniform() - 5);
    const double u = 30 * rng.uniform() - 15;
    if (!shield.recoverable(fallback, x, u)) continue;
    ++accepted;
    SimulatedQube<double> plant;
    plant.reset(x);
    plant.step(u);
    Eigen::Matrix<double, 10, 1> obs;
    Shield::Points points;
    double reference = plant.true_state()(0);  // the fallback takes over here (as in the trainer)
    for (int i = 0; i < 200; ++i) {
      const State truth = plant.true_state();
      ASSERT_LT(std::abs(truth(1)), 0.5) << "accepted " << x.transpose() << " u " << u << " step " << i;
      ASSERT_LT(std::abs(truth(0)), 2.0) << "accepted " << x.transpose() << " u " << u << " step " << i;
      Shield::recovery_points(reference, kRate, kTs, points);
      obs.head<4>() = truth;
      obs.tail<6>() = points;
      plant.step(fallback.forward(obs)(0));
      reference = recovery_reference(reference, kRate, kTs);
    }
  }
  EXPECT_GT(accepted, 30);
}

TEST(RecoveryShield, DisabledAcceptsEverythingNonFiniteIsRejected) {
  const Fallback fallback = test::lqr_network<double, 32>(12.0);
  const Shield off{};
  EXPECT_TRUE(off.recoverable(fallback, State(0.0, 0.3, 0.0, 60.0), 15.0));
  const Shield on(nominal_shield(), kRate, kTs);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(on.recoverable(fallback, State(0.0, nan, 0.0, 0.0), 0.0));
  EXPECT_FALSE(on.recoverable(fallback, State::Zero(), nan));
}

TEST(RecoveryShield, InvalidSettingsAreRejected) {
  auto s = nominal_shield();
  EXPECT_NO_THROW(validate(s, 0.5, 2.0));
  s.horizon = 0;
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
  s = nominal_shield();
  s.alpha_limit = 0.6;  // beyond the hard range
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
  s = nominal_shield();
  s.actuation_delay = 2;
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
  s = nominal_shield();
  s.b.setZero();
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
  s.nonlinear = true;  // the nonlinear model does not use (a, b)
  EXPECT_NO_THROW(validate(s, 0.5, 2.0));
  s.sample_time = 0;
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
  s.enabled = false;  // a disabled shield is never checked
  EXPECT_NO_THROW(validate(s, 0.5, 2.0));
}

// docs/reliability.md: a state outside the fallback's validity range is not recoverable (the
// RL action is rejected, the fallback refuses it in turn), and bad shield settings are refused.
TEST(HostileRecoveryShield, StateOutsideTheValidityRangeIsNotRecoverable) {
  const Fallback fallback = test::lqr_network<double, 32>(12.0);
  const Shield on(nominal_shield(), kRate, kTs);
  EXPECT_FALSE(on.recoverable(fallback, State(1e3, 0.0, 0.0, 0.0), 0.0));
  EXPECT_FALSE(on.recoverable(fallback, State(0.0, 0.0, 1e300, 0.0), 0.0));
  // The range decides, not the prediction: a calm state inside the prediction's limits is
  // recoverable with the default range and refused with a range of 0.05 normalised units.
  const State calm(0.1, 0.0, 0.0, 0.0);
  ASSERT_TRUE(on.recoverable(fallback, calm, 0.0));
  auto narrow = nominal_shield();
  narrow.input_range = 0.05;
  const Shield tight(narrow, kRate, kTs);
  EXPECT_FALSE(tight.recoverable(fallback, calm, 0.0));
}

TEST(HostileRecoveryShield, NonFiniteOrBadSettingsAreRefused) {
  const double inf = std::numeric_limits<double>::infinity();
  auto s = nominal_shield();
  s.input_range = inf;
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
  s = nominal_shield();
  s.input_range = 0.0;
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
  s = nominal_shield();
  s.nonlinear = true;
  s.sample_time = inf;
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
  s = nominal_shield();
  s.a(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
  s = nominal_shield();
  s.theta_limit = inf;  // beyond any hard limit
  EXPECT_THROW(validate(s, 0.5, 2.0), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
