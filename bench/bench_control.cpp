// The Table IV analog ("RLMPC Runtime Analysis"): the per control step cost of MPC (condensed QP,
// N = 50, warm-started, double and float) with its two kinds of step shown apart: the fast path
// (the unconstrained plan is feasible, no QP solve) and the constrained step (the QP solver is
// called), both from the S3 closed loop (square +-1.9, bench/mpc_scenarios.hpp), with median,
// p99 and max; NNMPC (one 10-128-1 forward pass), Warm Start RL (the actor) and RL + MPC
// (NNMPC + actor, saturated), float, each with the downsampling of the reference window
// included; plus one DDPG update (batch 64 and 128; critic 2x128 and 1x128) and one whole RLMPC
// trainer step (estimator, supervisor, explore, observe, update, plant).
//
// Next to each time: its FLOP count ("FLOP", flop_count.hpp, from the network and problem sizes)
// and its share of this process's FMA peak ("peak_share", fma_peak.hpp; float peak for float
// code, double for double), so that the figures compare across machines.
//
// Latency: every input depends on the previous output (x(0) += 1e-6 u), so the calls cannot
// overlap. Throughput: independent inputs.
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include <rlmpc/control/lqr_network.hpp>
#include <rlmpc/control/rl_plus_mpc.hpp>
#include <rlmpc/control/rlmpc_trainer.hpp>
#include <rlmpc/control/warm_start_rl.hpp>
#include <rlmpc/io/lab_profile.hpp>
#include <rlmpc/io/simulated_qube.hpp>
#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/reference/horizon_window.hpp>
#include <rlmpc/rl/ddpg.hpp>

#include "ddpg_fixture.hpp"
#include "flop_count.hpp"
#include "fma_peak.hpp"
#include "mpc_scenarios.hpp"

