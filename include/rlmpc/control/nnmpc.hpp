// The NNMPC of the paper ("Neural Network Approximated MPC", "MPC design and NNMPC training"):
// a small MLP trained to imitate the DRMPC's first move, fed s = [x, C(1,:)], the NX states and
// the C = N / Factor + 1 downsampled reference points of the tracked state x1 (paper: 4 + 6 = 10
// features, 10-128-1 with ReLU and a tanh output scaled by the 12 V bound). One forward pass
// replaces the online QP.
//
// Nnmpc<Network, NX, N, Factor, Scalar> satisfies the Policy concept (core/policy.hpp):
// act(x, window) downsamples the tracked row of the N + 1 column window itself. The network may
// run in another precision than the policy interface (the shipped network is float, the
// simulator double); inputs and outputs are converted. act / act_from_points never allocate,
// throw or print: NaN/Inf in x or the reference, or an input outside the network's validity
// range (control/input_range.hpp: more than input_range standard deviations of the training
// data from its mean) -> InvalidInput, no network -> NotReady, a non-finite network output
// -> SolverFailure; u = 0 whenever the status is not Ok.
#pragma once

#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "rlmpc/control/input_range.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/nn/weight_file.hpp"
#include "rlmpc/reference/downsampler.hpp"

namespace rlmpc {

// The feature vector s = [x; points] the NNMPC network sees (raw, before the network's own
// input normalisation). Shared by the policy and the dataset generator so they cannot disagree.
template <typename Out, typename StateVec, typename PointVec>
void nnmpc_features(const Eigen::MatrixBase<StateVec>& x, const Eigen::MatrixBase<PointVec>& points,
                    Eigen::MatrixBase<Out>& features) noexcept {
  constexpr int kNx = StateVec::RowsAtCompileTime;
  constexpr int kC = PointVec::RowsAtCompileTime;
  static_assert(Out::RowsAtCompileTime == kNx + kC, "nnmpc_features: features must have NX + C rows");
  using S = typename Out::Scalar;
  features.template head<kNx>() = x.template cast<S>();
  features.template tail<kC>() = points.template cast<S>();
}

// Construction-time settings of an Nnmpc.
struct NnmpcSettings {
  int tracked_state = 0;                    // row of the window whose C points are fed
  double input_range = kDefaultInputRange;  // validity range, control/input_range.hpp
};

template <typename Network, int NX = 4, int N = 50, int Factor = 10, typename ScalarType = double>
class Nnmpc {
  static_assert(MlpNetwork<Network>, "Nnmpc: Network must be an rlmpc::Mlp");

 public:
  using Scalar = ScalarType;
  using NetworkType = Network;
  using NetworkScalar = typename Network::ScalarType;
  using Sampler = Downsampler<N, Factor>;
  static constexpr int kStates = NX;
  static constexpr int kInputs = Network::kOutputs;
  static constexpr int kHorizon = N;
  static constexpr int kFactor = Factor;
  static constexpr int kPoints = Sampler::kPoints;  // C
  static constexpr int kFeatures = NX + kPoints;
  static_assert(Network::kInputs == kFeatures, "Nnmpc: the network must take NX + C inputs");

  using State = Eigen::Matrix<Scalar, NX, 1>;
  using ReferenceWindow = Eigen::Matrix<Scalar, NX, N + 1>;
  using Points = Eigen::Matrix<Scalar, kPoints, 1>;
  using Features = typename Network::Input;
  using Action = PolicyAction<Scalar, kInputs>;

  // Not ready until a network is given (set_network) or loaded (load).
  Nnmpc() = default;
  explicit Nnmpc(const Network& network, int tracked_state = 0) : tracked_state_(tracked_state) {
    check_tracked_state(tracked_state);
    set_network(network);
  }
  // Throws std::invalid_argument for a tracked state out of range or an input_range that is
  // not finite and > 0.
  Nnmpc(const Network& network, const NnmpcSettings& settings) : Nnmpc(network, settings.tracked_state) {
    set_input_range(settings.input_range);
  }

