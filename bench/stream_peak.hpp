// Calibration: this machine's single-core read bandwidth from the second-level cache, measured
// in the same run as the benchmarks that include this header, so that a step's time can be
// read against its memory floor (the bytes of the stored operators it must read, flop_count.hpp)
// as well as against its FLOP floor (fma_peak.hpp). The paper's MPC step reads more than a
// first-level cache holds (about 150 kB for a solver step: docs/qp.md "The memory floor"), so
// from one step to the next its operators come from the second level.
//
// The kernel sums a 256 KiB buffer (beyond the 32-48 KiB first level of our machines, within
// their 512 KiB - 2 MiB second level) with eight independent accumulators of 64 bytes (enough
// loads in flight to cover the latency), Eigen's packets.
//
// Two uses of the same kernel, as fma_peak.hpp:
// - BM_StreamPeak: a benchmark of its own (counter "GBps"),
// - stream_gbytes_per_s(): measured once per process, on first use: the best of its rounds
//   (best_rate, fma_peak.hpp).
#pragma once

#include <benchmark/benchmark.h>

#include <vector>

#include <Eigen/Core>

#include "fma_peak.hpp"

namespace rlmpc_bench {

struct StreamKernel {
  static constexpr int kLanes = 8;  // doubles per 64-byte accumulator
  static constexpr int kAccumulators = 8;
  static constexpr std::size_t kBytes = 256 * 1024;
  using Packet = Eigen::Array<double, kLanes, 1>;

  std::vector<double> buffer = std::vector<double>(kBytes / sizeof(double), 1.0);
  void run() {
    constexpr std::size_t kStep = static_cast<std::size_t>(kLanes) * kAccumulators;
    Packet acc[kAccumulators];
    for (auto& a : acc) a.setZero();
    const double* data = buffer.data();
    for (std::size_t i = 0; i < buffer.size(); i += kStep) {
      for (int k = 0; k < kAccumulators; ++k) acc[k] += Eigen::Map<const Packet>(data + i + k * kLanes);
    }
    for (auto& a : acc) benchmark::DoNotOptimize(a.data());
  }
};

inline void BM_StreamPeak(benchmark::State& state) {
  StreamKernel kernel;
  kernel.run();
  for (auto _ : state) kernel.run();
  state.counters["GBps"] = benchmark::Counter(static_cast<double>(StreamKernel::kBytes),
                                              benchmark::Counter::kIsIterationInvariantRate,
                                              benchmark::Counter::kIs1000);
}

// This process's second-level read bandwidth in GB/s (1e9 bytes): ~20 ms on first call, cached.
inline double stream_gbytes_per_s() {
  static const double bandwidth = [] {
    StreamKernel kernel;
    return best_rate(kernel, 30, 40, static_cast<double>(StreamKernel::kBytes));  // ~0.1 ms per round at ~100 GB/s
  }();
  return bandwidth;
}

}  // namespace rlmpc_bench
