// Supervised training: fits sin(x) on [-pi, pi] to a stated MSE, early stopping and callback
// control, input normalisation from data, and argument checks.
// GCC 12 with -march=native reports a false -Warray-bounds inside avx512fintrin.h for the
// 1-input network (same family as GCC bug 105593, see cmake/rlmpc_project_options.cmake).
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "rlmpc/nn/supervised_training.hpp"

namespace rlmpc {
namespace {

using SineNet = Mlp<double, Dense<1, 32, Tanh>, Dense<32, 1, Identity>>;
using MatrixXd = Eigen::MatrixXd;

void sine_data(int n, MatrixXd& x, MatrixXd& y) {
  x.resize(1, n);
  y.resize(1, n);
  for (int i = 0; i < n; ++i) {
    x(0, i) = -std::numbers::pi + 2 * std::numbers::pi * (i + 0.5) / n;
    y(0, i) = std::sin(x(0, i));
  }
}

TEST(SupervisedTraining, FitsSineToTheStatedError) {
  MatrixXd x;
  MatrixXd y;
  sine_data(400, x, y);
  SineNet net;
  net.initialize(3, Initialization::PerActivation);
  fit_input_normalization(net, x);
  SupervisedTrainingSettings<double> s;
  s.max_epochs = 250;
  s.adam.learning_rate = 1e-2;
  s.patience = 0;
  std::vector<EpochReport> reports;
  const TrainingResult r = train_supervised<16>(net, x, y, s, [&](const EpochReport& e) { reports.push_back(e); });
  ASSERT_EQ(static_cast<int>(reports.size()), r.epochs);
  EXPECT_EQ(r.stop, TrainingStop::MaxEpochs);
  EXPECT_EQ(r.train_samples + r.validation_samples, 400);
  EXPECT_EQ(r.validation_samples, 40);
  // Stated target: MSE below 1e-4 (RMS error 1% of the amplitude) on a dense independent grid.
  double mse = 0;
  for (int i = 0; i < 1000; ++i) {
    const double xi = -std::numbers::pi + 2 * std::numbers::pi * i / 999.0;
    mse += std::pow(net.forward(SineNet::Input::Constant(xi))(0) - std::sin(xi), 2) / 1000.0;
  }
  EXPECT_LT(mse, 1e-4);
  EXPECT_LT(r.best_validation_mse, 1e-4);
  EXPECT_LT(reports.back().train_mse, reports.front().train_mse / 100);
}

TEST(SupervisedTraining, EarlyStoppingAndRestoreBest) {
  MatrixXd x;
  MatrixXd y;
  sine_data(64, x, y);
  SineNet net;
  net.initialize(1);
  SupervisedTrainingSettings<double> s;
  s.adam.learning_rate = 0;  // nothing improves after the first epoch
  s.patience = 5;
  const Eigen::VectorXd before = net.parameters();
  const TrainingResult r = train_supervised<8>(net, x, y, s);
  EXPECT_EQ(r.stop, TrainingStop::EarlyStopping);
  EXPECT_EQ(r.epochs, 6);
  EXPECT_EQ(r.best_epoch, 1);
  EXPECT_EQ(net.parameters(), before);
}

TEST(SupervisedTraining, CallbackCanStop) {
  MatrixXd x;
  MatrixXd y;
  sine_data(50, x, y);  // 45 training samples: the last batch of 16 is padded
  SineNet net;
  net.initialize(1);
  SupervisedTrainingSettings<double> s;
  const TrainingResult r = train_supervised<16>(net, x, y, s, [](const EpochReport& e) { return e.epoch < 3; });
  EXPECT_EQ(r.stop, TrainingStop::CallbackRequested);
  EXPECT_EQ(r.epochs, 3);
}

TEST(SupervisedTraining, InputNormalizationFromData) {
  Mlp<float, Dense<2, 3, ReLU>, Dense<3, 1, Identity>> net;
  Eigen::MatrixXf x(2, 4);
  x << 1, 2, 3, 4, 5, 5, 5, 5;
  fit_input_normalization(net, x);
  EXPECT_FLOAT_EQ(net.input_offset()(0), 2.5f);
  EXPECT_FLOAT_EQ(net.input_scale()(0), 1.0f / std::sqrt(1.25f));
  EXPECT_FLOAT_EQ(net.input_offset()(1), 5.0f);
  EXPECT_FLOAT_EQ(net.input_scale()(1), 1.0f);  // constant feature
}

TEST(SupervisedTraining, RejectsInconsistentData) {
  SineNet net;
  MatrixXd x(2, 10);
  MatrixXd y(1, 10);
  EXPECT_THROW(train_supervised<4>(net, x, y), std::invalid_argument);
  MatrixXd x1(1, 10);
  MatrixXd y1(1, 9);
  EXPECT_THROW(train_supervised<4>(net, x1, y1), std::invalid_argument);
}

}  // namespace
}  // namespace rlmpc
