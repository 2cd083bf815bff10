// Evaluation of a policy on the (simulated) lab plant, the paper's Table III measure: a fresh
// plant from x = 0 tracks A sin(t + phase) for 14 s at Ts = 0.01 s, the policy sees only the
// encoder-based estimate (io/state_estimator.hpp), the voltage is clamped to +-15 V (0 V when the
// policy fails or returns NaN), and J_ac is averaged over 7-14 s on the TRUE state
// (eval/average_cost.hpp). The 7-14 s trajectory can be logged (eval/csv_log.hpp writes it).
//
// In control/, not eval/: it runs io/'s simulated plant and control/'s RL policies, and eval/
// (layer 3) may include neither (docs/architecture.md, "Layers").
//
//   double j = evaluate_on_lab(network_actor(policy), 1.0, nullptr);        // any act(x, t, ref)
//   double j = evaluate_rl_actor(RlmpcArchitecture::RlPlusMpc, nnmpc, actor, 1.0, &log);
//   double j = evaluate_mpc_on_lab(*mpc, 1.0, nullptr);   // Mpc, OffsetFreeMpc: act(x, window)
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>

#include <Eigen/Core>

#include "rlmpc/control/rl_plus_mpc.hpp"
#include "rlmpc/control/rlmpc_trainer.hpp"
#include "rlmpc/control/warm_start_rl.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/eval/average_cost.hpp"
#include "rlmpc/eval/closed_loop.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/io/state_estimator.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {

inline constexpr double kLabSampleTime = 0.01;  // [s]
inline constexpr int kLabEvaluationSteps = 1400;  // 14 s
inline constexpr double kLabCostFrom = 7.0;       // J_ac over [7, 14] s
inline constexpr double kLabCostTo = 14.0;
inline constexpr double kLabVoltageLimit = 15.0;  // [V]

using LabLog = ClosedLoopLog<4, 1, double>;
using LabAction = PolicyAction<double, 1>;

// Runs `act(x_estimated, t, ref) -> LabAction` on a fresh plant of `plant` settings (default: the
// lab profile) for 14 s from x = 0 on A sin(t + phase); returns J_ac over 7-14 s on the true
// state; fills `log` (7-14 s) if given.
template <typename Act>
double evaluate_on_lab(Act&& act, double amplitude, LabLog* log, double phase = 0.0,
                       const SimulatedQubeSettings<double>& plant_settings = lab_profile<double>()) {
  using Plant = SimulatedQube<double>;
  constexpr double ts = kLabSampleTime;
  Plant plant(plant_settings);
  plant.reset(Plant::State::Zero());
  StateEstimator<double> estimator;
  estimator.reset(plant.read());
  AverageCost<double> cost(kLabCostFrom, kLabCostTo, ts);
  const SineReference<double> ref{amplitude, 1.0, phase, 0.0};
  if (log != nullptr) {
    log->reserve(kLabEvaluationSteps);
    log->steps = 0;
  }
  for (int k = 0; k < kLabEvaluationSteps; ++k) {
    const double t = k * ts;
    const Eigen::Vector4d x = estimator.update(plant.read());
    const LabAction action = act(x, t, ref);
    double u = action.u(0);
    if (!std::isfinite(u)) u = 0.0;
    u = std::clamp(u, -kLabVoltageLimit, kLabVoltageLimit);
    const Eigen::Vector4d truth = plant.true_state();
    cost.add(t, truth, Eigen::Matrix<double, 1, 1>(u), ref.value(t));
    if (log != nullptr && t >= kLabCostFrom - ts / 2) {
      const int i = log->steps++;
      log->time(i) = t;
      log->state.col(i) = truth;
      log->input(0, i) = u;
      log->reference(i) = ref.value(t);
      log->status[static_cast<std::size_t>(i)] = action.status;
    }
    plant.step(u);
  }
  return cost.value();
}

// J_ac of an MPC-like controller with act(x, window), reset() and set_last_input(u) (Mpc,
// OffsetFreeMpc): reset, then the window of the next N + 1 samples of the reference every step;
// an iteration-capped solve is still used, any other failure gives 0 V, and the controller is
// told the input applied (its rate terms and estimator use it). The window is on the heap
// (N = 50: 1.6 KiB).
template <typename Controller>
double evaluate_mpc_on_lab(Controller& mpc, double amplitude, LabLog* log,
                           const SimulatedQubeSettings<double>& plant = lab_profile<double>()) {
  mpc.reset();
  auto window = std::make_unique<typename Controller::ReferenceWindow>();
  return evaluate_on_lab(
      [&](const Eigen::Vector4d& x, double t, const SineReference<double>& ref) {
        fill_horizon_window(ref, t, kLabSampleTime, *window);
        LabAction act = mpc.act(x, *window);
        if (act.status != PolicyStatus::Ok && act.status != PolicyStatus::IterationLimit) act.u.setZero();
        mpc.set_last_input(act.u);
        return act;
      },
      amplitude, log, 0.0, plant);
}

