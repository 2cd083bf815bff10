// Supervised training: fits sin(x) on [-pi, pi] to a stated MSE, early stopping and callback
// control, input normalisation from data, and argument checks. Hostile*: NaN/Inf data and
// settings are refused, a diverging fit stops with NonFinite and leaves finite weights.
// GCC 12 with -march=native reports a false -Warray-bounds inside avx512fintrin.h for the
// 1-input network (same family as GCC bug 105593, see cmake/rlmpc_project_options.cmake).
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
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


std::string supervised_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(HostileSupervisedTraining, NonFiniteDataIsRefusedNamingTheColumn) {
  MatrixXd x;
  MatrixXd y;
  sine_data(40, x, y);
  SineNet net;
  net.initialize(1);
  MatrixXd bad_x = x;
  bad_x(0, 7) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(supervised_error([&] { train_supervised<8>(net, bad_x, y); }).find("inputs column 7 row 0 is NaN"),
            std::string::npos);
  EXPECT_NE(supervised_error([&] { fit_input_normalization(net, bad_x); }).find("column 7 row 0 is NaN"),
            std::string::npos);
  MatrixXd bad_y = y;
  bad_y(0, 3) = std::numeric_limits<double>::infinity();
  EXPECT_NE(supervised_error([&] { train_supervised<8>(net, x, bad_y); }).find("targets column 3 row 0 is +Inf"),
            std::string::npos);
  SineNet nan_net = net;
  nan_net.bias<0>()(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(supervised_error([&] { train_supervised<8>(nan_net, x, y); }).find("layer 0 bias 2 is NaN"),
            std::string::npos);
}

TEST(HostileSupervisedTraining, NonFiniteSettingsAreRefused) {
  MatrixXd x;
  MatrixXd y;
  sine_data(40, x, y);
  SineNet net;
  net.initialize(1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto refused = [&](auto change) {
    SupervisedTrainingSettings<double> s;
    change(s);
    EXPECT_THROW(train_supervised<8>(net, x, y, s), std::invalid_argument);
  };
  refused([&](auto& s) { s.validation_fraction = nan; });
  refused([&](auto& s) { s.min_relative_improvement = nan; });
  refused([&](auto& s) { s.adam.learning_rate = inf; });
  refused([&](auto& s) { s.adam.beta2 = nan; });
  refused([&](auto& s) { s.adam.epsilon = 0; });
  refused([&](auto& s) { s.max_gradient_norm = nan; });
}

// Finite data whose squared error overflows: stopped in the first batch, nothing stepped.
TEST(HostileSupervisedTraining, OverflowingLossStopsWithNonFiniteAndKeepsTheInitialNetwork) {
  MatrixXd x;
  MatrixXd y;
  sine_data(40, x, y);
  y *= 1e300;
  SineNet net;
  net.initialize(2);
  const SineNet initial = net;
  SupervisedTrainingSettings<double> s;
  s.max_epochs = 50;
  const TrainingResult r = train_supervised<8>(net, x, y, s);
  EXPECT_EQ(r.stop, TrainingStop::NonFinite);
  EXPECT_EQ(r.epochs, 1);
  EXPECT_TRUE(net == initial);
  EXPECT_STREQ(to_string(r.stop), "stopped: NaN/Inf loss or gradient (diverged)");
}

// A step size that overflows the parameters: stopped, the weights are the best finite ones.
TEST(HostileSupervisedTraining, DivergingStepsStopWithNonFiniteAndFiniteWeights) {
  MatrixXd x;
  MatrixXd y;
  sine_data(40, x, y);
  SineNet net;
  net.initialize(2);
  SupervisedTrainingSettings<double> s;
  s.max_epochs = 1000;
  s.patience = 0;
  s.restore_best = false;  // restored anyway after a divergence
  s.adam.learning_rate = 1e308;
  int epochs_seen = 0;
  const TrainingResult r = train_supervised<8>(net, x, y, s, [&](const EpochReport&) { ++epochs_seen; });
  EXPECT_EQ(r.stop, TrainingStop::NonFinite);
  EXPECT_LT(r.epochs, 1000);
  EXPECT_TRUE(parameter_problem(net).empty()) << parameter_problem(net);
  EXPECT_EQ(epochs_seen, r.epochs - 1) << "the diverged epoch is not reported as an epoch";
}

}  // namespace
}  // namespace rlmpc
