// double_integrator: rlmpc on a second, simpler plant, to show that nothing is tied to the
// pendulum. A cart on a rail (position p, velocity v, input a = acceleration):
//   p' = v,  v' = a,   |a| <= 2 m/s^2 (hard),  |v| <= 1 m/s (soft, one slack)
// tracks a square wave of position with the same templates the QUBE uses: the continuous model,
// its exact ZOH discretization, the condensed MPC, DRMPC and the closed-loop evaluator; then
// the same MPC runs through the fixed-rate loop that runs the QUBE (io/fixed_rate_loop.hpp),
// on a simulated cart that measures only p (the loop estimates v, enforces |p| < 2 m and
// writes 0 at any stop). docs/new-plant.md walks through this file; docs/io.md, "Another
// plant through FixedRateLoop", through the loop part.
//
//   ./double_integrator           5 s, prints J_ac and the constraint figures of MPC and DRMPC,
//                                 and of MPC through FixedRateLoop
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <rlmpc/eval/closed_loop.hpp>
#include <rlmpc/io/fixed_rate_loop.hpp>
#include <rlmpc/io/simulated_lti_plant.hpp>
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

// 4. The fixed-rate loop: the plant behind PlantIo (position measured, SimulatedClock), the
// loop's plant shape for it, its hard limit and glitch bound, the same J_ac window and weights.
int run_through_loop(Controller& mpc) {
  using Cart = rlmpc::SimulatedLtiPlant<kStates, kInputs, /*NY=*/1, double>;
  using Shape = Cart::Shape;  // MeasuredPositionsShape<1, 1>: x = [p, filtered dp/dt]
  Cart::Settings cart;
  cart.model.A << 0, 1,
                  0, 0;
  cart.model.B << 0, 1;
  Cart plant(cart);

  rlmpc::LoopSettings<double, Shape> settings;
  settings.sample_time = settings.deadline = settings.estimator.sample_time = kSampleTime;
  settings.output_limit(0) = 2.0;     // |p| >= 2 m stops the run (hard)
  settings.max_output_step(0) = 0.2;  // a jump of more than 0.2 m in one sample is a glitch
  settings.voltage_limit = 2.0;       // the command is clamped to |a| <= 2 m/s^2
  settings.cost_window_start = 0.0;
  settings.cost_window_end = 5.0;
  settings.cost_weights = {10.0, 0.0, 0.1, /*tracked_state=*/0, /*regulated_state=*/1};
  rlmpc::FixedRateLoop<Controller, Shape> loop(settings);

  double max_speed = 0.0;
  double max_input = 0.0;
  const rlmpc::SquareReference<double> reference{.amplitude = 0.5, .period = 2.5};
  const auto result = loop.run(plant, mpc, reference, 5.0, [&](const auto& record) {
    max_speed = std::max(max_speed, std::abs(plant.true_state()(1)));
    max_input = std::max(max_input, std::abs(record.voltage));
  });
  std::printf("%-6s J_ac = %.5f   max |a| = %.3f m/s^2 (bound 2)   max |v| = %.3f m/s (soft bound 1)"
              "   stop: %s after %d steps, max |p| = %.3f m (hard limit 2)\n",
              "loop", result.average_cost, max_input, max_speed, rlmpc::to_string(result.reason), result.steps,
              result.max_abs_output(0));
  return result.reason == rlmpc::StopReason::Completed ? 0 : rlmpc_examples::kRunFailed;
}

int compare() {
  const auto plant = cart_model();
  std::printf("double integrator (cart), Ts = %.2f s, N = %d, square wave of amplitude 0.5 m\n",
              kSampleTime, kHorizon);
  Controller mpc(plant, cart_settings());
  Downsampled drmpc(plant, cart_settings());
  run("MPC", mpc, plant);
  run("DRMPC", drmpc, plant);
  std::printf("MPC through FixedRateLoop (p measured, v estimated by the loop's derivative filter):\n");
  return run_through_loop(mpc);
}

}  // namespace

int main(int argc, char** argv) {
  rlmpc_examples::CommandLine cli(
      "rlmpc on a second plant, a cart on a rail (double integrator): MPC and DRMPC track a "
      "square wave of position for 5 s (docs/new-plant.md). No flags.",
      "double_integrator");
  return cli.run(argc, argv, compare);
}