// J_ac of a policy with act_from_points(x, points), reset() and set_last_input(u) (the
// offset-free NNMPC, control/offset_free_nnmpc.hpp): the 6 reference points 0.1 s apart, the
// policy told the input applied (0 V after a failure).
template <typename Policy>
double evaluate_points_policy_on_lab(Policy& policy, double amplitude, LabLog* log,
                                     const SimulatedQubeSettings<double>& plant = lab_profile<double>()) {
  policy.reset();
  return evaluate_on_lab(
      [&](const Eigen::Vector4d& x, double t, const SineReference<double>& ref) {
        typename Policy::Points points;
        for (int j = 0; j < 6; ++j) points(j) = static_cast<typename Policy::Points::Scalar>(ref.value(t + j * 10 * kLabSampleTime));
        LabAction act = policy.act_from_points(x, points);
        if (act.status != PolicyStatus::Ok) act.u.setZero();
        policy.set_last_input(act.u);
        return act;
      },
      amplitude, log, 0.0, plant);
}

// J_ac of RL + MPC on a model-based base (control/rl_base_input.hpp's MpcBaseInput):
// u = sat_15(u_base + actor(s)), u_base the controller's (0 V if it fails, an iteration-capped
// solve used), s = [x, the 6 reference points]; the controller is told the applied sum.
template <typename Net, typename Controller>
double evaluate_rl_on_mpc(const Net& actor, Controller& base, double amplitude, LabLog* log, double phase = 0.0,
                          const SimulatedQubeSettings<double>& plant = lab_profile<double>()) {
  using Scalar = typename Net::ScalarType;
  base.reset();
  auto window = std::make_unique<typename Controller::ReferenceWindow>();
  return evaluate_on_lab(
      [&](const Eigen::Vector4d& x, double t, const SineReference<double>& ref) {
        fill_horizon_window(ref, t, kLabSampleTime, *window);
        const auto b = base.act(x, *window);
        const double u_base = b.status == PolicyStatus::Ok || b.status == PolicyStatus::IterationLimit ? b.u(0) : 0.0;
        typename Net::Input s;
        s.template head<4>() = x.cast<Scalar>();
        for (int j = 0; j < 6; ++j) s(4 + j) = static_cast<Scalar>(ref.value(t + j * 10 * kLabSampleTime));
        LabAction act;
        const double sum = u_base + static_cast<double>(actor.forward(s)(0));
        if (!std::isfinite(sum)) {
          act.status = PolicyStatus::InvalidInput;  // 0 V
        } else {
          act.u(0) = std::clamp(sum, -kLabVoltageLimit, kLabVoltageLimit);
        }
        base.set_last_input(act.u);
        return act;
      },
      amplitude, log, phase, plant);
}

// A float network policy on [x, C] (WarmStartRl, RlPlusMpc: act_from_points) as an act() of
// evaluate_on_lab: C the 6 reference points 0.1 s apart, from the double estimate.
template <typename PolicyT>
auto network_actor(PolicyT& policy) {
  return [&policy](const Eigen::Vector4d& x, double t, const SineReference<double>& ref) {
    Eigen::Matrix<float, 6, 1> points;
    for (int j = 0; j < 6; ++j) points(j) = static_cast<float>(ref.value(t + j * 10 * kLabSampleTime));
    const auto a = policy.act_from_points(x.cast<float>(), points);
    LabAction action;
    action.status = a.status;
    if (a.status == PolicyStatus::Ok) action.u(0) = static_cast<double>(a.u(0));
    return action;
  };
}

// J_ac of a trained actor in its architecture: u = actor(s) (Warm Start RL) or
// u = sat(nnmpc(s) + actor(s)) (RL + MPC).
template <typename Net>
double evaluate_rl_actor(RlmpcArchitecture arch, const Net& nnmpc, const Net& actor, double amplitude, LabLog* log,
                         double phase = 0.0, const SimulatedQubeSettings<double>& plant = lab_profile<double>()) {
  if (arch == RlmpcArchitecture::WarmStartRl) {
    WarmStartRl<Net> policy(actor);
    return evaluate_on_lab(network_actor(policy), amplitude, log, phase, plant);
  }
  RlPlusMpc<Net, Net> policy(nnmpc, actor);
  return evaluate_on_lab(network_actor(policy), amplitude, log, phase, plant);
}

// J_ac of the NNMPC itself (u = network(s)).
template <typename Net>
double evaluate_nnmpc(const Net& nnmpc, double amplitude, LabLog* log,
                      const SimulatedQubeSettings<double>& plant = lab_profile<double>()) {
  WarmStartRl<Net> policy(nnmpc);
  return evaluate_on_lab(network_actor(policy), amplitude, log, 0.0, plant);
}

}  // namespace rlmpc
