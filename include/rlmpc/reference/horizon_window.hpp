// Fills the reference window a Policy receives: column i is the full-state reference at
// t_k + i Ts, i = 0..N. The tracked state (row `tracked_state`, the arm angle x1 = theta for the
// QUBE) follows the reference signal; every other row is zero, as in the paper's task.
//
// The tracked row is either a compile-time index (fill_horizon_window<Row>(...), checked by
// the compiler) or a run-time one, checked on every call: a row outside [0, NX) writes no
// entry out of bounds; the whole window is set to NaN instead (so any policy handed it refuses
// it with InvalidInput and 0 V even if the caller ignores the result) and the call returns
// false. Both are allocation-free and noexcept: they sit on the control path.
#pragma once

#include <limits>

#include <Eigen/Core>

#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {

// Writes f_ref(t + i * sample_time) into row `tracked_state` of `window` for every column i
// and zeros elsewhere; returns true. A tracked_state outside [0, NX): NaN everywhere, false.
template <typename Scalar, int NX, int Columns, typename Signal>
  requires ReferenceSignal<Signal, Scalar>
bool fill_horizon_window(const Signal& signal, Scalar t, Scalar sample_time,
                         Eigen::Matrix<Scalar, NX, Columns>& window, int tracked_state = 0) noexcept {
  if (tracked_state < 0 || tracked_state >= window.rows()) {
    window.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    return false;
  }
  window.setZero();
  for (int i = 0; i < Columns; ++i) {
    window(tracked_state, i) = static_cast<Scalar>(signal.value(t + static_cast<Scalar>(i) * sample_time));
  }
  return true;
}

// The same with the tracked row fixed at compile time (fill_horizon_window<0>(...)).
template <int TrackedState, typename Scalar, int NX, int Columns, typename Signal>
  requires ReferenceSignal<Signal, Scalar>
void fill_horizon_window(const Signal& signal, Scalar t, Scalar sample_time,
                         Eigen::Matrix<Scalar, NX, Columns>& window) noexcept {
  static_assert(TrackedState >= 0 && TrackedState < NX, "fill_horizon_window: tracked state out of range");
  window.setZero();
  for (int i = 0; i < Columns; ++i) {
    window(TrackedState, i) = static_cast<Scalar>(signal.value(t + static_cast<Scalar>(i) * sample_time));
  }
}

}  // namespace rlmpc
