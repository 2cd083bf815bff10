// Supervised minibatch training of an Mlp on a fixed dataset (issue 4, "Supervised training";
// the NNMPC is trained this way to imitate the DRMPC): MSE loss on the scaled outputs, Adam,
// a seeded shuffle and validation split, early stopping on the validation MSE (the best
// parameters are restored), and a per-epoch callback. Also fit_input_normalization, which sets
// the network's input stage from the data. Set-up code: allocates, and throws
// std::invalid_argument for inconsistent data or settings, NaN/Inf in the data included (the
// message names the column and row).
//
// Bounded and NaN-safe (issue 15): at most max_epochs epochs of ceil(N / Batch) steps; a NaN/Inf
// batch loss, gradient or validation MSE stops training at once (TrainingStop::NonFinite) and
// the network is set back to the parameters of the best finite epoch (the initial ones if there
// was none, whatever restore_best says), so no NaN is ever left in the weights.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/nn/optimizer.hpp"
#include "rlmpc/nn/parameter_check.hpp"

namespace rlmpc {

template <typename Scalar>
struct SupervisedTrainingSettings {
  int max_epochs = 200;
  double validation_fraction = 0.1;   // last part of the shuffled data; 0 = monitor train MSE
  int patience = 20;                  // epochs without improvement before stopping; <= 0: never
  double min_relative_improvement = 1e-4;  // improvement = best * (1 - this) must be beaten
  std::uint64_t seed = 1;             // shuffle and split
  AdamSettings<Scalar> adam{};        // lr 1e-3, betas 0.9 / 0.999, eps 1e-8
  Scalar max_gradient_norm = Scalar(0);  // > 0: clip the batch gradient to this global norm
  bool restore_best = true;           // end with the parameters of the best validation epoch
};

struct EpochReport {
  int epoch = 0;                 // 1-based
  double train_mse = 0;          // mean over the epoch's minibatches (before each update)
  double validation_mse = 0;     // after the epoch; equals train_mse if there is no validation set
  double best_validation_mse = 0;
  bool improved = false;
};

// NonFinite: a batch loss, gradient or the validation MSE was NaN/Inf (diverged): stopped there.
enum class TrainingStop { MaxEpochs, EarlyStopping, CallbackRequested, NonFinite };

[[nodiscard]] constexpr const char* to_string(TrainingStop stop) {
  switch (stop) {
    case TrainingStop::MaxEpochs: return "max epochs";
    case TrainingStop::EarlyStopping: return "early stop";
    case TrainingStop::CallbackRequested: return "stopped by the callback";
    case TrainingStop::NonFinite: return "stopped: NaN/Inf loss or gradient (diverged)";
  }
  return "unknown";
}

namespace detail {

// Throws std::invalid_argument("<what> column c row r is NaN") at the first non-finite entry.
template <typename Matrix>
void check_finite_data(const Matrix& m, const char* what) {
  if (m.allFinite()) return;
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      if (!std::isfinite(m(r, c))) {
        RLMPC_THROW(std::invalid_argument,
            message(what, " column ", static_cast<long>(c), " row ", static_cast<long>(r), " is ",
                                            non_finite_name(m(r, c))));
      }
    }
  }
}

}  // namespace detail

struct TrainingResult {
  TrainingStop stop = TrainingStop::MaxEpochs;
  int epochs = 0;
  int best_epoch = 0;
  double best_validation_mse = 0;
  double final_train_mse = 0;
  int train_samples = 0;
  int validation_samples = 0;
};

// Sets input_offset = per-feature mean and input_scale = 1 / standard deviation (1 where a
// feature is constant). inputs: kInputs x N.
template <typename Scalar, typename... Layers>
void fit_input_normalization(Mlp<Scalar, Layers...>& net,
                             const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& inputs) {
  using Net = Mlp<Scalar, Layers...>;
  if (inputs.rows() != Net::kInputs || inputs.cols() < 1) {
    RLMPC_THROW(std::invalid_argument,
        detail::message("fit_input_normalization: inputs must be ", Net::kInputs, " x N with N >= 1"));
  }
  detail::check_finite_data(inputs, "fit_input_normalization: inputs");
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic> x = inputs.template cast<double>();
  const Eigen::VectorXd mean = x.rowwise().mean();
  const Eigen::VectorXd std_dev =
      ((x.colwise() - mean).array().square().rowwise().sum() / static_cast<double>(x.cols())).sqrt();
  for (int i = 0; i < Net::kInputs; ++i) {
    net.input_offset()(i) = static_cast<Scalar>(mean(i));
    net.input_scale()(i) = static_cast<Scalar>(std_dev(i) > 1e-12 ? 1.0 / std_dev(i) : 1.0);
  }
}

