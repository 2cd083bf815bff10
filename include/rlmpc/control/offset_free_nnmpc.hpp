// An offset-free NNMPC without new training (issue 18, item 3): the offset-free MPC's estimator
// and disturbance target (mpc/offset_free_mpc.hpp) around an NNMPC network trained on the
// nominal (DR)MPC. The offset-free MPC is the nominal MPC in the deviation variables
// x~ = x^ - x_d, u~ = u - u_d ((x_d, u_d) = T_d d^), and the NNMPC imitates the nominal MPC, so
//   u = sat( f_nnmpc([x^ - x_d, C]) + u_d ),   |u| <= input_limit,
// imitates the offset-free MPC wherever the network imitates the MPC and the shifted input
// bounds are not active (the network's own +-12 V bound stays around u~, the offset-free MPC's
// moves with u_d). The disturbance estimate enters through x_d and u_d, not as a network
// input: by linearity the MPC's dependence on d^ is exactly this shift, so no network has to
// learn it. This holds for plants that hold any set point of the tracked components with u = 0
// (an integrator in each tracked channel: the QUBE's theta); others need the input reference of
// OffsetFreeMpc, which a network trained on u(x, C) does not see, and are refused.
//
// act_from_points(y, C) is noexcept and allocation-free: y the measured state (the loop's
// estimate), C the 6 reference points (the NNMPC's input). NaN/Inf or an observation outside the
// network's validity range: InvalidInput, 0 V (the estimate propagated open loop with the 0 V
// the loop applies); a non-finite estimate: SolverFailure, 0 V, the estimator restarts.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/control/input_range.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"
#include "rlmpc/mpc/offset_free_estimator.hpp"
#include "rlmpc/nn/mlp.hpp"

namespace rlmpc {

// Network: the NNMPC's rlmpc::Mlp on [x (4); 6 points] with one output.
template <typename Network, int ND = 1>
  requires MlpNetwork<Network>
class OffsetFreeNnmpc {
 public:
  static constexpr int NX = 4;
  static constexpr int kPoints = Network::kInputs - NX;
  using Disturbances = DisturbanceModel<NX, 1, ND, double>;
  using Settings = OffsetFreeSettings<NX, 1, ND, double>;
  using State = Eigen::Matrix<double, NX, 1>;
  using Input = Eigen::Matrix<double, 1, 1>;
  using Points = Eigen::Matrix<typename Network::ScalarType, kPoints, 1>;
  using Action = PolicyAction<double, 1>;
  static_assert(Network::kInputs > NX && Network::kOutputs == 1, "OffsetFreeNnmpc: the network maps [x; C] to one voltage");

  // Throws std::invalid_argument (an undetectable model, bad covariances, a singular target, a
  // tracked channel that needs a steady input, input_limit not finite and > 0) or
  // std::runtime_error (the Riccati iteration does not converge).
  OffsetFreeNnmpc(const Network& nnmpc, const Disturbances& disturbances, const Settings& settings,
                  double input_limit = 12.0, double input_range = kDefaultInputRange)
      : nnmpc_(nnmpc),
        estimate_(disturbances, settings),
        input_limit_(input_limit),
        input_range_(input_range) {
    if (!(input_limit > 0) || !std::isfinite(input_limit)) {
      RLMPC_THROW(std::invalid_argument, "OffsetFreeNnmpc: input_limit must be finite and > 0");
    }
    validate_input_range(input_range, "OffsetFreeNnmpc");
    // The steady input a set point needs: nonzero means no integrator in the tracked channel.
    if (estimate_.target().steady_input_map()(0, 0) != 0.0) {
      RLMPC_THROW(std::invalid_argument,
          "OffsetFreeNnmpc: the tracked set point needs a steady input (no integrator in the tracked "
          "channel); use OffsetFreeMpc");
    }
    reset();
  }

  [[nodiscard]] Action act_from_points(const State& y, const Points& points) noexcept {
    Action out;
    const EstimateStatus estimated = estimate_.update(y, y.allFinite() && points.allFinite());
    if (estimated != EstimateStatus::Ok) {
      out.status = estimated == EstimateStatus::InvalidInput ? PolicyStatus::InvalidInput : PolicyStatus::SolverFailure;
      return out;
    }
    typename Network::Input s;
    s.template head<NX>() = estimate_.deviation().template cast<typename Network::ScalarType>();
    s.template tail<kPoints>() = points;
    if (!within_input_range(nnmpc_, s, input_range_)) {
      estimate_.set_last_input(Input::Zero());
      out.status = PolicyStatus::InvalidInput;
      return out;
    }
    const double u = static_cast<double>(nnmpc_.forward(s)(0)) + estimate_.input_shift()(0);
    if (!std::isfinite(u)) {
      estimate_.set_last_input(Input::Zero());
      out.status = PolicyStatus::SolverFailure;
      return out;
    }
    out.u(0) = std::clamp(u, -input_limit_, input_limit_);
    estimate_.set_last_input(out.u);
    return out;
  }

  void reset() noexcept { estimate_.reset(); }
  // The input the plant received (default: the last u, 0 V after a failure).
  void set_last_input(const Input& u) noexcept { estimate_.set_last_input(u); }
  // x^(k|k), d^(k|k) and the disturbance part of the target of the last step.
  [[nodiscard]] State state_estimate() const { return estimate_.state_estimate(); }
  [[nodiscard]] Eigen::Matrix<double, ND, 1> disturbance_estimate() const { return estimate_.disturbance_estimate(); }
  [[nodiscard]] const State& state_shift() const noexcept { return estimate_.state_shift(); }
  [[nodiscard]] const Input& input_shift() const noexcept { return estimate_.input_shift(); }

 private:
  Network nnmpc_;
  OffsetFreeEstimator<NX, 1, ND, double> estimate_;
  double input_limit_;
  double input_range_;
};

}  // namespace rlmpc
