// Closed-loop simulation of any Policy (core/policy.hpp) on any Plant (eval/plant.hpp)
// tracking any ReferenceSignal, with the paper's average cost J_ac (equation AverageCost,
// eval/average_cost.hpp) over a chosen window [t_s, t_f]. Paper: "MPC, DRMPC, NNMPC
// Comparison" (Table II).
//
// Step k (t_k = k Ts): fill the horizon window from the signal at t_k, u_k = policy.act(x_k,
// window), record (t_k, x_k, u_k, w_k = f_ref(t_k), status), add l(x_k, u_k, w_k) to J_ac,
// optionally disturb x_k (a kick), then x_{k+1} = plant.next(x_k, u_k). As policy.hpp requires,
// a non-Ok action is not applied: the plant gets 0 instead and the step is counted as failed.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/eval/average_cost.hpp"
#include "rlmpc/eval/plant.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {

template <typename Scalar = double>
struct ClosedLoopSettings {
  Scalar sample_time = Scalar(0.01);  // Ts [s] (paper)
  int steps = 700;                    // samples k = 0..steps-1 (7 s at Ts = 0.01 s)
  Scalar cost_window_start = Scalar(0);  // t_s [s]
  Scalar cost_window_end = Scalar(7);    // t_f [s]
  int tracked_state = 0;                 // row of x (and of the window) following the signal
  StageCostWeights<Scalar> weights{};    // the paper's 5 e^2 + 5 alpha^2 + 0.5 u^2
};

template <typename Scalar = double>
struct ClosedLoopResult {
  Scalar average_cost = Scalar(0);      // J_ac = (sum l_k Ts) / (t_f - t_s)
  Scalar paper_scale_cost = Scalar(0);  // (sum l_k) / (t_f - t_s): Table II's scale, no Ts
  int cost_samples = 0;
  // Whether the run's samples covered the whole cost window (false when the window reaches
  // beyond settings.steps: J_ac is then over the part covered, 0 if none was).
  bool cost_window_covered = false;
  int steps = 0;
  int failed_steps = 0;  // steps whose action was not Ok (0 applied)
  PolicyStatus first_failure = PolicyStatus::Ok;
  Scalar max_abs_input = Scalar(0);
  Scalar max_abs_tracked_state = Scalar(0);
};

// Preallocated trajectory: column k holds sample k; x has one more column (the final state).
template <int NX, int NU, typename Scalar = double>
struct ClosedLoopLog {
  Eigen::Matrix<Scalar, 1, Eigen::Dynamic> time;
  Eigen::Matrix<Scalar, NX, Eigen::Dynamic> state;
  Eigen::Matrix<Scalar, NU, Eigen::Dynamic> input;
  Eigen::Matrix<Scalar, 1, Eigen::Dynamic> reference;  // f_ref(t_k) of the tracked state
  std::vector<PolicyStatus> status;
  int steps = 0;  // samples recorded by the last run

  void reserve(int capacity) {
    time.resize(1, capacity);
    state.resize(NX, capacity + 1);
    input.resize(NU, capacity);
    reference.resize(1, capacity);
    status.resize(static_cast<std::size_t>(capacity));
  }
  [[nodiscard]] int capacity() const { return static_cast<int>(time.cols()); }
};

// No disturbance: the default of ClosedLoopSimulator::run.
struct NoDisturbance {
  template <typename Scalar, typename State>
  void operator()(int /*step*/, Scalar /*t*/, State& /*x*/) const {}
};

template <int NX, int NU, typename Scalar = double>
class ClosedLoopSimulator {
 public:
  using State = Eigen::Matrix<Scalar, NX, 1>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using Log = ClosedLoopLog<NX, NU, Scalar>;

  // Allocates the log for settings.steps samples. Throws std::invalid_argument on steps < 1
  // or above kMaxSteps, a sample time that is not finite and > 0, a cost window that is not
  // finite with t_s < t_f, a tracked state or a weight index out of [0, NX), or weights that
  // are not finite and >= 0 (AverageCost's checks).
  static constexpr int kMaxSteps = 10'000'000;  // the log holds 2 NX + NU + 3 values per step

