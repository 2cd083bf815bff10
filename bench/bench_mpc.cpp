// Per-control-step latency of the paper's MPC and DRMPC (N = 50, Ts = 0.01 s, |u| <= 12 V, soft
// |x1| <= 2 rad) over full closed loops of the scenarios of issue 3 (bench/mpc_scenarios.hpp:
// S1 sin t, S2 1.4 sin t, S3 square +-1.9 period 2 s, S4 0.5 sin t with alpha_dot kicks), cold
// first steps (*ColdSteps: every state of the S1/S3/S4 closed loops solved right after reset();
// ColdSolveAtSquareJump: one such state, repeated), and construction (condensing and the
// solver's set-up).
//
// Each scenario is recorded once in closed loop and replayed (controller reset per pass, every
// step() timed on its own with a steady clock; manual time = the pass). Counters
// (mpc_scenarios.hpp step_counters): median, p99 and max of the per-step time [us] over all
// passes, and each as a multiple of that step's FLOP floor at this process's double FMA peak
// (x_floor_*; flop_count.hpp has the counts); the same for the steps that call the solver
// (solver_*), the time per working-set change (per_change_us, its floor multiple, and the
// fitted marginal cost per_change_slope_us); each step's own time (its fastest pass: the replays
// repeat the same work, so a preemption, which enters max_us, does not enter these unless it hits
// the step in every pass): own_median_us, own_p99_us, own_max_us and their ratios, also for the
// solver steps (solver_own_*); mean and max QP iterations, the share of steps with active state
// rows / input bounds; FLOP and peak_share of the whole pass.
//
//   ./bench_mpc --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <rlmpc/mpc/drmpc.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>

#include "flop_count.hpp"
#include "mpc_scenarios.hpp"

namespace {

using rlmpc_bench::Scenario;
constexpr int kN = rlmpc::kQubePaperHorizon;
constexpr int kSteps = rlmpc_bench::kScenarioSteps;
using PaperMpc = rlmpc::Mpc<4, 1, kN>;
using PaperDrmpc = rlmpc::Drmpc<4, 1, kN, 10>;

// The worst case by construction (docs/qp.md "Worst case") next to what was measured: the
// solver's cap on working-set changes (cap), the most changes one solve can make (bound_changes
// = cap + 2 NV), its FLOP bound (bound_MFLOP, ActiveSetSolver::max_solve_flops) and that at this
// process's FMA peak (bound_us_at_peak); bound_us_at_measured_change = bound_changes x the
// measured time per working-set change (per_change_us), the bound at the rate this run saw.
// Compare with max_us and iter_max.
template <typename MpcT>
void worst_case_counters(benchmark::State& state, const MpcT& mpc, double peak_gflops) {
  const auto& solver = mpc.solver();
  state.counters["cap"] = solver.iteration_cap();
  state.counters["bound_changes"] = solver.max_changes();
  state.counters["bound_MFLOP"] = solver.max_solve_flops() * 1e-6;
  state.counters["bound_us_at_peak"] = solver.max_solve_flops() / (peak_gflops * 1e3);
  const auto per_change = state.counters.find("per_change_us");
  if (per_change != state.counters.end()) {
    state.counters["bound_us_at_measured_change"] = solver.max_changes() * per_change->second.value;
  }
}

// cold: reset() before every step, so every state of the closed loop is solved as a first step
// after construction or reset (no warm start): the distribution of cold first steps.
template <typename Controller>
void replay(benchmark::State& state, Scenario s, bool cold = false, int cap = 0) {
  const double peak = rlmpc_bench::peak_gflops<double>();
  auto settings = rlmpc::qube_paper_mpc_settings<double>();
  settings.max_iterations = cap;  // 0: the solver's automatic cap
  auto controller = std::make_unique<Controller>(rlmpc_bench::paper_model<double>(), settings);
  const auto states = rlmpc_bench::record_scenario(*controller, s);
  std::vector<rlmpc_bench::StepSample> samples;
  samples.reserve(static_cast<std::size_t>(kSteps) * 64);
  long iterations = 0;
  int max_iterations = 0;
  long with_rows = 0;
  long at_input_bound = 0;
  int max_rows = 0;
  long steps = 0;
  long capped = 0;
  double flops = 0.0;
  typename Controller::ReferenceWindow w;
  for (auto _ : state) {
    controller->reset();
    double pass = 0.0;
    for (int k = 0; k < kSteps; ++k) {
      rlmpc_bench::fill_scenario_window(s, k, w);
      if (cold) controller->reset();
      const auto step = rlmpc_bench::timed_step(*controller, states[static_cast<std::size_t>(k)], w);
      pass += step.us;
      flops += step.flops;
      if (samples.size() < samples.capacity()) samples.push_back(step);
      iterations += step.iterations;
      max_iterations = std::max(max_iterations, step.iterations);
      with_rows += step.rows > 0;
      max_rows = std::max(max_rows, step.rows);
      at_input_bound += std::abs(step.u0) >= 12.0 - 1e-9;
      capped += step.capped;
      ++steps;
    }
    state.SetIterationTime(pass * 1e-6);
  }
  const bool floors = rlmpc_bench::IsMpc<Controller>::value;
  rlmpc_bench::step_counters(state, std::move(samples), peak, true, "", kSteps);
  if (floors) {
    rlmpc_bench::flop_counters(state, flops / static_cast<double>(state.iterations()), peak);
  }
  if constexpr (rlmpc_bench::IsMpc<Controller>::value) worst_case_counters(state, *controller, peak);
  state.counters["iter_mean"] = static_cast<double>(iterations) / static_cast<double>(steps);
  state.counters["iter_max"] = max_iterations;
  state.counters["rows_share"] = static_cast<double>(with_rows) / static_cast<double>(steps);
  state.counters["rows_max"] = max_rows;
  state.counters["capped_share"] = static_cast<double>(capped) / static_cast<double>(steps);
  state.counters["ubound_share"] = static_cast<double>(at_input_bound) / static_cast<double>(steps);
  state.SetItemsProcessed(steps);
}

void BM_MpcSine(benchmark::State& s) { replay<PaperMpc>(s, Scenario::Sine); }
void BM_MpcSine14(benchmark::State& s) { replay<PaperMpc>(s, Scenario::Sine14); }
void BM_MpcSquare(benchmark::State& s) { replay<PaperMpc>(s, Scenario::Square); }
void BM_MpcKickedSine(benchmark::State& s) { replay<PaperMpc>(s, Scenario::KickedSine); }
void BM_DrmpcSine(benchmark::State& s) { replay<PaperDrmpc>(s, Scenario::Sine); }
void BM_DrmpcSine14(benchmark::State& s) { replay<PaperDrmpc>(s, Scenario::Sine14); }
void BM_DrmpcSquare(benchmark::State& s) { replay<PaperDrmpc>(s, Scenario::Square); }
void BM_DrmpcKickedSine(benchmark::State& s) { replay<PaperDrmpc>(s, Scenario::KickedSine); }
void BM_MpcSineColdSteps(benchmark::State& s) { replay<PaperMpc>(s, Scenario::Sine, true); }
void BM_MpcSquareColdSteps(benchmark::State& s) { replay<PaperMpc>(s, Scenario::Square, true); }
void BM_MpcKickedSineColdSteps(benchmark::State& s) { replay<PaperMpc>(s, Scenario::KickedSine, true); }
// Cold S4 steps with the cap at 8 changes: the capped steps return IterationLimit with a feasible
// plan (capped_share) and the step time stays within the bound of a cap of 8.
void BM_MpcKickedSineColdStepsCap8(benchmark::State& s) { replay<PaperMpc>(s, Scenario::KickedSine, true, 8); }
BENCHMARK(BM_MpcSine)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcSine14)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcSquare)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcKickedSine)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcSineColdSteps)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcSquareColdSteps)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcKickedSineColdSteps)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcKickedSineColdStepsCap8)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DrmpcSine)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DrmpcSine14)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DrmpcSquare)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DrmpcKickedSine)->UseManualTime()->Unit(benchmark::kMillisecond);

