// DRMPC, the paper's Downsampled Reference MPC ("MPC design and NNMPC training"): the MPC is
// fed not the full horizon reference but the window W_ext regenerated from its C = N / Factor
// + 1 downsampled points (reference/downsampler.hpp, reference/window_extrapolator.hpp).
// act(x, window) downsamples every row of the window and regenerates it; act_from_points(x, c)
// takes the C points of the tracked state directly, the other states' references being zero as
// in the paper's task (this is the input the NNMPC learns from, [x, C(1,:)]).
#pragma once

#include <Eigen/Core>

#include "rlmpc/control/policy.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/reference/downsampler.hpp"
#include "rlmpc/reference/window_extrapolator.hpp"

namespace rlmpc {

struct DrmpcSettings {
  ExtrapolationMethod method = ExtrapolationMethod::Linear;  // how W_ext is regenerated
  int tracked_state = 0;  // the state whose C points act_from_points receives (x1 = theta)
};

template <int NX, int NU, int N, int Factor, typename ScalarType = double, int NS = 1>
class Drmpc {
 public:
  using Scalar = ScalarType;
  using Controller = Mpc<NX, NU, N, Scalar, NS>;
  using Sampler = Downsampler<N, Factor>;
  using Extrapolator = WindowExtrapolator<N, Factor, Scalar>;
  using Model = typename Controller::Model;
  using Settings = typename Controller::Settings;
  using State = typename Controller::State;
  using ReferenceWindow = typename Controller::ReferenceWindow;
  using Step = typename Controller::Step;
  static constexpr int kStates = NX;
  static constexpr int kInputs = NU;
  static constexpr int kHorizon = N;
  static constexpr int kFactor = Factor;
  static constexpr int kPoints = Sampler::kPoints;  // C
  using Points = Eigen::Matrix<Scalar, kPoints, 1>;
  using PointMatrix = Eigen::Matrix<Scalar, NX, kPoints>;

  // Throws like Mpc, and std::invalid_argument for a tracked state out of range.
  Drmpc(const Model& model, const Settings& settings, const DrmpcSettings& drmpc = {})
      : mpc_(model, settings), extrapolator_(drmpc.method), drmpc_(drmpc) {
    if (drmpc.tracked_state < 0 || drmpc.tracked_state >= NX) {
      throw std::invalid_argument("Drmpc: tracked state out of range");
    }
    regenerated_.setZero();
  }

  // Downsamples every row of `window` to C points, regenerates W_ext and runs the MPC.
  Step step(const State& x, const ReferenceWindow& window) noexcept {
    Sampler::downsample(window, points_);
    for (int r = 0; r < NX; ++r) {
      row_points_ = points_.row(r).transpose();
      extrapolator_.regenerate(row_points_, regenerated_.row(r));
    }
    return mpc_.step(x, regenerated_);
  }

  // The C points of the tracked state (others zero): regenerates W_ext and runs the MPC.
  Step step_from_points(const State& x, const Points& points) noexcept {
    regenerated_.setZero();
    extrapolator_.regenerate(points, regenerated_.row(drmpc_.tracked_state));
    return mpc_.step(x, regenerated_);
  }

  PolicyAction<Scalar, NU> act(const State& x, const ReferenceWindow& window) noexcept {
    const Step s = step(x, window);
    return {s.u, to_policy_status(s.status)};
  }
  PolicyAction<Scalar, NU> act_from_points(const State& x, const Points& points) noexcept {
    const Step s = step_from_points(x, points);
    return {s.u, to_policy_status(s.status)};
  }

  void reset() noexcept { mpc_.reset(); }

  [[nodiscard]] const Controller& mpc() const { return mpc_; }
  [[nodiscard]] const Extrapolator& extrapolator() const { return extrapolator_; }
  [[nodiscard]] const DrmpcSettings& drmpc_settings() const { return drmpc_; }
  // The window W_ext the MPC received in the last step.
  [[nodiscard]] const ReferenceWindow& regenerated_window() const { return regenerated_; }

 private:
  Controller mpc_;
  Extrapolator extrapolator_;
  DrmpcSettings drmpc_;
  ReferenceWindow regenerated_;
  PointMatrix points_ = PointMatrix::Zero();
  Points row_points_ = Points::Zero();
};

}  // namespace rlmpc
