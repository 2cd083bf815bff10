// Calibration: this machine's single-core peak of multiply-adds (float or double), measured in
// the same run as the benchmarks that include this header, so that a time can be read against
// the FLOP floor of the machine it ran on (the project's machines differ by 2x in this figure:
// docs/benchmarks.md). Twelve independent accumulators of 64 bytes each (16 floats or 8
// doubles: enough to cover the FMA latency on AVX-512 and AVX2 cores), Eigen's packets, 2 flops
// per FMA.
//
// Two uses of the same kernel:
// - BM_FmaPeak<Scalar>: a benchmark of its own (counter "GFLOPs"), as read by
//   tools/regenerate-results.sh ("Calibration/FmaPeak/float").
// - peak_gflops<Scalar>(): the peak measured once per process, on first use (call it before a
//   benchmark's timed loop): the best of kCalibrationRounds timed runs of the kernel (best, not
//   mean, because a loaded machine only ever slows the kernel down). The benchmarks divide their
//   FLOP counts (flop_count.hpp) by it to print "peak_share" and floor multiples.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>

#include <Eigen/Core>

namespace rlmpc_bench {

template <typename Scalar>
struct FmaKernel {
  static constexpr int kLanes = 64 / static_cast<int>(sizeof(Scalar));
  static constexpr int kAccumulators = 12;
  static constexpr int kRepeats = 1000;
  // FLOPs of one run().
  static constexpr double kFlops = 2.0 * kLanes * kAccumulators * kRepeats;
  using Vector = Eigen::Array<Scalar, kLanes, 1>;

  std::array<Vector, kAccumulators> acc;
  FmaKernel() {
    for (int i = 0; i < kAccumulators; ++i) {
      acc[i].setConstant(Scalar(1) + Scalar(1e-3) * static_cast<Scalar>(i));
    }
  }
  void run() {
    const Vector m = Vector::Constant(Scalar(0.9999));
    const Vector c = Vector::Constant(Scalar(1e-4));
    for (int k = 0; k < kRepeats; ++k) {
      for (auto& a : acc) a = a * m + c;
    }
    for (auto& a : acc) benchmark::DoNotOptimize(a.data());
  }
};

template <typename Scalar>
void BM_FmaPeak(benchmark::State& state) {
  FmaKernel<Scalar> kernel;
  for (auto _ : state) kernel.run();
  state.counters["GFLOPs"] = benchmark::Counter(
      FmaKernel<Scalar>::kFlops, benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::kIs1000);
}

// A calibration kernel's best rate over `rounds` timed rounds of `runs_per_round` runs, in units
// of 1e9 `work_per_run` per second (best, not mean: a loaded machine only slows a kernel down),
// after one warm-up run (frequency, caches). Also stream_peak.hpp's.
template <typename Kernel>
double best_rate(Kernel& kernel, int rounds, int runs_per_round, double work_per_run) {
  kernel.run();
  double best = 0.0;
  for (int r = 0; r < rounds; ++r) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < runs_per_round; ++i) kernel.run();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    best = std::max(best, runs_per_round * work_per_run / s * 1e-9);
  }
  return best;
}

// This process's peak in GFLOP/s for Scalar (see above): ~25 ms (float) or ~50 ms (double) on first call, cached after.
template <typename Scalar>
double peak_gflops() {
  static const double peak = [] {
    FmaKernel<Scalar> kernel;
    return best_rate(kernel, 30, 200, FmaKernel<Scalar>::kFlops);  // ~0.8 ms per round at ~100 GFLOP/s
  }();
  return peak;
}

}  // namespace rlmpc_bench
