// Hostile inputs to the model module (docs/reliability.md): sample times that overflow the
// discretization or are not usable, and the stabilisability check the MPC relies on.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <string>

#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/stabilizability.hpp"
#include "rlmpc/model/zoh_discretization.hpp"

namespace rlmpc {
namespace {

// Ts = 60 s: the pendulum's unstable pole (13.6 rad/s) gives e^{816}, beyond double's range.
TEST(HostileZoh, SixtySecondSampleTimeOverflowsWithAClearError) {
  const auto model = QubeServo2<double>{}.linearized();
  try {
    (void)discretize_zoh(model, 60.0);
    FAIL() << "Ts = 60 s returned matrices";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("overflow"), std::string::npos) << e.what();
  }
  // The paper's Ts still works, and so does 1 s (e^{13.6}, large but finite).
  EXPECT_TRUE(discretize_zoh(model, 0.01).A.allFinite());
  EXPECT_TRUE(discretize_zoh(model, 1.0).A.allFinite());
}

TEST(HostileZoh, FloatOverflowOfTheCastIsRefused) {
  // Finite in double (e^{100}), not in float (max 3.4e38 = e^{88.7}).
  ContinuousLtiModel<1, 1, float> model;
  model.A(0, 0) = 1.0f;
  model.B(0, 0) = 1.0f;
  EXPECT_THROW((void)discretize_zoh(model, 100.0f), std::invalid_argument);
  EXPECT_TRUE(discretize_zoh(model, 10.0f).A.allFinite());
}

TEST(HostileZoh, NonPositiveAndNonFiniteSampleTimesAreRefused) {
  const auto model = QubeServo2<double>{}.linearized();
  for (const double ts : {0.0, -1.0, -0.0, std::numeric_limits<double>::infinity(),
                          -std::numeric_limits<double>::infinity(),
                          std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_THROW((void)discretize_zoh(model, ts), std::invalid_argument) << ts;
  }
}

// x1 is unstable (1.2) and the input only reaches x2: not stabilisable, and the offending
// eigenvalue is reported.
TEST(HostileStabilizability, UncontrollableUnstableModeIsFound) {
  DiscreteLtiModel<2, 1> m;
  m.A << 1.2, 0.0, 0.3, 0.5;  // x2 depends on x1, but nothing drives x1
  m.B << 0.0, 1.0;
  const auto mode = uncontrollable_unstable_mode(m);
  ASSERT_TRUE(mode.has_value());
  EXPECT_NEAR(mode->real(), 1.2, 1e-12);
  EXPECT_NEAR(mode->imag(), 0.0, 1e-12);
  EXPECT_FALSE(is_stabilizable(m));
  // The same mode made stable: stabilisable (the uncontrollable part decays on its own).
  m.A(0, 0) = 0.8;
  EXPECT_TRUE(is_stabilizable(m));
  // Driving x1 as well makes the unstable system controllable.
  m.A(0, 0) = 1.2;
  m.B << 1.0, 0.0;
  EXPECT_TRUE(is_stabilizable(m));
}

TEST(HostileStabilizability, UncontrollableOscillationOnTheUnitCircle) {
  // A rotation (|lambda| = 1, complex pair) that the input cannot reach, plus a driven state.
  DiscreteLtiModel<3, 1> m;
  const double c = std::cos(0.3);
  const double s = std::sin(0.3);
  m.A << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 0.5;
  m.B << 0.0, 0.0, 1.0;
  const auto mode = uncontrollable_unstable_mode(m);
  ASSERT_TRUE(mode.has_value());
  EXPECT_NEAR(std::abs(*mode), 1.0, 1e-12);
  m.B << 1.0, 0.0, 1.0;  // now the rotation is driven
  EXPECT_TRUE(is_stabilizable(m));
}

TEST(HostileStabilizability, NonFiniteModelIsNotStabilisable) {
  DiscreteLtiModel<2, 1> m;
  m.A(0, 1) = std::numeric_limits<double>::quiet_NaN();
  m.B << 0.0, 1.0;
  EXPECT_FALSE(is_stabilizable(m));
}

}  // namespace
}  // namespace rlmpc