namespace {

using Net = rlmpc::DdpgActor<float, 10>;  // the NNMPC's and the actor's 10-128-1 network
using Critic2 = rlmpc::DdpgCritic<float, 10>;
using Critic1 = rlmpc::DdpgCriticOneHidden<float, 10>;

Net make_net(std::uint64_t seed, float bound) {
  Net n;
  n.initialize(seed, rlmpc::Initialization::PerActivation);
  n.weights<1>() *= 0.1f;  // outputs in the working range of tanh, as a trained network
  n.output_scale().setConstant(bound);
  return n;
}

template <typename Scalar>
Eigen::Matrix<Scalar, 4, 51> sine_window() {
  Eigen::Matrix<Scalar, 4, 51> w;
  rlmpc::fill_horizon_window(rlmpc::SineReference<Scalar>{}, Scalar(0.3), Scalar(0.01), w);
  return w;
}

template <typename PolicyT, typename Scalar>
void run_latency(benchmark::State& state, PolicyT& policy) {
  const Eigen::Matrix<Scalar, 4, 51> window = sine_window<Scalar>();
  Eigen::Matrix<Scalar, 4, 1> x(Scalar(0.1), Scalar(0.02), Scalar(-0.1), Scalar(0.05));
  for (auto _ : state) {
    const auto a = policy.act(x, window);
    x(0) += Scalar(1e-6) * a.u(0);  // the next call depends on this one
    benchmark::DoNotOptimize(x);
  }
}

template <typename PolicyT, typename Scalar>
void run_throughput(benchmark::State& state, PolicyT& policy) {
  const Eigen::Matrix<Scalar, 4, 51> window = sine_window<Scalar>();
  Eigen::Matrix<Scalar, 4, 1> x(Scalar(0.1), Scalar(0.02), Scalar(-0.1), Scalar(0.05));
  for (auto _ : state) {
    x(0) += Scalar(1e-7);
    auto a = policy.act(x, window);
    benchmark::DoNotOptimize(a);
  }
}

// The paper's MPC over the S3 closed loop (mpc_scenarios.hpp), every step timed on its own; only
// the steps of one kind count: the fast path (Solver = false: the unconstrained plan was feasible,
// 0 QP iterations) or the constrained steps (Solver = true: the QP solver was called). Manual
// time per iteration = the time of those steps in one 1000-step pass (items_per_second: those
// steps per second; a sum rather than a mean keeps --benchmark_min_time=0.001 runs to a few
// passes); counters median_us, p99_us, max_us (and x_floor_*: each step over its own FLOP floor)
// of those steps over all passes, their share of the pass (steps_share), mean QP iterations
// (iter_mean), FLOP (mean per step) and peak_share (those steps' FLOP / their time / peak).
// Read the per-step figures from the counters, not from the Time column.
template <typename Scalar, bool Solver>
void BM_Mpc(benchmark::State& state) {
  using PaperMpc = rlmpc::Mpc<4, 1, 50, Scalar>;
  const double peak = rlmpc_bench::peak_gflops<Scalar>();
  auto mpc = std::make_unique<PaperMpc>(rlmpc_bench::paper_model<Scalar>(), rlmpc::qube_paper_mpc_settings<Scalar>());
  const auto scenario = rlmpc_bench::Scenario::Square;
  const auto states = rlmpc_bench::record_scenario(*mpc, scenario);
  std::vector<rlmpc_bench::StepSample> samples;
  samples.reserve(static_cast<std::size_t>(rlmpc_bench::kScenarioSteps) * 64);
  typename PaperMpc::ReferenceWindow w;
  double flops = 0.0;
  long selected = 0;
  long steps = 0;
  long iterations = 0;
  for (auto _ : state) {
    mpc->reset();
    double time = 0.0;
    long count = 0;
    for (int k = 0; k < rlmpc_bench::kScenarioSteps; ++k) {
      rlmpc_bench::fill_scenario_window(scenario, k, w);
      const auto step = rlmpc_bench::timed_step(*mpc, states[static_cast<std::size_t>(k)], w);
      ++steps;
      if (step.solver != Solver) continue;
      time += step.us;
      flops += step.flops;
      iterations += step.iterations;
      ++count;
      if (samples.size() < samples.capacity()) samples.push_back(step);
    }
    if (count == 0) {
      state.SkipWithError("no step of this kind in the closed loop");
      return;
    }
    selected += count;
    state.SetIterationTime(time * 1e-6);
  }
  rlmpc_bench::step_counters(state, std::move(samples), peak, false);
  rlmpc_bench::flop_counters(state, flops / static_cast<double>(state.iterations()), peak);
  state.counters["FLOP"] = flops / static_cast<double>(selected);  // per step (the rate used the pass)
  state.SetItemsProcessed(selected);
  state.counters["steps_share"] = static_cast<double>(selected) / static_cast<double>(steps);
  state.counters["iter_mean"] = static_cast<double>(iterations) / static_cast<double>(selected);
}
BENCHMARK(BM_Mpc<double, false>)->Name("TableIV/MPC/fast_path/double")->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Mpc<double, true>)->Name("TableIV/MPC/constrained/double")->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Mpc<float, false>)->Name("TableIV/MPC/fast_path/float")->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Mpc<float, true>)->Name("TableIV/MPC/constrained/float")->UseManualTime()->Unit(benchmark::kMicrosecond);

void BM_NnmpcLatency(benchmark::State& state) {
  rlmpc::WarmStartRl<Net> nnmpc(make_net(1, 12.0f));  // u = network([x, C]): the NNMPC
  const double peak = rlmpc_bench::peak_gflops<float>();
  run_latency<decltype(nnmpc), float>(state, nnmpc);
  rlmpc_bench::flop_counters(state, rlmpc_bench::forward_flops<Net>(), peak);
}
BENCHMARK(BM_NnmpcLatency)->Name("TableIV/NNMPC/latency");

