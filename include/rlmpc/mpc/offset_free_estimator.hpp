// The estimating half of offset-free control (Muske and Badgwell 2002; Pannocchia and Rawlings
// 2003), shared by OffsetFreeMpc (mpc/offset_free_mpc.hpp) and OffsetFreeNnmpc
// (control/offset_free_nnmpc.hpp): a steady-state Kalman filter (mpc/steady_state_kalman.hpp)
// on the disturbance model's state [x; d] (mpc/disturbance_model.hpp), and the disturbance part
// of the target, (x_d, u_d) = T_d d^ (mpc/target_calculation.hpp). Each control step calls
// update(y, valid) once; the controller then acts on the deviation x^ - x_d and adds u_d.
// update() is noexcept and allocation-free.
#pragma once

#include <array>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"
#include "rlmpc/mpc/steady_state_kalman.hpp"
#include "rlmpc/mpc/target_calculation.hpp"

namespace rlmpc {

// Estimator and target settings of offset-free control.
template <int NX, int NU, int ND, typename Scalar = double>
struct OffsetFreeSettings {
  // The measured components that must reach their reference without offset (one per input):
  // their window rows are the set points of the target calculation.
  std::array<int, NU> tracked_states{};
  // Kalman covariances: W = blkdiag(state_noise, disturbance_noise), V = measurement_noise.
  // disturbance_noise / measurement_noise sets how fast d^ follows a change (larger: faster,
  // noisier); disturbance_noise must be > 0 for the Riccati iteration to converge.
  Eigen::Matrix<Scalar, NX, NX> state_noise = Eigen::Matrix<Scalar, NX, NX>::Identity() * Scalar(1e-6);
  Eigen::Matrix<Scalar, ND, ND> disturbance_noise = Eigen::Matrix<Scalar, ND, ND>::Identity() * Scalar(1e-4);
  Eigen::Matrix<Scalar, NX, NX> measurement_noise = Eigen::Matrix<Scalar, NX, NX>::Identity() * Scalar(1e-4);
  int riccati_max_iterations = 100000;
  Scalar riccati_tolerance = Scalar(1e-12);
};

// W = blkdiag(state_noise, disturbance_noise) of the settings. Throws std::invalid_argument
// unless disturbance_noise is finite, symmetric positive definite (a disturbance state without
// noise is never re-estimated). Set-up code.
template <int NX, int NU, int ND, typename Scalar>
[[nodiscard]] Eigen::Matrix<Scalar, NX + ND, NX + ND> offset_free_process_noise(
    const OffsetFreeSettings<NX, NU, ND, Scalar>& s) {
  if (!s.disturbance_noise.allFinite() || !(s.disturbance_noise == s.disturbance_noise.transpose()) ||
      Eigen::LLT<Eigen::Matrix<Scalar, ND, ND>>(s.disturbance_noise).info() != Eigen::Success) {
    RLMPC_THROW(std::invalid_argument,
        "OffsetFreeSettings: disturbance_noise must be finite, symmetric positive definite (a "
        "disturbance state without noise is never re-estimated)");
  }
  Eigen::Matrix<Scalar, NX + ND, NX + ND> w = Eigen::Matrix<Scalar, NX + ND, NX + ND>::Zero();
  w.template topLeftCorner<NX, NX>() = s.state_noise;
  w.template bottomRightCorner<ND, ND>() = s.disturbance_noise;
  return w;
}

// What one update did.
enum class EstimateStatus {
  Ok,            // corrected with the measurement; the target shift is current
  InvalidInput,  // the caller's measurement was unusable: the estimate was only propagated
  Diverged,      // the corrected estimate is not finite: the estimator restarts next time
};

template <int NX, int NU, int ND, typename Scalar = double>
class OffsetFreeEstimator {
 public:
  using Disturbances = DisturbanceModel<NX, NU, ND, Scalar>;
  using Settings = OffsetFreeSettings<NX, NU, ND, Scalar>;
  using Kalman = SteadyStateKalman<NX + ND, NU, NX, Scalar>;
  using Target = TargetCalculation<NX, NU, ND, Scalar>;
  using State = Eigen::Matrix<Scalar, NX, 1>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using Disturbance = Eigen::Matrix<Scalar, ND, 1>;
  using AugmentedState = Eigen::Matrix<Scalar, NX + ND, 1>;

  // Throws std::invalid_argument (an undetectable disturbance model, bad covariances, a
  // singular target problem) or std::runtime_error (the Riccati iteration does not converge).
  OffsetFreeEstimator(const Disturbances& disturbances, const Settings& settings)
      : kalman_((disturbances.require_detectable(), disturbances.augmented().A), disturbances.augmented().B,
                disturbances.output_matrix(), offset_free_process_noise(settings), settings.measurement_noise,
                settings.riccati_max_iterations, settings.riccati_tolerance),
        target_(disturbances, settings.tracked_states) {}

  // One step with the measurement y: predict from the last estimate with the input applied
  // since (last_input()), then, if the caller found y usable (measurement_valid), correct with
  // it (the first valid y starts the estimate at [y; 0]) and compute the target shift.
  // An unusable y: InvalidInput, the estimate propagated open loop and the last input taken
  // as 0 V (what the loop applies then). A non-finite estimate: Diverged, last input 0 V, and
  // the next valid y starts the estimate again.
  EstimateStatus update(const State& y, bool measurement_valid) noexcept {
    if (started_) kalman_.predict(posterior_, last_input_, prior_);
    if (!measurement_valid) {
      posterior_ = prior_;
      last_input_.setZero();
      return EstimateStatus::InvalidInput;
    }
    if (!started_) {
      prior_.template head<NX>() = y;
      prior_.template tail<ND>().setZero();
      started_ = true;
    }
    kalman_.correct(prior_, y, posterior_);
    if (!posterior_.allFinite()) {
      started_ = false;
      last_input_.setZero();
      return EstimateStatus::Diverged;
    }
    target_.disturbance_target(posterior_.template tail<ND>(), x_shift_, u_shift_);
    return EstimateStatus::Ok;
  }

  // Forgets the estimate (the next update starts it at [y; 0]) and the last input.
  void reset() noexcept {
    started_ = false;
    prior_.setZero();
    posterior_.setZero();
    last_input_.setZero();
    x_shift_.setZero();
    u_shift_.setZero();
  }

  // The input the plant received since the last update (its prediction uses it).
  void set_last_input(const Input& u) noexcept { last_input_ = u; }
  [[nodiscard]] const Input& last_input() const noexcept { return last_input_; }

  // x^(k|k), d^(k|k), the deviation x^ - x_d and the target shift of the last update.
  [[nodiscard]] auto state_estimate() const noexcept { return posterior_.template head<NX>(); }
  [[nodiscard]] auto disturbance_estimate() const noexcept { return posterior_.template tail<ND>(); }
  [[nodiscard]] auto deviation() const noexcept { return posterior_.template head<NX>() - x_shift_; }
  [[nodiscard]] const State& state_shift() const noexcept { return x_shift_; }
  [[nodiscard]] const Input& input_shift() const noexcept { return u_shift_; }

  [[nodiscard]] const Kalman& kalman() const noexcept { return kalman_; }
  [[nodiscard]] const Target& target() const noexcept { return target_; }

 private:
  Kalman kalman_;
  Target target_;
  bool started_ = false;
  AugmentedState prior_ = AugmentedState::Zero();
  AugmentedState posterior_ = AugmentedState::Zero();
  Input last_input_ = Input::Zero();
  State x_shift_ = State::Zero();
  Input u_shift_ = Input::Zero();
};

}  // namespace rlmpc
