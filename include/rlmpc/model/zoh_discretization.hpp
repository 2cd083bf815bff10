// Exact zero-order-hold discretization of a continuous LTI model:
//   A = e^{A_s T},  B = int_0^T e^{A_s tau} d tau B_s,
// both read off one matrix exponential of the augmented matrix [[A_s, B_s], [0, 0]] T, whose
// exponential is [[A, B], [0, I]] (Van Loan, 1978). Paper: "Dynamic Model", last paragraph.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/model/lti_model.hpp"
#include "rlmpc/model/matrix_exponential.hpp"

namespace rlmpc {

// Returns the ZOH discretization of `model` with sample time `sample_time` (> 0, finite).
// The exponential is always evaluated in double (model/matrix_exponential.hpp), then
// cast to Scalar, so a float model gets correctly rounded float matrices.
// Throws std::invalid_argument on a non-positive/non-finite sample time, non-finite matrices,
// or discretized matrices that overflow (an unstable mode over a long sample time).
// Set-up code: allocates nothing for fixed sizes but is not meant for the hot path.
template <int NX, int NU, typename Scalar>
[[nodiscard]] DiscreteLtiModel<NX, NU, Scalar> discretize_zoh(
    const ContinuousLtiModel<NX, NU, Scalar>& model, Scalar sample_time) {
  if (!(sample_time > Scalar(0)) || !std::isfinite(static_cast<double>(sample_time))) {
    RLMPC_THROW(std::invalid_argument, "discretize_zoh: sample time must be positive and finite");
  }
  if (!model.A.allFinite() || !model.B.allFinite()) {
    RLMPC_THROW(std::invalid_argument, "discretize_zoh: model matrices contain NaN or Inf");
  }
  constexpr int kAugmented = NX + NU;
  using Augmented = Eigen::Matrix<double, kAugmented, kAugmented>;
  const double T = static_cast<double>(sample_time);
  Augmented m = Augmented::Zero();
  m.template topLeftCorner<NX, NX>() = model.A.template cast<double>() * T;
  m.template topRightCorner<NX, NU>() = model.B.template cast<double>() * T;
  const Augmented e = matrix_exponential(m);
  DiscreteLtiModel<NX, NU, Scalar> discrete;
  discrete.A = e.template topLeftCorner<NX, NX>().template cast<Scalar>();
  discrete.B = e.template topRightCorner<NX, NU>().template cast<Scalar>();
  // An unstable mode over a long sample time overflows e^{A_s T} (the QUBE's pendulum pole,
  // 13.6 rad/s, does at T = 60 s: e^{816}); so can the cast to a narrower Scalar.
  if (!discrete.A.allFinite() || !discrete.B.allFinite()) {
    RLMPC_THROW(std::invalid_argument, detail::message(
        "discretize_zoh: the discretized matrices overflow (non-finite A or B) at sample time ",
        static_cast<double>(sample_time),
        " s; an unstable mode grows beyond the floating-point range over one sample"));
  }
  discrete.sample_time = sample_time;
  return discrete;
}

}  // namespace rlmpc