void BM_WarmStartLatency(benchmark::State& state) {
  rlmpc::WarmStartRl<Net> policy(make_net(2, 15.0f));
  const double peak = rlmpc_bench::peak_gflops<float>();
  run_latency<decltype(policy), float>(state, policy);
  rlmpc_bench::flop_counters(state, rlmpc_bench::forward_flops<Net>(), peak);
}
BENCHMARK(BM_WarmStartLatency)->Name("TableIV/WarmStartRL/latency");

void BM_WarmStartThroughput(benchmark::State& state) {
  rlmpc::WarmStartRl<Net> policy(make_net(2, 15.0f));
  const double peak = rlmpc_bench::peak_gflops<float>();
  run_throughput<decltype(policy), float>(state, policy);
  rlmpc_bench::flop_counters(state, rlmpc_bench::forward_flops<Net>(), peak);
}
BENCHMARK(BM_WarmStartThroughput)->Name("TableIV/WarmStartRL/throughput");

void BM_RlPlusMpcLatency(benchmark::State& state) {
  rlmpc::RlPlusMpc<Net, Net> policy(make_net(1, 12.0f), make_net(3, 3.0f));
  const double peak = rlmpc_bench::peak_gflops<float>();
  run_latency<decltype(policy), float>(state, policy);
  rlmpc_bench::flop_counters(state, 2 * rlmpc_bench::forward_flops<Net>(), peak);
}
BENCHMARK(BM_RlPlusMpcLatency)->Name("TableIV/RLplusMPC/latency");

void BM_RlPlusMpcThroughput(benchmark::State& state) {
  rlmpc::RlPlusMpc<Net, Net> policy(make_net(1, 12.0f), make_net(3, 3.0f));
  const double peak = rlmpc_bench::peak_gflops<float>();
  run_throughput<decltype(policy), float>(state, policy);
  rlmpc_bench::flop_counters(state, 2 * rlmpc_bench::forward_flops<Net>(), peak);
}
BENCHMARK(BM_RlPlusMpcThroughput)->Name("TableIV/RLplusMPC/throughput");

void BM_RlPlusMpcDoubleLatency(benchmark::State& state) {
  using NetD = rlmpc::DdpgActor<double, 10>;
  NetD a, b;
  a.initialize(1, rlmpc::Initialization::PerActivation);
  a.weights<1>() *= 0.1;
  a.output_scale().setConstant(12.0);
  b.initialize(3, rlmpc::Initialization::PerActivation);
  b.weights<1>() *= 0.1;
  b.output_scale().setConstant(3.0);
  rlmpc::RlPlusMpc<NetD, NetD> policy(a, b);
  const double peak = rlmpc_bench::peak_gflops<double>();
  run_latency<decltype(policy), double>(state, policy);
  rlmpc_bench::flop_counters(state, 2 * rlmpc_bench::forward_flops<NetD>(), peak);
}
BENCHMARK(BM_RlPlusMpcDoubleLatency)->Name("TableIV/RLplusMPC/double_latency");

// One DDPG update on a full buffer of transitions (the paper's update within Ts).
template <typename Critic, int Batch>
void BM_DdpgUpdate(benchmark::State& state) {
  const rlmpc::DdpgSettings<float> s = rlmpc_bench::update_benchmark_settings(3.0f);
  auto learner = rlmpc_bench::filled_learner<rlmpc::Ddpg<float, Net, Critic, 1 << 16, Batch>>(s, 1 << 16, 0.5);
  const double peak = rlmpc_bench::peak_gflops<float>();
  rlmpc_bench::time_updates(state, *learner);
  rlmpc_bench::flop_counters(state, rlmpc_bench::ddpg_update_flops<Net, Critic>(Batch), peak);
}
BENCHMARK(BM_DdpgUpdate<Critic2, 64>)->Name("TableIV/DDPGupdate/critic_2x128/batch_64")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DdpgUpdate<Critic2, 128>)->Name("TableIV/DDPGupdate/critic_2x128/batch_128")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DdpgUpdate<Critic1, 64>)->Name("TableIV/DDPGupdate/critic_1x128/batch_64")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DdpgUpdate<Critic1, 128>)->Name("TableIV/DDPGupdate/critic_1x128/batch_128")->Unit(benchmark::kMicrosecond);