  // The validity range in normalised units (control/input_range.hpp). Throws
  // std::invalid_argument unless finite and > 0.
  void set_input_range(double range) {
    validate_input_range(range, "Nnmpc");
    input_range_ = range;
  }
  [[nodiscard]] double input_range() const noexcept { return input_range_; }

  // Replaces the network (parameters, input normalisation, output scale) and makes the policy
  // ready. Throws std::invalid_argument if any of them is not finite.
  void set_network(const Network& network) {
    if (!network.parameters().allFinite() || !network.input_offset().allFinite() ||
        !network.input_scale().allFinite() || !network.output_scale().allFinite()) {
      RLMPC_THROW(std::invalid_argument, "Nnmpc: the network has non-finite parameters");
    }
    network_ = network;
    ready_ = true;
  }

  // Loads a weight file written by save_weights (nn/weight_file.hpp) for this network type and
  // makes the policy ready. Throws std::runtime_error naming the file (missing, not a regular
  // file, other shape, other scalar type, truncated, oversized, corrupted, a non-finite value or
  // a non-positive input scale, with the layer named: load_weights checks the values, nn/
  // parameter_check.hpp); on any error the policy keeps its previous network and readiness.
  void load(const std::string& path) {
    Network loaded = network_;
    load_weights(loaded, path);
    network_ = loaded;
    ready_ = true;
  }

  // The row of the reference window whose C points are fed (x1 = theta in the paper).
  void set_tracked_state(int tracked_state) {
    check_tracked_state(tracked_state);
    tracked_state_ = tracked_state;
  }

  // Downsamples the tracked row of `window` to the C points and runs the network.
  Action act(const State& x, const ReferenceWindow& window) noexcept {
    Points points;
    Sampler::downsample_row(window, tracked_state_, points);
    return act_from_points(x, points);
  }

  // u = network([x; points]); the input the paper trains on, [x, C(1,:)].
  Action act_from_points(const State& x, const Points& points) noexcept {
    Action action;
    if (!ready_) {
      action.status = PolicyStatus::NotReady;
      return action;
    }
    if (!x.allFinite() || !points.allFinite()) {
      action.status = PolicyStatus::InvalidInput;
      return action;
    }
    nnmpc_features(x, points, features_);
    if (!within_input_range(network_, features_, input_range_)) {
      action.status = PolicyStatus::InvalidInput;
      return action;
    }
    const typename Network::Output y = network_.forward(features_);
    if (!y.allFinite()) {
      action.status = PolicyStatus::SolverFailure;
      return action;
    }
    action.u = y.template cast<Scalar>();
    return action;
  }

  // Stateless: nothing to forget. Present for the Policy concept.
  void reset() noexcept {}

  [[nodiscard]] bool ready() const noexcept { return ready_; }
  [[nodiscard]] const Network& network() const noexcept { return network_; }
  [[nodiscard]] int tracked_state() const noexcept { return tracked_state_; }
  // The features of the last act / act_from_points call (raw, before normalisation).
  [[nodiscard]] const Features& last_features() const noexcept { return features_; }

 private:
  static void check_tracked_state(int tracked_state) {
    if (tracked_state < 0 || tracked_state >= NX) {
      RLMPC_THROW(std::invalid_argument, "Nnmpc: tracked state out of range");
    }
  }

  Network network_{};
  Features features_ = Features::Zero();
  int tracked_state_ = 0;
  double input_range_ = kDefaultInputRange;
  bool ready_ = false;
};

// The paper's NNMPC network: 10 inputs (4 states, 6 points of x1), 128 ReLU, 1 tanh output
// scaled by the 12 V input bound (output_scale), float.
using NnmpcNetwork = Mlp<float, Dense<10, 128, ReLU>, Dense<128, 1, Tanh>>;
// The paper's NNMPC for the QUBE-Servo 2 (N = 50, factor 10), double interface.
using QubeNnmpc = Nnmpc<NnmpcNetwork, 4, 50, 10, double>;

}  // namespace rlmpc
