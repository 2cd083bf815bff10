// Calibration: this machine's single-core peak of float multiply-adds, measured in the same run
// as the benchmarks that include this header, so that a time can be read against the FLOP
// floor of the machine it ran on (the project's machines differ by 2x in this figure:
// docs/benchmarks.md). Twelve independent accumulators of 16 floats (enough to cover the FMA
// latency on AVX-512 and AVX2 cores), Eigen's packets, counter "GFLOPs" = 2 flops per FMA.
#pragma once

#include <benchmark/benchmark.h>

#include <array>

#include <Eigen/Core>

namespace rlmpc_bench {

inline void BM_FmaPeak(benchmark::State& state) {
  using Vector = Eigen::Array<float, 16, 1>;
  constexpr int kAccumulators = 12;
  constexpr int kRepeats = 1000;
  std::array<Vector, kAccumulators> acc;
  for (int i = 0; i < kAccumulators; ++i) acc[i].setConstant(1.0f + 1e-3f * static_cast<float>(i));
  const Vector m = Vector::Constant(0.9999f);
  const Vector c = Vector::Constant(1e-4f);
  for (auto _ : state) {
    for (int k = 0; k < kRepeats; ++k) {
      for (auto& a : acc) a = a * m + c;
    }
    for (auto& a : acc) benchmark::DoNotOptimize(a.data());
  }
  state.counters["GFLOPs"] = benchmark::Counter(2.0 * 16 * kAccumulators * kRepeats,
                                                benchmark::Counter::kIsIterationInvariantRate,
                                                benchmark::Counter::kIs1000);
}

}  // namespace rlmpc_bench