// A whole training step of the example's configuration (RL + MPC on the lab plant, after the
// warm-up): read + estimate + supervisor + explore + observe + one update (batch 64, 2x128
// critic) + RK4 plant step. Recovery steps (no update) are included in the average as in a run.
void BM_TrainerStep(benchmark::State& state) {
  using Learner = rlmpc::Ddpg<float, Net, Critic2, 1 << 16, 64>;
  rlmpc::DdpgSettings<float> s;
  s.action_bound = 3.0f;
  s.warmup_steps = 64;
  s.seed = 1;
  auto learner = std::make_unique<Learner>(s);
  rlmpc::RlmpcTrainerSettings<float> ts;
  // A stabilising NNMPC is needed for the supervisor to train: the LQR law as a network.
  const auto paper = rlmpc::qube_paper_mpc_settings<double>();
  const auto k = rlmpc::discrete_lqr_gain(
      rlmpc::discretize_zoh(rlmpc::QubeServo2<double>().linearized(), rlmpc::kQubePaperSampleTime),
      paper.state_weight, paper.input_weight);
  auto nnmpc = std::make_unique<Net>(rlmpc::lqr_tracking_network<Net>(k, 12.0f));
  auto trainer = std::make_unique<rlmpc::RlmpcTrainer<Learner, Net>>(ts, *nnmpc, *learner);
  auto plant = std::make_unique<rlmpc::SimulatedQube<double>>(rlmpc::lab_profile<double>());
  trainer->begin(*plant);
  for (int k = 0; k < 2000; ++k) trainer->step(*plant);  // past the warm-up
  // The paper's settings (no recovery shield) with an untrained actor can reach the hard range on
  // the lab plant; after a fault the trainer only writes 0 V, which is not a training step. So a
  // fault restarts the run from rest outside the timing (the learner keeps its buffer and
  // networks), and the "faults" counter says how often that happened.
  long faults = 0;
  const double peak = rlmpc_bench::peak_gflops<float>();
  const long updates_before = learner->critic_updates();
  for (auto _ : state) {
    auto r = trainer->step(*plant);
    benchmark::DoNotOptimize(r);
    if (r.decision.fault()) {
      state.PauseTiming();
      ++faults;
      plant->reset(rlmpc::SimulatedQube<double>::State::Zero());
      trainer->begin(*plant);
      state.ResumeTiming();
    }
  }
  state.counters["faults"] = static_cast<double>(faults);
  // The multiply-add work per step: the updates the learner took during the timed steps (recovery
  // steps take none: "update_share" of the steps did), the actor's exploration forward and the
  // NNMPC's forward on every step.
  const double updates = static_cast<double>(learner->critic_updates() - updates_before);
  const double steps = static_cast<double>(state.iterations());
  state.counters["update_share"] = updates / steps;
  const double flops = updates / steps * rlmpc_bench::ddpg_update_flops<Net, Critic2>(64) +
                       2 * rlmpc_bench::forward_flops<Net>();
  rlmpc_bench::flop_counters(state, flops, peak);
}
BENCHMARK(BM_TrainerStep)->Name("RLMPC/trainer_step/plus_lab_batch64")->Unit(benchmark::kMicrosecond);

// This machine's FMA peaks in the same run (fma_peak.hpp), as benchmarks of their own; the
// peak_share counters above use peak_gflops(), measured the same way at the first benchmark.
BENCHMARK(rlmpc_bench::BM_FmaPeak<float>)->Name("Calibration/FmaPeak/float");
BENCHMARK(rlmpc_bench::BM_FmaPeak<double>)->Name("Calibration/FmaPeak/double");

}  // namespace
