// The offset-free MPC of the extended Table III (issue 18; docs/rlmpc.md, "Offset-free MPC"):
// the paper's MPC design (qube_paper_settings.hpp) with an input-disturbance model (d: a
// constant voltage on the motor, Bd = B) on the nominal linearisation, the arm angle theta
// tracked without offset, and a Kalman filter that trusts the measurement.
//
// Why these covariances: the loop measures the whole state (encoder angles to one count,
// velocities from the filtered derivative, io/state_estimator.hpp), so the state estimate must
// follow y, not the model: W_x = 1e-2 I >> V = 1e-6 I. The library's defaults
// (OffsetFreeSettings: W_x = 1e-6 I, V = 1e-4 I) trust the model, whose state estimate lags the
// true unstable pendulum on the lab plant, and the pendulum falls (measured: J_ac > 1000 on every
// amplitude, docs/rlmpc.md). disturbance_noise = 1e-4 sets how fast d^ follows: 1e-3 already makes the lab
// loop unstable from 0.8 sin(t) on, 1e-6 and 1e-8 are stable but slower (docs/rlmpc.md has the
// sweep). Chosen on the lab profile: on the "heavy" profile (io/lab_profile.hpp) nobody tuned it.
#pragma once

#include "rlmpc/mpc/offset_free_mpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"

namespace rlmpc {

// The paper's horizon with one input disturbance (NX = 4, NU = 1, N = 50, ND = 1, NS = 1).
using QubeOffsetFreeMpc = OffsetFreeMpc<4, 1, kQubePaperHorizon, 1>;

template <typename Scalar = double>
[[nodiscard]] OffsetFreeSettings<4, 1, 1, Scalar> qube_offset_free_settings() {
  OffsetFreeSettings<4, 1, 1, Scalar> s;
  s.tracked_states = {0};  // theta follows its reference without offset
  s.state_noise = Eigen::Matrix<Scalar, 4, 4>::Identity() * Scalar(1e-2);
  s.disturbance_noise(0, 0) = Scalar(1e-4);
  s.measurement_noise = Eigen::Matrix<Scalar, 4, 4>::Identity() * Scalar(1e-6);
  return s;
}

}  // namespace rlmpc
