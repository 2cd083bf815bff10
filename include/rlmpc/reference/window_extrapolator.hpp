// Regenerates the N + 1 point horizon reference W_ext from the C = N / Factor + 1 downsampled
// points of DRMPC (paper, "MPC design and NNMPC training"; the paper calls this step
// extrapolation, although every regenerated point lies between two kept points because the
// last kept point is the end of the horizon).
//
// Both methods are linear in the points, so the regeneration is one precomputed
// (N + 1) x C weight matrix E:  W_ext(i) = sum_j E(i, j) C(j).
//   Linear (default): piecewise-linear interpolation between neighbouring points. Exact on
//     signals that are linear over the horizon; never overshoots the points (a square wave's
//     jump stays within its levels), which is why it is the default.
//   Cubic: piecewise-cubic Lagrange interpolation through the four nearest points (the two
//     around the interval and one more on each side, shifted inwards at the ends of the
//     horizon). Exact on cubic polynomials; closer on smooth references such as sin(2t), but it
//     can overshoot near jumps. Needs C >= 4.
#pragma once

#include <type_traits>

#include <Eigen/Core>

#include "rlmpc/reference/downsampler.hpp"

namespace rlmpc {

enum class ExtrapolationMethod : unsigned char { Linear, Cubic };

template <int N, int Factor, typename Scalar = double>
class WindowExtrapolator {
 public:
  static constexpr int kPoints = Downsampler<N, Factor>::kPoints;
  static constexpr int kColumns = N + 1;
  using Weights = Eigen::Matrix<Scalar, kColumns, kPoints>;
  using Points = Eigen::Matrix<Scalar, kPoints, 1>;

  explicit WindowExtrapolator(ExtrapolationMethod method = ExtrapolationMethod::Linear)
      : method_(method) {
    weights_.setZero();
    for (int i = 0; i < kColumns; ++i) {
      const int interval = i / Factor < kPoints - 1 ? i / Factor : kPoints - 2;
      const Scalar s = static_cast<Scalar>(i) / static_cast<Scalar>(Factor);  // in point units
      if (method == ExtrapolationMethod::Linear || kPoints < 4) {
        if constexpr (kPoints == 1) {
          weights_(i, 0) = Scalar(1);
        } else {
          const Scalar frac = s - static_cast<Scalar>(interval);
          weights_(i, interval) = Scalar(1) - frac;
          weights_(i, interval + 1) += frac;
        }
      } else {
        int first = interval - 1;
        if (first < 0) first = 0;
        if (first > kPoints - 4) first = kPoints - 4;
        for (int j = 0; j < 4; ++j) {
          Scalar w = Scalar(1);
          for (int m = 0; m < 4; ++m) {
            if (m == j) continue;
            w *= (s - static_cast<Scalar>(first + m)) / static_cast<Scalar>(j - m);
          }
          weights_(i, first + j) = w;
        }
      }
    }
  }

  [[nodiscard]] ExtrapolationMethod method() const { return method_; }
  // Cubic silently falls back to linear when C < 4 (too few points for a cubic).
  [[nodiscard]] ExtrapolationMethod effective_method() const {
    return kPoints < 4 ? ExtrapolationMethod::Linear : method_;
  }
  [[nodiscard]] const Weights& weights() const { return weights_; }

  // Regenerates one row: out(i) = W_ext at t_k + i Ts, i = 0..N. Allocation-free. `out` must
  // have N + 1 entries: checked at compile time for a fixed size; a run-time sized `out` of
  // another size is left untouched and the call returns false.
  template <typename Out>
  bool regenerate(const Points& points, Out&& out) const noexcept {
    constexpr int kSize = std::remove_cvref_t<Out>::SizeAtCompileTime;
    static_assert(kSize == Eigen::Dynamic || kSize == kColumns,
                  "WindowExtrapolator::regenerate: the output needs N + 1 entries");
    if (out.size() != kColumns) return false;
    out.noalias() = (weights_ * points).transpose();
    return true;
  }

 private:
  ExtrapolationMethod method_;
  Weights weights_;
};

}  // namespace rlmpc
