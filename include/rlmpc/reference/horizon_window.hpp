// Fills the reference window a Policy receives: column i is the full-state reference at
// t_k + i Ts, i = 0..N. The tracked state (row `tracked_state`, the arm angle x1 = theta for the
// QUBE) follows the reference signal; every other row is zero, as in the paper's task.
#pragma once

#include <Eigen/Core>

#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {

// Writes f_ref(t + i * sample_time) into row `tracked_state` of `window` for every column i
// and zeros elsewhere. Allocation-free.
template <typename Scalar, int NX, int Columns, typename Signal>
  requires ReferenceSignal<Signal, Scalar>
void fill_horizon_window(const Signal& signal, Scalar t, Scalar sample_time,
                         Eigen::Matrix<Scalar, NX, Columns>& window, int tracked_state = 0) {
  window.setZero();
  for (int i = 0; i < Columns; ++i) {
    window(tracked_state, i) = static_cast<Scalar>(signal.value(t + static_cast<Scalar>(i) * sample_time));
  }
}

}  // namespace rlmpc
