// hardware_loop: runs a controller through the PlantIo concept against the simulated
// QUBE-Servo 2 in real time (steady_clock + sleep_until, Ts = 10 ms), exactly as it would run
// on the rig, and prints the step timing (compute time read-to-write, start jitter, deadline
// misses), the stop reason and J_ac. The plant has a 50 ms software watchdog.
//
//   ./hardware_loop                          MPC, lab profile, sin(t), 3 s; see --help
//   ./hardware_loop --seconds 14             the paper's evaluation run (J_ac over 7-14 s)
//   ./hardware_loop --policy drmpc --profile nominal --amplitude 1.4
//
// Adding a policy (NNMPC, RL + MPC): construct it in main() next to "mpc" and call
// run_policy() with it; anything satisfying the Policy concept with 4 states and 1 input works.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include <rlmpc/io/fixed_rate_loop.hpp>
#include <rlmpc/io/lab_profile.hpp>
#include <rlmpc/io/loop_clock.hpp>
#include <rlmpc/io/simulated_qube.hpp>
#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/drmpc.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/reference/reference_signal.hpp>

#include "cli.hpp"

namespace {

struct Options {
  double seconds = 3.0;
  std::string policy = "mpc";
  std::string profile = "lab";
  double amplitude = 1.0;
  int max_misses = 10;
  double spin_us = 0.0;
};

// The longest run: real time, with no output until it ends.
constexpr double kMaxSeconds = 600.0;

using RealTimeQube = rlmpc::SimulatedQube<double, rlmpc::SteadyClock>;

template <typename P>
int run_policy(P& policy, const Options& o) {
  using namespace rlmpc;
  const SimulatedQubeSettings<double> profile =
      o.profile == "nominal" ? nominal_profile<double>() : lab_profile<double>();
  RealTimeQube plant(profile, SteadyClock(o.spin_us * 1e-6));

  LoopSettings<double> settings;  // Ts = 10 ms, deadline 10 ms, hard limits 0.5 / 2 rad
  settings.max_deadline_misses = o.max_misses;
  // The paper's window when the run is long enough, else the second half of the run.
  settings.cost_window_start = o.seconds >= 14.0 ? 7.0 : o.seconds / 2;
  settings.cost_window_end = o.seconds >= 14.0 ? 14.0 : o.seconds;
  auto loop = std::make_unique<FixedRateLoop<P>>(settings);

  std::printf("policy %s, %s profile, reference %.2f sin(t), %.1f s in real time (Ts = 10 ms)\n",
              o.policy.c_str(), o.profile.c_str(), o.amplitude, o.seconds);
  const SineReference<double> reference{o.amplitude};
  plant.start_watchdog(std::chrono::milliseconds(50));  // kicked by every write from now on
  const LoopResult<double> r = loop->run(plant, policy, reference, o.seconds);

  std::printf("stop reason          %s", to_string(r.reason));
  if (r.stop_step >= 0) std::printf(" (step %d, policy status %s)", r.stop_step, to_string(r.policy_status));
  std::printf("\nsteps applied        %d\n", r.steps);
  std::printf("compute time         median %.1f us, worst %.1f us (read to write)\n",
              r.timing.compute_median * 1e6, r.timing.compute_max * 1e6);
  std::printf("start jitter         median %.1f us, worst %.1f us\n", r.timing.jitter_median * 1e6,
              r.timing.jitter_max * 1e6);
  std::printf("deadline misses      %d (allowed %d)\n", r.timing.deadline_misses, o.max_misses);
  const bool whole_window = r.steps * settings.sample_time >= settings.cost_window_end - 1e-9;
  std::printf("J_ac %4.1f-%4.1f s     %.4f (measured angles)%s\n", settings.cost_window_start,
              settings.cost_window_end, static_cast<double>(r.average_cost),
              whole_window ? "" : ", INCOMPLETE: the run stopped inside the window");
  std::printf("max |theta|, |alpha| %.3f, %.3f rad (soft limits 1.5, 0.4)\n", r.max_abs_theta, r.max_abs_alpha);
  // A safety stop is a result of the run (exit 1), not a usage error (2).
  return r.reason == StopReason::Completed ? 0 : rlmpc_examples::kRunFailed;
}

int run_loop(const Options& o) {
  using namespace rlmpc;
  // The controllers use the nominal model (Table I), whatever the simulated plant is.
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), kQubePaperSampleTime);
  const auto mpc_settings = qube_paper_mpc_settings<double>();
  if (o.policy == "mpc") {
    auto mpc = std::make_unique<Mpc<4, 1, kQubePaperHorizon, double>>(model, mpc_settings);
    return run_policy(*mpc, o);
  }
  if (o.policy == "drmpc") {
    auto drmpc = std::make_unique<Drmpc<4, 1, kQubePaperHorizon, 10, double>>(model, mpc_settings);
    return run_policy(*drmpc, o);
  }
  throw rlmpc_examples::UsageError("--policy: unknown policy " + o.policy);  // add_choice refuses it first
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  rlmpc_examples::CommandLine cli(
      "Runs a controller through the PlantIo concept against the simulated QUBE-Servo 2 in real "
      "time (Ts = 10 ms, 50 ms watchdog) and prints the step timing, the stop reason and J_ac. "
      "Exit 1 when the loop stopped before the end (the reason is printed).",
      "hardware_loop");
  using rlmpc_examples::closed;
  cli.add_number("--seconds", o.seconds, "run length [s] (14: the paper's 7-14 s J_ac window)",
                 closed(0.01, kMaxSeconds));
  cli.add_choice("--policy", o.policy, {{"mpc", "mpc"}, {"drmpc", "drmpc"}},
                 "controller: the paper's MPC or the downsampled-reference DRMPC");
  cli.add_choice("--profile", o.profile, {{"lab", "lab"}, {"nominal", "nominal"}},
                 "simulated plant: the lab mismatch profile or the nominal model");
  cli.add_number("--amplitude", o.amplitude, "reference A sin(t) [rad] (the arm's soft limit is 1.5)",
                 closed(0.0, 1.5));
  cli.add_number("--max-misses", o.max_misses, "deadline misses tolerated before the safe stop",
                 closed(0, 1000000));
  cli.add_number("--spin-us", o.spin_us, "busy-wait the last US microseconds of each 10 ms period (less jitter)",
                 closed(0.0, 10000.0));
  return cli.run(argc, argv, [&] { return run_loop(o); });
}
