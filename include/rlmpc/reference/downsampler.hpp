// The DRMPC reference "shrinking" of the paper ("MPC design and NNMPC training"): of the N + 1
// horizon reference points f_ref(t_k + i Ts), i = 0..N, keep every Factor-th one,
//   C = [f_ref(t_k), f_ref(t_k + Factor Ts), ..., f_ref(t_k + N Ts)],   N / Factor + 1 points
// (paper: N = 50, Factor = CTs / Ts = 10, C = 6). The paper's rules are compile-time checks:
// the coarse sample time is an integer multiple of Ts (Factor is an integer >= 1) and N is
// divisible by Factor, so the last kept point is the end of the horizon.
#pragma once

#include <limits>

#include <Eigen/Core>

namespace rlmpc {

template <int N, int Factor>
class Downsampler {
  static_assert(N >= 1, "Downsampler: the horizon N must be at least 1");
  static_assert(Factor >= 1, "Downsampler: the factor CTs/Ts must be an integer >= 1");
  static_assert(N % Factor == 0, "Downsampler: N must be divisible by the factor CTs/Ts");

 public:
  static constexpr int kHorizon = N;
  static constexpr int kFactor = Factor;
  static constexpr int kPoints = N / Factor + 1;  // C

  // Column j of `points` = column j * Factor of `window` (all rows), j = 0..C-1.
  // `window` has N + 1 columns (t_k .. t_k + N Ts). Allocation-free.
  template <typename Scalar, int Rows>
  static void downsample(const Eigen::Matrix<Scalar, Rows, N + 1>& window,
                         Eigen::Matrix<Scalar, Rows, kPoints>& points) {
    for (int j = 0; j < kPoints; ++j) points.col(j) = window.col(j * Factor);
  }

  // The C points of one row (e.g. the tracked state x1): the NNMPC input C(1,:). A row outside
  // [0, Rows) reads nothing: the points are set to NaN (a policy refuses them) and the call
  // returns false. Allocation-free, noexcept.
  template <typename Scalar, int Rows>
  static bool downsample_row(const Eigen::Matrix<Scalar, Rows, N + 1>& window, int row,
                             Eigen::Matrix<Scalar, kPoints, 1>& points) noexcept {
    if (row < 0 || row >= window.rows()) {
      points.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
      return false;
    }
    for (int j = 0; j < kPoints; ++j) points(j) = window(row, j * Factor);
    return true;
  }
};

}  // namespace rlmpc
