// The base input of RL + MPC, u = sat(u_base + mu(s)) (control/rl_plus_mpc.hpp), when it is not
// the paper's NNMPC network: a model-based controller such as the offset-free MPC (issue 18's
// "RL on top of the offset-free MPC"). RlmpcTrainer takes one through set_base_input(); without
// one it uses u_base = f_nnmpc(s) as before.
//
// Such a base is stateful, so it sees every control step (track() when the trainer does not
// ask for u_base: recovery, settling, a Warm Start RL run) and is told the voltage actually
// applied (applied(): the sum with the residual; otherwise a disturbance estimator would take the
// residual for a disturbance and cancel it). The recovery fallback and the recovery shield stay
// the NNMPC. A run-time interface (one virtual call per control step, next to a ~50 us learner
// step) rather than a template parameter: the trainer is compiled once whatever the base.
// Hooks are noexcept and allocation-free; MpcBaseInput's constructor allocates its window.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "rlmpc/core/policy.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {

template <typename Scalar>
class RlmpcBaseInput {
 public:
  using State = Eigen::Matrix<Scalar, 4, 1>;
  virtual ~RlmpcBaseInput() = default;
  virtual void reset() noexcept = 0;  // the plant was reset (a new run)
  // u_base for the measured x on the episode's reference at episode time t.
  [[nodiscard]] virtual Scalar input(const State& x, const SineReference<Scalar>& signal, Scalar t) noexcept = 0;
  // A step in which u_base is not used; `reference` is the fallback's arm reference.
  virtual void track(const State& x, Scalar reference) noexcept = 0;
  virtual void applied(Scalar u) noexcept = 0;  // the voltage the plant received at this step
};

// Controller: act(x, window) -> PolicyAction, reset(), set_last_input(u), one input (Mpc,
// OffsetFreeMpc); owned by the caller, who keeps it alive. The window is the episode's sine
// sampled at sample_time (row 0, as fill_horizon_window); 0 V when the controller fails (an
// iteration-capped solve is used, as the evaluation does).
template <typename Controller, typename Scalar = float>
class MpcBaseInput final : public RlmpcBaseInput<Scalar> {
 public:
  using State = typename RlmpcBaseInput<Scalar>::State;
  using C = typename Controller::Scalar;
  using Window = typename Controller::ReferenceWindow;

  MpcBaseInput(Controller& controller, double sample_time)
      : controller_(&controller), sample_time_(static_cast<C>(sample_time)), window_(std::make_unique<Window>()) {}

  void reset() noexcept override { controller_->reset(); }
  [[nodiscard]] Scalar input(const State& x, const SineReference<Scalar>& signal, Scalar t) noexcept override {
    const SineReference<C> ref{static_cast<C>(signal.amplitude), static_cast<C>(signal.angular_frequency),
                               static_cast<C>(signal.phase), static_cast<C>(signal.offset)};
    fill_horizon_window(ref, static_cast<C>(t), sample_time_, *window_);
    const auto a = controller_->act(x.template cast<C>(), *window_);
    const bool usable = a.status == PolicyStatus::Ok || a.status == PolicyStatus::IterationLimit;
    return usable ? static_cast<Scalar>(a.u(0)) : Scalar(0);
  }
  // The estimator still corrects with x (a constant window at the reference; u discarded).
  void track(const State& x, Scalar reference) noexcept override {
    window_->setZero();
    window_->row(0).setConstant(static_cast<C>(reference));
    (void)controller_->act(x.template cast<C>(), *window_);
  }
  void applied(Scalar u) noexcept override {
    controller_->set_last_input(Eigen::Matrix<C, 1, 1>(static_cast<C>(u)));
  }

 private:
  Controller* controller_;
  C sample_time_;
  std::unique_ptr<Window> window_;
};

}  // namespace rlmpc
