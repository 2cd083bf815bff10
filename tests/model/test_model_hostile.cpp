// Hostile inputs to the model module (docs/reliability.md): sample times that overflow the
// discretization or are not usable, and the stabilisability check the MPC relies on.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdlib>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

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

// x1 is unstable (1.2) and the input only reaches x2: not stabilisable, and the part that the
// input cannot move is reported (dimension 1, its eigenvalue 1.2).
TEST(HostileStabilizability, UncontrollableUnstableModeIsFound) {
  DiscreteLtiModel<2, 1> m;
  m.A << 1.2, 0.0, 0.3, 0.5;  // x2 depends on x1, but nothing drives x1
  m.B << 0.0, 1.0;
  const auto part = uncontrollable_unstable_part(m);
  ASSERT_TRUE(part.has_value());
  EXPECT_EQ(part->dimension, 1);
  EXPECT_NEAR(part->spectral_radius, 1.2, 1e-12);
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
  const auto part = uncontrollable_unstable_part(m);
  ASSERT_TRUE(part.has_value());
  EXPECT_EQ(part->dimension, 2);
  EXPECT_NEAR(part->spectral_radius, 1.0, 1e-12);
  m.B << 1.0, 0.0, 1.0;  // now the rotation is driven
  EXPECT_TRUE(is_stabilizable(m));
}

// A defective (Jordan) block the input cannot reach: ||J^k|| grows like k rho^k, the case where
// a norm bound is furthest from the spectral radius. rho = 0.999 decays (stabilisable), 1 does not.
TEST(HostileStabilizability, UncontrollableJordanBlockAtTheMargin) {
  DiscreteLtiModel<3, 1> m;
  m.A << 0.999, 1.0, 0.0, 0.0, 0.999, 0.0, 0.0, 0.0, 0.5;
  m.B << 0.0, 0.0, 1.0;
  EXPECT_TRUE(is_stabilizable(m));
  m.A(0, 0) = m.A(1, 1) = 1.0;
  const auto part = uncontrollable_unstable_part(m);
  ASSERT_TRUE(part.has_value());
  EXPECT_EQ(part->dimension, 2);
  EXPECT_NEAR(part->spectral_radius, 1.0, 1e-12);
}

// The Popov-Belevitch-Hautus test, computed independently with eigenvalues: (A, B) is
// stabilisable iff rank [A - lambda I, B] = NX for every eigenvalue with |lambda| >= 1.
template <int NX, int NU>
bool pbh_stabilizable(const DiscreteLtiModel<NX, NU>& m) {
  const Eigen::EigenSolver<Eigen::MatrixXd> eigen(Eigen::MatrixXd(m.A), false);
  for (int i = 0; i < NX; ++i) {
    const std::complex<double> lambda = eigen.eigenvalues()(i);
    if (std::abs(lambda) < 1.0 - 1e-6) continue;
    Eigen::MatrixXcd pbh(NX, NX + NU);
    pbh.leftCols(NX) = m.A.template cast<std::complex<double>>();
    pbh.leftCols(NX).diagonal().array() -= lambda;
    pbh.rightCols(NU) = m.B.template cast<std::complex<double>>();
    Eigen::ColPivHouseholderQR<Eigen::MatrixXcd> qr(pbh);
    qr.setThreshold(1e-9);
    if (qr.rank() < NX) return false;
  }
  return true;
}

