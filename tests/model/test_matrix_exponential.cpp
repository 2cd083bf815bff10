// matrix_exponential against closed forms (diagonal, Jordan block, rotation generator), the
// identity e^M e^-M = I, and the scaling-and-squaring path for large norms.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "rlmpc/model/matrix_exponential.hpp"

namespace rlmpc {
namespace {

double relative_error(const Eigen::MatrixXd& got, const Eigen::MatrixXd& want) {
  return (got - want).cwiseAbs().maxCoeff() / want.cwiseAbs().maxCoeff();
}

TEST(MatrixExponential, DiagonalMatrixExponentiatesItsEntries) {
  // Norms from 0.3 (no squaring) to 20 (six squarings).
  for (double scale : {0.3, 1.0, 5.0, 20.0}) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    m.diagonal() << scale, -0.5 * scale, 0.1 * scale;
    const Eigen::Matrix3d e = matrix_exponential(m);
    Eigen::Matrix3d want = Eigen::Matrix3d::Zero();
    want.diagonal() << std::exp(scale), std::exp(-0.5 * scale), std::exp(0.1 * scale);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(e(i, i), want(i, i), 1e-13 * want(i, i)) << "scale " << scale;
    }
    EXPECT_EQ((e - e.diagonal().asDiagonal().toDenseMatrix()).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(MatrixExponential, JordanBlockMatchesClosedForm) {
  // J = l I + N with N nilpotent (N^3 = 0): e^J = e^l (I + N + N^2 / 2).
  const double l = -1.3;
  const double c = 2.5;
  Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
  n(0, 1) = c;
  n(1, 2) = c;
  const Eigen::Matrix3d j = l * Eigen::Matrix3d::Identity() + n;
  const Eigen::Matrix3d want = std::exp(l) * (Eigen::Matrix3d::Identity() + n + 0.5 * n * n);
  EXPECT_LT(relative_error(matrix_exponential(j), want), 1e-14);
}

TEST(MatrixExponential, SkewGeneratorGivesRotation) {
  for (double angle : {0.1, 1.0, 3.0, 12.0}) {
    Eigen::Matrix2d m;
    m << 0, angle, -angle, 0;
    Eigen::Matrix2d want;
    want << std::cos(angle), std::sin(angle), -std::sin(angle), std::cos(angle);
    EXPECT_LT((matrix_exponential(m) - want).cwiseAbs().maxCoeff(), 1e-13) << "angle " << angle;
  }
}

TEST(MatrixExponential, ExponentialOfMinusMIsTheInverse) {
  std::srand(7);
  for (double scale : {0.2, 1.0, 3.0}) {
    const Eigen::Matrix<double, 5, 5> m = scale * Eigen::Matrix<double, 5, 5>::Random();
    const Eigen::Matrix<double, 5, 5> product = matrix_exponential(m) * matrix_exponential(Eigen::Matrix<double, 5, 5>(-m));
    EXPECT_LT((product - Eigen::Matrix<double, 5, 5>::Identity()).cwiseAbs().maxCoeff(), 1e-12) << "scale " << scale;
  }
}

TEST(MatrixExponential, DynamicSizeAgreesWithFixedSize) {
  std::srand(11);
  const Eigen::Matrix4d m = Eigen::Matrix4d::Random();
  const Eigen::MatrixXd dynamic = matrix_exponential(Eigen::MatrixXd(m));
  EXPECT_EQ((dynamic - matrix_exponential(m)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(MatrixExponential, RejectsNonFiniteAndNonSquareMatrices) {
  Eigen::Matrix2d m = Eigen::Matrix2d::Identity();
  m(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)matrix_exponential(m), std::invalid_argument);
  m(0, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)matrix_exponential(m), std::invalid_argument);
  EXPECT_THROW((void)matrix_exponential(Eigen::MatrixXd(Eigen::MatrixXd::Ones(2, 3))), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
