// Per-control-step latency of the paper's MPC and DRMPC (N = 50, Ts = 0.01 s, |u| <= 12 V, soft
// |x1| <= 2 rad) on the scenarios of issue 3, plus construction (condensing and the solver's
// set-up) and one cold solve.
//
// Each scenario is first run once in closed loop on the linear plant to record the state
// sequence x_0..x_999; the benchmark then replays that sequence with the controller reset at
// the start of each pass (so the warm starts are those of the real closed loop) and times every
// step() on its own (steady_clock around the call; filling the reference window is outside the
// timed region). Counters: median, p99 and max of the per-step time over all passes [us], mean
// and max QP iterations, and the share of steps with active state rows / input bounds.
//
//   ./bench_mpc --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/drmpc.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/reference/horizon_window.hpp>
#include <rlmpc/reference/reference_signal.hpp>

namespace {

constexpr int kN = rlmpc::kQubePaperHorizon;
constexpr int kSteps = 1000;
constexpr double kTs = rlmpc::kQubePaperSampleTime;
using PaperMpc = rlmpc::Mpc<4, 1, kN>;
using PaperDrmpc = rlmpc::Drmpc<4, 1, kN, 10>;
using Window = PaperMpc::ReferenceWindow;

const rlmpc::DiscreteLtiModel<4, 1>& model() {
  static const auto m = rlmpc::discretize_zoh(rlmpc::QubeServo2<double>{}.linearized(), kTs);
  return m;
}

enum class Scenario { Sine, Sine14, Square, KickedSine };

double reference(Scenario s, double t) {
  switch (s) {
    case Scenario::Sine: return std::sin(t);
    case Scenario::Sine14: return 1.4 * std::sin(t);
    case Scenario::Square: return rlmpc::SquareReference<double>{1.9, 2.0, 0.0, 0.0}.value(t);
    case Scenario::KickedSine: return 0.5 * std::sin(t);
  }
  return 0.0;
}

struct FunctionReference {
  Scenario scenario;
  [[nodiscard]] double value(double t) const { return reference(scenario, t); }
};

// +-8 rad/s on alpha_dot every second (alternating), after the step's input is computed.
void kick(Scenario s, int k, Eigen::Vector4d& x) {
  if (s == Scenario::KickedSine && k > 0 && k % 100 == 0) x(3) += (k / 100) % 2 == 1 ? 8.0 : -8.0;
}

template <typename Controller>
std::vector<Eigen::Vector4d> record(Controller& c, Scenario s) {
  std::vector<Eigen::Vector4d> states(kSteps);
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  Window w;
  c.reset();
  for (int k = 0; k < kSteps; ++k) {
    rlmpc::fill_horizon_window(FunctionReference{s}, k * kTs, kTs, w);
    states[static_cast<std::size_t>(k)] = x;
    const auto step = c.step(x, w);
    kick(s, k, x);
    x = model().next(x, step.u);
  }
  return states;
}

template <typename Controller>
void replay(benchmark::State& state, Scenario s) {
  auto controller = std::make_unique<Controller>(model(), rlmpc::qube_paper_mpc_settings<double>());
  const auto states = record(*controller, s);
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(kSteps) * 64);
  long iterations = 0;
  int max_iterations = 0;
  long with_rows = 0;
  long at_input_bound = 0;
  int max_rows = 0;
  long steps = 0;
  Window w;
  for (auto _ : state) {
    controller->reset();
    double pass = 0.0;
    for (int k = 0; k < kSteps; ++k) {
      rlmpc::fill_horizon_window(FunctionReference{s}, k * kTs, kTs, w);
      const auto start = std::chrono::steady_clock::now();
      const auto step = controller->step(states[static_cast<std::size_t>(k)], w);
      const auto stop = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(step);
      const double us = std::chrono::duration<double, std::micro>(stop - start).count();
      pass += us;
      if (times.size() < times.capacity()) times.push_back(us);
      iterations += step.iterations;
      max_iterations = std::max(max_iterations, step.iterations);
      with_rows += step.active_constraints > 0;
      max_rows = std::max(max_rows, step.active_constraints);
      at_input_bound += std::abs(step.u(0)) >= 12.0 - 1e-9;
      ++steps;
    }
    state.SetIterationTime(pass * 1e-6);
  }
  std::sort(times.begin(), times.end());
  auto quantile = [&](double q) {
    return times[static_cast<std::size_t>(q * static_cast<double>(times.size() - 1))];
  };
  state.counters["median_us"] = quantile(0.5);
  state.counters["p99_us"] = quantile(0.99);
  state.counters["max_us"] = times.back();
  state.counters["iter_mean"] = static_cast<double>(iterations) / static_cast<double>(steps);
  state.counters["iter_max"] = max_iterations;
  state.counters["rows_share"] = static_cast<double>(with_rows) / static_cast<double>(steps);
  state.counters["rows_max"] = max_rows;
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
BENCHMARK(BM_MpcSine)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcSine14)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcSquare)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcKickedSine)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DrmpcSine)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DrmpcSine14)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DrmpcSquare)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DrmpcKickedSine)->UseManualTime()->Unit(benchmark::kMillisecond);

// Condensing + H factorization + the solver's Gram matrix, i.e. everything done once.
void BM_MpcConstruction(benchmark::State& state) {
  const auto settings = rlmpc::qube_paper_mpc_settings<double>();
  for (auto _ : state) {
    auto mpc = std::make_unique<PaperMpc>(model(), settings);
    benchmark::DoNotOptimize(mpc.get());
  }
}
BENCHMARK(BM_MpcConstruction)->Unit(benchmark::kMicrosecond);

// One cold solve (no warm start) at the square wave's jump, where state rows are active.
void BM_MpcColdSolveAtSquareJump(benchmark::State& state) {
  auto mpc = std::make_unique<PaperMpc>(model(), rlmpc::qube_paper_mpc_settings<double>());
  const auto states = record(*mpc, Scenario::Square);
  const int k = 190;  // 0.1 s before the first jump of the reference (t = 1 s)
  Window w;
  rlmpc::fill_horizon_window(FunctionReference{Scenario::Square}, k * kTs, kTs, w);
  int iterations = 0;
  int rows = 0;
  for (auto _ : state) {
    mpc->reset();
    const auto step = mpc->step(states[k], w);
    benchmark::DoNotOptimize(step);
    iterations = step.iterations;
    rows = step.active_constraints;
  }
  state.counters["iterations"] = iterations;
  state.counters["active_rows"] = rows;
}
BENCHMARK(BM_MpcColdSolveAtSquareJump)->Unit(benchmark::kMicrosecond);

}  // namespace