// Mean squared error of net over the columns of inputs / targets (kInputs x N, kOutputs x N).
template <typename Scalar, typename... Layers>
double mean_squared_error(const Mlp<Scalar, Layers...>& net,
                          const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& inputs,
                          const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& targets,
                          const std::vector<int>& columns) {
  using Net = Mlp<Scalar, Layers...>;
  double sum = 0;
  for (int c : columns) {
    const typename Net::Output y = net.forward(typename Net::Input(inputs.col(c)));
    sum += (y - targets.col(c)).template cast<double>().squaredNorm();
  }
  return columns.empty() ? 0.0 : sum / (static_cast<double>(columns.size()) * Net::kOutputs);
}

// Trains net on (inputs, targets) with minibatches of Batch samples. on_epoch(const EpochReport&)
// is called after every epoch; it may return void, or bool (false stops training).
template <int Batch, typename Scalar, typename... Layers, typename Callback>
TrainingResult train_supervised(Mlp<Scalar, Layers...>& net,
                                const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& inputs,
                                const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& targets,
                                const SupervisedTrainingSettings<Scalar>& settings, Callback&& on_epoch) {
  using Net = Mlp<Scalar, Layers...>;
  static_assert(Batch > 0, "train_supervised: Batch must be positive");
  if (inputs.rows() != Net::kInputs || targets.rows() != Net::kOutputs || inputs.cols() != targets.cols()) {
    RLMPC_THROW(std::invalid_argument, detail::message("train_supervised: inputs must be ", Net::kInputs,
                                                " x N and targets ", Net::kOutputs, " x N"));
  }
  if (!(settings.validation_fraction >= 0 && settings.validation_fraction < 1) || settings.max_epochs < 1) {
    RLMPC_THROW(std::invalid_argument, "train_supervised: need 0 <= validation_fraction < 1 and max_epochs >= 1");
  }
  if (!(settings.min_relative_improvement >= 0 && settings.min_relative_improvement < 1)) {
    RLMPC_THROW(std::invalid_argument, "train_supervised: need 0 <= min_relative_improvement < 1");
  }
  const auto& adam_settings = settings.adam;
  if (!(adam_settings.learning_rate >= 0 && std::isfinite(adam_settings.learning_rate)) ||
      !(adam_settings.beta1 >= 0 && adam_settings.beta1 < 1) || !(adam_settings.beta2 >= 0 && adam_settings.beta2 < 1) ||
      !(adam_settings.epsilon > 0 && std::isfinite(adam_settings.epsilon))) {
    RLMPC_THROW(std::invalid_argument,
        "train_supervised: Adam needs a finite learning rate >= 0, betas in [0, 1) and a finite epsilon > 0");
  }
  if (!(settings.max_gradient_norm >= 0 && std::isfinite(settings.max_gradient_norm))) {
    RLMPC_THROW(std::invalid_argument, "train_supervised: max_gradient_norm must be finite and >= 0 (0: no clipping)");
  }
  detail::check_finite_data(inputs, "train_supervised: inputs");
  detail::check_finite_data(targets, "train_supervised: targets");
  check_parameters(net, "train_supervised: the initial network");
  const int n = static_cast<int>(inputs.cols());
  const int n_validation = static_cast<int>(std::floor(settings.validation_fraction * n));
  const int n_train = n - n_validation;
  if (n_train < 1) RLMPC_THROW(std::invalid_argument, "train_supervised: no training samples");

  detail::SplitMix64 rng(settings.seed);
  auto shuffle = [&rng](std::vector<int>& v) {
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.next() % i]);
  };
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  shuffle(order);
  std::vector<int> train(order.begin(), order.begin() + n_train);
  const std::vector<int> validation(order.begin() + n_train, order.end());

  auto tape = std::make_unique<typename Net::template Tape<Batch>>();
  auto adam = std::make_unique<Adam<Scalar, Net::kParameterCount>>(settings.adam);
  auto x = std::make_unique<Eigen::Matrix<Scalar, Net::kInputs, Batch>>();
  auto dy = std::make_unique<Eigen::Matrix<Scalar, Net::kOutputs, Batch>>();
  auto t = std::make_unique<Eigen::Matrix<Scalar, Net::kOutputs, Batch>>();
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> gradient(Net::kParameterCount);
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> best_parameters = net.parameters();

  TrainingResult result;
  result.train_samples = n_train;
  result.validation_samples = n_validation;
  result.best_validation_mse = std::numeric_limits<double>::infinity();
  int since_best = 0;
  bool diverged = false;
  for (int epoch = 1; epoch <= settings.max_epochs && !diverged; ++epoch) {
    shuffle(train);
    double loss_sum = 0;
    for (int start = 0; start < n_train && !diverged; start += Batch) {
      const int count = std::min(Batch, n_train - start);
      for (int j = 0; j < Batch; ++j) {
        // A short last batch is padded with repeated samples whose gradient is zeroed.
        const int c = train[static_cast<std::size_t>(start + (j < count ? j : 0))];
        x->col(j) = inputs.col(c);
        t->col(j) = targets.col(c);
      }
      net.forward(*x, *tape);
      const Scalar scale = Scalar(2) / static_cast<Scalar>(count * Net::kOutputs);
      *dy = tape->output() - *t;
      if (count < Batch) dy->rightCols(Batch - count).setZero();
      const double batch_loss = dy->template cast<double>().squaredNorm();
      *dy *= scale;
      net.backward(*tape, *dy, gradient, nullptr);
      if (!std::isfinite(batch_loss) || !gradient.allFinite()) {
        diverged = true;  // nothing of this batch reaches the parameters
        break;
      }
      loss_sum += batch_loss;
      if (settings.max_gradient_norm > 0) clip_gradient_norm(gradient, settings.max_gradient_norm);
      adam->step(net.parameters(), gradient);
      if (!net.parameters().allFinite()) diverged = true;  // an overflowing step
    }
    EpochReport report;
    report.epoch = epoch;
    report.train_mse = loss_sum / (static_cast<double>(n_train) * Net::kOutputs);
    report.validation_mse = n_validation > 0 ? mean_squared_error(net, inputs, targets, validation) : report.train_mse;
    if (diverged || !std::isfinite(report.validation_mse) || !std::isfinite(report.train_mse)) {
      diverged = true;
      result.stop = TrainingStop::NonFinite;
      result.epochs = epoch;
      break;
    }
    report.improved = report.validation_mse < result.best_validation_mse * (1.0 - settings.min_relative_improvement);
    if (report.improved || result.best_epoch == 0) {
      result.best_validation_mse = std::min(result.best_validation_mse, report.validation_mse);
      result.best_epoch = epoch;
      best_parameters = net.parameters();
      since_best = 0;
    } else {
      ++since_best;
    }
    report.best_validation_mse = result.best_validation_mse;
    result.epochs = epoch;
    result.final_train_mse = report.train_mse;
    bool keep_going = true;
    if constexpr (std::is_invocable_r_v<bool, Callback, const EpochReport&> &&
                  !std::is_void_v<std::invoke_result_t<Callback, const EpochReport&>>) {
      keep_going = on_epoch(report);
    } else {
      on_epoch(report);
    }
    if (!keep_going) {
      result.stop = TrainingStop::CallbackRequested;
      break;
    }
    if (settings.patience > 0 && since_best >= settings.patience) {
      result.stop = TrainingStop::EarlyStopping;
      break;
    }
  }
  // After a divergence the best finite parameters (the initial ones if no epoch finished) are
  // restored whatever restore_best says.
  if (settings.restore_best || diverged) net.parameters() = best_parameters;
  return result;
}

// Overload without a callback.
template <int Batch, typename Scalar, typename... Layers>
TrainingResult train_supervised(Mlp<Scalar, Layers...>& net,
                                const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& inputs,
                                const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& targets,
                                const SupervisedTrainingSettings<Scalar>& settings = {}) {
  return train_supervised<Batch>(net, inputs, targets, settings, [](const EpochReport&) {});
}

}  // namespace rlmpc
