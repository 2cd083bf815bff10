// Offset-free MPC (Muske and Badgwell 2002; Pannocchia and Rawlings 2003): the condensed MPC
// (mpc/linear_mpc.hpp) on the nominal model, a constant-disturbance model
// (mpc/disturbance_model.hpp) whose state [x; d] a steady-state Kalman filter
// (mpc/steady_state_kalman.hpp) estimates from the measured state, and the MPC's target shifted
// by the estimated disturbance (mpc/target_calculation.hpp). A step:
//   1. predict [x^; d^](k|k-1) with the input applied at k-1, correct with the measurement y;
//   2. the disturbance part of the target, (x_d, u_d) = T_d d^ (the equilibrium that holds the
//      tracked components at 0 under d^; by linearity target(r, d^) = target(r, 0) + (x_d, u_d));
//   3. the MPC in the deviation variables x~ = x^ - x_d, u~ = u - u_d, whose dynamics are the
//      nominal x~+ = A x~ + B u~ (d constant): the same window and weights as the nominal MPC,
//      bounds shifted by (x_d, u_d), and, when a set point needs a steady input
//      (T_r's input part nonzero: a plant without an integrator), the input cost taken around
//      u_ref(i) = T_ru r(i) (r(i): the tracked rows of window column i);
//   4. u = u~(0) + u_d.
// At a steady state with zero innovation the tracked measured components equal the set point
// (docs/mpc.md, "Offset-free tracking"). Without mismatch (d^ = 0) it is the nominal MPC on the
// estimate. Satisfies the Policy concept (core/policy.hpp). step/act are noexcept and
// allocation-free; a NaN/Inf or implausible measurement or window gives u = 0 and InvalidInput
// (the estimate is propagated open loop with the 0 V the loop applies), a non-finite estimate
// gives SolverFailure and restarts the estimator at the next valid measurement.
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "rlmpc/core/policy.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/mpc_settings.hpp"
#include "rlmpc/mpc/offset_free_estimator.hpp"

namespace rlmpc {

template <int NX, int NU, int N, int ND, typename ScalarType = double, int NS = 1,
          bool RateBounds = false>
class OffsetFreeMpc {
 public:
  using Scalar = ScalarType;
  using Controller = Mpc<NX, NU, N, Scalar, NS, RateBounds>;
  using Disturbances = DisturbanceModel<NX, NU, ND, Scalar>;
  using Estimate = OffsetFreeEstimator<NX, NU, ND, Scalar>;
  using Estimator = typename Estimate::Kalman;
  using Target = typename Estimate::Target;
  using Settings = OffsetFreeSettings<NX, NU, ND, Scalar>;
  using State = Eigen::Matrix<Scalar, NX, 1>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using Disturbance = Eigen::Matrix<Scalar, ND, 1>;
  using AugmentedState = Eigen::Matrix<Scalar, NX + ND, 1>;
  using ReferenceWindow = Eigen::Matrix<Scalar, NX, N + 1>;
  using Step = MpcStep<Scalar, NU>;
  static constexpr int kStates = NX;
  static constexpr int kInputs = NU;
  static constexpr int kHorizon = N;
  static constexpr int kDisturbances = ND;

  // Throws std::invalid_argument (an undetectable disturbance model, bad covariances, a
  // singular target problem, bad MPC settings) or std::runtime_error (the Kalman Riccati
  // iteration does not converge, the solver rejects H). Large: create it on the heap.
  OffsetFreeMpc(const Disturbances& disturbances, const MpcSettings<NX, NU, Scalar, NS>& mpc_settings,
                const Settings& settings)
      : disturbances_(disturbances), estimate_(disturbances, settings), mpc_(disturbances_.model, mpc_settings) {
    // T_r's input rows: zero for a plant that holds any set point with u = 0, which then skips
    // the input reference.
    reference_input_map_ = target().steady_input_map();
    uses_input_reference_ = (reference_input_map_.array() != Scalar(0)).any();
    reset();
  }