// Condensing + H factorization + the solver's Gram matrix, i.e. everything done once.
void BM_MpcConstruction(benchmark::State& state) {
  const auto settings = rlmpc::qube_paper_mpc_settings<double>();
  for (auto _ : state) {
    auto mpc = std::make_unique<PaperMpc>(rlmpc_bench::paper_model<double>(), settings);
    benchmark::DoNotOptimize(mpc.get());
  }
}
BENCHMARK(BM_MpcConstruction)->Unit(benchmark::kMicrosecond);

// The cold first step (no warm start: right after construction or reset()) at the square wave's
// jump, where state rows are active: every iteration resets and times one step; the same
// counters as the replays (manual time = the step).
void BM_MpcColdSolveAtSquareJump(benchmark::State& state) {
  const double peak = rlmpc_bench::peak_gflops<double>();
  auto mpc = std::make_unique<PaperMpc>(rlmpc_bench::paper_model<double>(), rlmpc::qube_paper_mpc_settings<double>());
  const auto states = rlmpc_bench::record_scenario(*mpc, Scenario::Square);
  const int k = 190;  // 0.1 s before the first jump of the reference (t = 1 s)
  PaperMpc::ReferenceWindow w;
  rlmpc_bench::fill_scenario_window(Scenario::Square, k, w);
  std::vector<rlmpc_bench::StepSample> samples;
  samples.reserve(1 << 16);
  rlmpc_bench::StepSample last;
  for (auto _ : state) {
    mpc->reset();
    last = rlmpc_bench::timed_step(*mpc, states[k], w);
    if (samples.size() < samples.capacity()) samples.push_back(last);
    state.SetIterationTime(last.us * 1e-6);
  }
  rlmpc_bench::step_counters(state, std::move(samples), peak, true);
  rlmpc_bench::flop_counters(state, last.flops, peak);
  state.counters["qp_iterations"] = last.iterations;  // not "iterations": JSON has that key
  worst_case_counters(state, *mpc, peak);
  state.counters["active_rows"] = last.rows;
}
BENCHMARK(BM_MpcColdSolveAtSquareJump)->UseManualTime()->Unit(benchmark::kMicrosecond);

// This process's double FMA peak (the one the floors above use is measured the same way).
BENCHMARK(rlmpc_bench::BM_FmaPeak<double>)->Name("Calibration/FmaPeak/double");
BENCHMARK(rlmpc_bench::BM_StreamPeak)->Name("Calibration/StreamPeak");

}  // namespace
