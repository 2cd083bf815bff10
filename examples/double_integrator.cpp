// double_integrator: rlmpc on a second, simpler plant, to show that nothing is tied to the
// pendulum. A cart on a rail (position p, velocity v, input a = acceleration):
//   p' = v,  v' = a,   |a| <= 2 m/s^2 (hard),  |v| <= 1 m/s (soft, one slack)
// tracks a square wave of position with the same templates the QUBE uses: the continuous model,
// its exact ZOH discretization, the condensed MPC, DRMPC and the closed-loop evaluator.
// docs/new-plant.md walks through this file.
//
//   ./double_integrator           5 s, prints J_ac and the constraint figures of MPC and DRMPC
#include <cmath>
#include <cstdio>

#include <rlmpc/eval/closed_loop.hpp>
#include <rlmpc/model/lti_model.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/drmpc.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/reference/reference_signal.hpp>

#include "cli.hpp"

namespace {

constexpr int kStates = 2;     // [p, v]
constexpr int kInputs = 1;     // a
constexpr int kHorizon = 40;   // N: 0.8 s at Ts = 0.02 s
constexpr int kFactor = 10;    // DRMPC keeps N / 10 + 1 = 5 reference points
constexpr double kSampleTime = 0.02;

using Controller = rlmpc::Mpc<kStates, kInputs, kHorizon, double>;
using Downsampled = rlmpc::Drmpc<kStates, kInputs, kHorizon, kFactor, double>;

// 1. The plant: a continuous LTI model, discretized exactly.
rlmpc::DiscreteLtiModel<kStates, kInputs, double> cart_model() {
  rlmpc::ContinuousLtiModel<kStates, kInputs, double> continuous;
  continuous.A << 0, 1,
                  0, 0;
  continuous.B << 0, 1;
  return rlmpc::discretize_zoh(continuous, kSampleTime);
}

// 2. The controller's settings: weights, bounds, soft state constraint on v.
Controller::Settings cart_settings() {
  Controller::Settings s;
  s.state_weight = Eigen::Vector2d(10.0, 0.0).asDiagonal();  // track p; v is free
  s.input_weight(0, 0) = 0.1;
  s.input_lower(0) = -2.0;
  s.input_upper(0) = 2.0;
  s.constrained_states = {1};  // v
  s.state_lower(0) = -1.0;
  s.state_upper(0) = 1.0;
  return s;
}

template <typename Policy>
void run(const char* name, Policy& policy, const rlmpc::DiscreteLtiModel<2, 1, double>& plant) {
  // 3. The evaluator: 5 s closed loop, J_ac over the whole run with the cart's own weights.
  rlmpc::ClosedLoopSettings<double> settings;
  settings.sample_time = kSampleTime;
  settings.steps = 250;
  settings.cost_window_start = 0.0;
  settings.cost_window_end = 5.0;
  settings.weights = {10.0, 0.0, 0.1, /*tracked_state=*/0, /*regulated_state=*/1};
  rlmpc::ClosedLoopSimulator<kStates, kInputs, double> simulator(settings);
  const rlmpc::SquareReference<double> reference{.amplitude = 0.5, .period = 2.5};
  const auto result = simulator.run(plant, policy, reference, Eigen::Vector2d::Zero());

  double max_speed = 0.0;
  for (int k = 0; k <= result.steps; ++k) {
    max_speed = std::max(max_speed, std::abs(simulator.log().state(1, k)));
  }
  std::printf("%-6s J_ac = %.5f   max |a| = %.3f m/s^2 (bound 2)   max |v| = %.3f m/s (soft bound 1)"
              "   failed steps = %d\n",
              name, result.average_cost, result.max_abs_input, max_speed, result.failed_steps);
}

int compare() {
  const auto plant = cart_model();
  std::printf("double integrator (cart), Ts = %.2f s, N = %d, square wave of amplitude 0.5 m\n",
              kSampleTime, kHorizon);
  Controller mpc(plant, cart_settings());
  Downsampled drmpc(plant, cart_settings());
  run("MPC", mpc, plant);
  run("DRMPC", drmpc, plant);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("rlmpc on a second plant, a cart on a rail (double integrator): MPC and DRMPC track a "
               "square wave of position for 5 s (docs/new-plant.md). No flags.",
               "double_integrator");
  rlmpc_examples::configure(app);
  return rlmpc_examples::run(app, argc, argv, compare);
}