  // One control step for the measured state y and the reference window. Never allocates or
  // throws; u is absolute (u~(0) + u_d).
  Step step(const State& y, const ReferenceWindow& window) noexcept {
    const EstimateStatus estimated = estimate_.update(y, mpc_.plausible_state(y) && mpc_.plausible_window(window));
    if (estimated != EstimateStatus::Ok) {
      Step out;
      out.status = estimated == EstimateStatus::InvalidInput ? MpcStatus::InvalidInput : MpcStatus::SolverFailure;
      if (estimated == EstimateStatus::Diverged) out.qp_status = QpStatus::NumericalFailure;
      return out;
    }
    const Input& u_shift = estimate_.input_shift();
    if (uses_input_reference_) {
      for (int i = 0; i < N; ++i) {
        for (int k = 0; k < NU; ++k) {
          tracked_reference_(k) = window(target().tracked_states()[static_cast<std::size_t>(k)], i);
        }
        input_reference_.template segment<NU>(i * NU).noalias() = reference_input_map_ * tracked_reference_;
      }
    }
    deviation_ = estimate_.deviation();
    mpc_.set_last_input(estimate_.last_input() - u_shift);
    Step out = mpc_.step_deviation(deviation_, window, u_shift, estimate_.state_shift(),
                                   uses_input_reference_ ? &input_reference_ : nullptr);
    if (out.status == MpcStatus::Optimal || out.status == MpcStatus::IterationLimit) {
      out.u = (out.u + u_shift)
                  .cwiseMax(mpc_.settings().input_lower)
                  .cwiseMin(mpc_.settings().input_upper);
    } else {
      out.u.setZero();
    }
    if (out.status == MpcStatus::Optimal) {
      estimate_.set_last_input(out.u);
    } else {
      estimate_.set_last_input(Input::Zero());
    }
    return out;
  }

  // The Policy entry point.
  PolicyAction<Scalar, NU> act(const State& y, const ReferenceWindow& window) noexcept {
    const Step s = step(y, window);
    return {s.u, to_policy_status(s.status)};
  }

  // Forgets the estimate (the next step starts it at [y; 0]), the last input and the warm start.
  void reset() noexcept {
    estimate_.reset();
    input_reference_.setZero();
    mpc_.reset();
  }

  // The input the plant received at the last step (default: the u of the last Ok step, else
  // 0 V): the estimator's prediction and the rate terms use it. A caller that applies
  // something else says so before the next step.
  void set_last_input(const Input& u) noexcept { estimate_.set_last_input(u); }
  [[nodiscard]] const Input& last_input() const noexcept { return estimate_.last_input(); }

  // x^(k|k), d^(k|k) and the disturbance part of the target of the last step.
  [[nodiscard]] State state_estimate() const { return estimate_.state_estimate(); }
  [[nodiscard]] Disturbance disturbance_estimate() const { return estimate_.disturbance_estimate(); }
  [[nodiscard]] const State& state_shift() const { return estimate_.state_shift(); }
  [[nodiscard]] const Input& input_shift() const { return estimate_.input_shift(); }
  [[nodiscard]] bool uses_input_reference() const { return uses_input_reference_; }

  [[nodiscard]] const Disturbances& disturbance_model() const { return disturbances_; }
  [[nodiscard]] const Estimator& estimator() const { return estimate_.kalman(); }
  [[nodiscard]] const Target& target() const { return estimate_.target(); }
  [[nodiscard]] const Controller& mpc() const { return mpc_; }

 private:
  Disturbances disturbances_;
  Estimate estimate_;  // checks detectability first
  Controller mpc_;
  Eigen::Matrix<Scalar, NU, NU> reference_input_map_ = Eigen::Matrix<Scalar, NU, NU>::Zero();
  bool uses_input_reference_ = false;
  State deviation_ = State::Zero();
  Input tracked_reference_ = Input::Zero();
  typename Controller::InputSequence input_reference_ = Controller::InputSequence::Zero();
};

}  // namespace rlmpc