  explicit ClosedLoopSimulator(const ClosedLoopSettings<Scalar>& settings) : settings_(settings) {
    if (settings.steps < 1 || settings.steps > kMaxSteps) {
      RLMPC_THROW(std::invalid_argument, "ClosedLoopSimulator: steps must lie in [1, 1e7]");
    }
    if (!(settings.sample_time > 0) || !std::isfinite(settings.sample_time)) {
      RLMPC_THROW(std::invalid_argument, "ClosedLoopSimulator: sample time must be finite and positive");
    }
    if (!std::isfinite(settings.cost_window_start) || !std::isfinite(settings.cost_window_end) ||
        !(settings.cost_window_end > settings.cost_window_start)) {
      RLMPC_THROW(std::invalid_argument, "ClosedLoopSimulator: cost window must be finite with t_s < t_f");
    }
    if (settings.tracked_state < 0 || settings.tracked_state >= NX) {
      RLMPC_THROW(std::invalid_argument, "ClosedLoopSimulator: tracked state out of range");
    }
    const StageCostWeights<Scalar>& w = settings.weights;
    if (w.tracked_state < 0 || w.tracked_state >= NX || w.regulated_state < 0 || w.regulated_state >= NX) {
      RLMPC_THROW(std::invalid_argument, "ClosedLoopSimulator: a stage-cost weight index is out of range");
    }
    (void)AverageCost<Scalar>(settings.cost_window_start, settings.cost_window_end,
                              settings.sample_time, settings.weights);  // its checks, at set-up
    log_.reserve(settings.steps);
  }

  [[nodiscard]] const ClosedLoopSettings<Scalar>& settings() const { return settings_; }
  [[nodiscard]] const Log& log() const { return log_; }

  // Runs settings.steps samples from x0 (policy.reset() first). `disturbance(k, t_k, x)` may
  // modify the state before the step's transition (a kick). Allocation-free apart from what
  // the plant and policy do (none for the library's).
  template <typename PlantT, typename PolicyT, typename Signal, typename Disturbance = NoDisturbance>
    requires Plant<PlantT> && Policy<PolicyT> && ReferenceSignal<Signal, Scalar> &&
             (PolicyT::kStates == NX) && (PolicyT::kInputs == NU)
  ClosedLoopResult<Scalar> run(const PlantT& plant, PolicyT& policy, const Signal& signal,
                               const State& x0, Disturbance disturbance = {}) {
    policy.reset();
    AverageCost<Scalar> cost(settings_.cost_window_start, settings_.cost_window_end,
                             settings_.sample_time, settings_.weights);
    typename PolicyT::ReferenceWindow window;
    ClosedLoopResult<Scalar> result;
    State x = x0;
    const Scalar ts = settings_.sample_time;
    for (int k = 0; k < settings_.steps; ++k) {
      const Scalar t = static_cast<Scalar>(k) * ts;
      fill_horizon_window(signal, t, ts, window, settings_.tracked_state);
      const PolicyAction<Scalar, NU> action = policy.act(x, window);
      Input u = action.u;
      if (action.status != PolicyStatus::Ok) {
        u.setZero();
        if (result.failed_steps++ == 0) result.first_failure = action.status;
      }
      const Scalar w = window(settings_.tracked_state, 0);
      log_.time(k) = t;
      log_.state.col(k) = x;
      log_.input.col(k) = u;
      log_.reference(k) = w;
      log_.status[static_cast<std::size_t>(k)] = action.status;
      cost.add(t, x, u, w);
      result.max_abs_input = std::max(result.max_abs_input, u.cwiseAbs().maxCoeff());
      result.max_abs_tracked_state =
          std::max(result.max_abs_tracked_state, std::abs(x(settings_.tracked_state)));
      disturbance(k, t, x);
      x = plant.next(x, u);
    }
    log_.state.col(settings_.steps) = x;
    log_.steps = settings_.steps;
    result.steps = settings_.steps;
    result.average_cost = cost.value();
    result.cost_samples = cost.samples();
    result.cost_window_covered = cost.covered();
    result.paper_scale_cost =
        cost.sum() / (settings_.cost_window_end - settings_.cost_window_start);
    return result;
  }

 private:
  ClosedLoopSettings<Scalar> settings_;
  Log log_;
};

}  // namespace rlmpc