// Random models built with a known uncontrollable part, in random coordinates (T A T^-1, T B
// with a random T), against the PBH test: the basis the test builds must not depend on the
// coordinates, and its verdict must be the eigenvalue test's. Moduli are kept 1e-3 or more away
// from 1 so that both tests are well inside their tolerances.
TEST(HostileStabilizability, AgreesWithThePbhTestInRandomCoordinates) {
  constexpr int kNx = 5;
  std::srand(7);
  int unstabilisable = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int uncontrollable = trial % 4;  // dimension of the part the input cannot reach
    // Rows of the uncontrollable part: nothing from the rest of the state, nothing from u.
    // (Coefficient by coefficient: g++ 12 with AVX-512 reports false -Warray-bounds on
    // runtime-sized blocks of small fixed-size matrices.)
    Eigen::Matrix<double, kNx, kNx> a = Eigen::Matrix<double, kNx, kNx>::Random();
    Eigen::Matrix<double, kNx, 1> b = Eigen::Matrix<double, kNx, 1>::Random();
    for (int i = kNx - uncontrollable; i < kNx; ++i) {
      b(i) = 0.0;
      for (int j = 0; j < kNx - uncontrollable; ++j) a(i, j) = 0.0;
    }
    // Scale the uncontrollable block to a spectral radius in [0.5, 1.5], off the margin.
    if (uncontrollable > 0) {
      auto block = a.bottomRightCorner(uncontrollable, uncontrollable);
      const double rho =
          Eigen::EigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(block)).eigenvalues().cwiseAbs().maxCoeff();
      double target = 0.5 + (trial % 11) / 10.0;
      if (std::abs(target - 1.0) < 1e-3) target = 1.05;
      block *= target / rho;
    }
    const Eigen::Matrix<double, kNx, kNx> t =
        Eigen::Matrix<double, kNx, kNx>::Random() + 3.0 * Eigen::Matrix<double, kNx, kNx>::Identity();
    DiscreteLtiModel<kNx, 1> m;
    m.A = t * a * t.inverse();
    m.B = t * b;
    const bool expected = pbh_stabilizable(m);
    EXPECT_EQ(is_stabilizable(m), expected) << "trial " << trial;
    if (!expected) {
      ++unstabilisable;
      const auto part = uncontrollable_unstable_part(m);
      ASSERT_TRUE(part.has_value());
      EXPECT_EQ(part->dimension, uncontrollable) << "trial " << trial;
      const Eigen::MatrixXd block = a.bottomRightCorner(uncontrollable, uncontrollable);
      const double rho = Eigen::EigenSolver<Eigen::MatrixXd>(block).eigenvalues().cwiseAbs().maxCoeff();
      EXPECT_NEAR(part->spectral_radius, rho, 1e-9 * rho) << "trial " << trial;
    }
  }
  EXPECT_GT(unstabilisable, 40);  // both verdicts occur
}

// A tiny but non-zero input direction still reaches the state: the rank test is relative.
TEST(HostileStabilizability, TinyInputMatrixStillControls) {
  DiscreteLtiModel<2, 1> m;
  m.A << 1.2, 0.0, 0.3, 0.5;
  m.B << 1e-10, 0.0;
  EXPECT_TRUE(is_stabilizable(m));
  m.B.setZero();  // no input at all: the unstable x1 cannot be moved
  const auto part = uncontrollable_unstable_part(m);
  ASSERT_TRUE(part.has_value());
  EXPECT_EQ(part->dimension, 2);
  EXPECT_NEAR(part->spectral_radius, 1.2, 1e-12);
}

// Entries so large that the Frobenius norm of A22 overflows (1e200^2): a nilpotent part is
// still found stable and a huge unstable one still unstable.
TEST(HostileStabilizability, HugeEntriesDoNotOverflowTheRadius) {
  DiscreteLtiModel<3, 1> m;
  m.A << 0.0, 1e200, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5;  // x1, x2: nilpotent, rho = 0
  m.B << 0.0, 0.0, 1.0;
  EXPECT_TRUE(is_stabilizable(m));
  m.A(0, 0) = 1e200;  // now an eigenvalue 1e200 the input cannot move
  const auto part = uncontrollable_unstable_part(m);
  ASSERT_TRUE(part.has_value());
  EXPECT_EQ(part->dimension, 2);
  EXPECT_NEAR(part->spectral_radius / 1e200, 1.0, 1e-9);
}

TEST(HostileStabilizability, NonFiniteModelIsNotStabilisable) {
  DiscreteLtiModel<2, 1> m;
  m.A(0, 1) = std::numeric_limits<double>::quiet_NaN();
  m.B << 0.0, 1.0;
  EXPECT_FALSE(is_stabilizable(m));
}

}  // namespace
}  // namespace rlmpc
