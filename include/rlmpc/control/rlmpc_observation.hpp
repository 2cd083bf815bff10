// The observation of the RLMPC agent ("RLMPC Design", Warm Start RL): s_k = [x_k, C_k(1,:)],
// the 4 states followed by the C downsampled reference points of x1 (reference/downsampler.hpp;
// paper: N = 50, CTs/Ts = 10, C = 6, so s has 10 entries). It is exactly the NNMPC's input, so
// the actor reuses the NNMPC's input normalisation (stored in the network, nn/mlp.hpp).
#pragma once

#include <limits>

#include <Eigen/Core>

#include "rlmpc/reference/downsampler.hpp"

namespace rlmpc {

template <typename Scalar, int N = 50, int Factor = 10, int NX = 4>
struct RlmpcObservation {
  using Sampler = Downsampler<N, Factor>;
  static constexpr int kStates = NX;
  static constexpr int kPoints = Sampler::kPoints;
  static constexpr int kSize = NX + kPoints;
  using State = Eigen::Matrix<Scalar, NX, 1>;
  using Points = Eigen::Matrix<Scalar, kPoints, 1>;
  using Window = Eigen::Matrix<Scalar, NX, N + 1>;
  using Vector = Eigen::Matrix<Scalar, kSize, 1>;

  // s = [x; points]. Allocation-free.
  static void from_points(const State& x, const Points& points, Vector& s) noexcept {
    s.template head<NX>() = x;
    s.template tail<kPoints>() = points;
  }
  // s = [x; every Factor-th column of row `tracked_state` of the window]. A tracked_state
  // outside [0, NX) reads nothing: the points are NaN (a policy refuses s), returns false.
  static bool from_window(const State& x, const Window& window, Vector& s, int tracked_state = 0) noexcept {
    s.template head<NX>() = x;
    if (tracked_state < 0 || tracked_state >= NX) {
      s.template tail<kPoints>().setConstant(std::numeric_limits<Scalar>::quiet_NaN());
      return false;
    }
    for (int j = 0; j < kPoints; ++j) s(NX + j) = window(tracked_state, j * Factor);
    return true;
  }
};

}  // namespace rlmpc
