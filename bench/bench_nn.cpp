// nn speed: single-sample forward of the paper's 10-128-1 NNMPC network (throughput with
// independent inputs, latency with each input depending on the previous output), batch-64
// forward+backward of 10-128-1 and of the 11-128-128-1 DDPG critic, an Adam step on ~18k
// parameters, and the rational tanh against std::tanh. Figures: docs/benchmarks.md ("## nn").
// The network benchmarks print their FLOP count per call ("FLOP", flop_count.hpp, from the layer
// sizes) and its share of this process's FMA peak for their Scalar ("peak_share", fma_peak.hpp).
// Adam and tanh are element-wise, not multiply-add bound work: no FLOP floor is given for them.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>

#include <rlmpc/nn/mlp.hpp>
#include <rlmpc/nn/optimizer.hpp>

#include "flop_count.hpp"
#include "fma_peak.hpp"

namespace {

template <typename S>
using Paper = rlmpc::Mlp<S, rlmpc::Dense<10, 128, rlmpc::ReLU>, rlmpc::Dense<128, 1, rlmpc::Tanh>>;
template <typename S>
using Critic = rlmpc::Mlp<S, rlmpc::Dense<11, 128, rlmpc::ReLU>, rlmpc::Dense<128, 128, rlmpc::ReLU>,
                          rlmpc::Dense<128, 1, rlmpc::Identity>>;

// Independent inputs: a ring of 64 precomputed inputs, outputs summed so none is dropped.
template <typename S>
void BM_ForwardThroughput(benchmark::State& state) {
  auto net = std::make_unique<Paper<S>>();
  net->initialize(1);
  net->output_scale().setConstant(S(12));
  std::array<typename Paper<S>::Input, 64> inputs;
  for (auto& x : inputs) x.setRandom();
  const double peak = rlmpc_bench::peak_gflops<S>();
  std::size_t i = 0;
  for (auto _ : state) {
    auto y = net->forward(inputs[i++ & 63]);
    benchmark::DoNotOptimize(y);
  }
  state.SetItemsProcessed(state.iterations());
  rlmpc_bench::flop_counters(state, rlmpc_bench::forward_flops<Paper<S>>(), peak);
}
BENCHMARK(BM_ForwardThroughput<float>)->Name("ForwardThroughput/10-128-1/float");
BENCHMARK(BM_ForwardThroughput<double>)->Name("ForwardThroughput/10-128-1/double");

// Latency: the next input depends on the previous output (a closed loop through the network).
template <typename S>
void BM_ForwardLatency(benchmark::State& state) {
  auto net = std::make_unique<Paper<S>>();
  net->initialize(1);
  typename Paper<S>::Input x = Paper<S>::Input::Random();
  const double peak = rlmpc_bench::peak_gflops<S>();
  for (auto _ : state) {
    const auto y = net->forward(x);
    x(0) = y(0);
  }
  benchmark::DoNotOptimize(x);
  state.SetItemsProcessed(state.iterations());
  rlmpc_bench::flop_counters(state, rlmpc_bench::forward_flops<Paper<S>>(), peak);
}
BENCHMARK(BM_ForwardLatency<float>)->Name("ForwardLatency/10-128-1/float");
BENCHMARK(BM_ForwardLatency<double>)->Name("ForwardLatency/10-128-1/double");

template <typename Net>
void BM_Batch64ForwardBackward(benchmark::State& state) {
  using S = typename Net::ScalarType;
  constexpr int kBatch = 64;
  auto net = std::make_unique<Net>();
  net->initialize(1);
  auto tape = std::make_unique<typename Net::template Tape<kBatch>>();
  auto x = std::make_unique<Eigen::Matrix<S, Net::kInputs, kBatch>>();
  x->setRandom();
  auto dy = std::make_unique<Eigen::Matrix<S, Net::kOutputs, kBatch>>();
  dy->setRandom();
  auto dx = std::make_unique<Eigen::Matrix<S, Net::kInputs, kBatch>>();
  auto gradient = std::make_unique<std::array<S, Net::kParameterCount>>();
  Eigen::Map<Eigen::Matrix<S, Eigen::Dynamic, 1>> g(gradient->data(), Net::kParameterCount);
  const double peak = rlmpc_bench::peak_gflops<S>();
  for (auto _ : state) {
    net->forward(*x, *tape);
    net->backward(*tape, *dy, g, dx.get());
    benchmark::DoNotOptimize(gradient->data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
  // forward + backward with the parameter gradient and the full input gradient (dx).
  rlmpc_bench::flop_counters(
      state, kBatch * (rlmpc_bench::forward_flops<Net>() + rlmpc_bench::backward_flops<Net>(true, Net::kInputs)), peak);
}
BENCHMARK(BM_Batch64ForwardBackward<Paper<float>>)->Name("Batch64ForwardBackward/10-128-1/float");
BENCHMARK(BM_Batch64ForwardBackward<Paper<double>>)->Name("Batch64ForwardBackward/10-128-1/double");
BENCHMARK(BM_Batch64ForwardBackward<Critic<float>>)->Name("Batch64ForwardBackward/11-128-128-1/float");
BENCHMARK(BM_Batch64ForwardBackward<Critic<double>>)->Name("Batch64ForwardBackward/11-128-128-1/double");

template <typename S>
void BM_AdamStep(benchmark::State& state) {
  constexpr int kSize = Critic<S>::kParameterCount;  // 18049
  auto adam = std::make_unique<rlmpc::Adam<S, kSize>>();
  auto p = std::make_unique<std::array<S, kSize>>();
  auto g = std::make_unique<std::array<S, kSize>>();
  p->fill(S(0.1));
  for (int i = 0; i < kSize; ++i) (*g)[i] = S(std::sin(i));
  Eigen::Map<Eigen::Matrix<S, Eigen::Dynamic, 1>> pm(p->data(), kSize);
  const Eigen::Map<const Eigen::Matrix<S, Eigen::Dynamic, 1>> gm(g->data(), kSize);
  for (auto _ : state) {
    adam->step(pm, gm);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kSize);
}
BENCHMARK(BM_AdamStep<float>)->Name("AdamStep/18049/float");
BENCHMARK(BM_AdamStep<double>)->Name("AdamStep/18049/double");

// One scalar evaluation with a dependency chain (latency), rational vs std::tanh.
template <typename S, bool kRational>
void BM_TanhLatency(benchmark::State& state) {
  S x = S(0.3);
  for (auto _ : state) {
    const S y = kRational ? rlmpc::Tanh::apply(x) : std::tanh(x);
    x = y + S(0.25);
  }
  benchmark::DoNotOptimize(x);
}
BENCHMARK(BM_TanhLatency<float, true>)->Name("TanhLatency/rational/float");
BENCHMARK(BM_TanhLatency<float, false>)->Name("TanhLatency/std/float");
BENCHMARK(BM_TanhLatency<double, true>)->Name("TanhLatency/rational/double");
BENCHMARK(BM_TanhLatency<double, false>)->Name("TanhLatency/std/double");

// 1024 independent evaluations (vectorized for the rational version).
template <typename S, bool kRational>
void BM_TanhArray(benchmark::State& state) {
  std::array<S, 1024> v;
  for (int i = 0; i < 1024; ++i) v[i] = S(-5) + S(10) * S(i) / S(1024);
  std::array<S, 1024> out;
  for (auto _ : state) {
    for (int i = 0; i < 1024; ++i) out[i] = kRational ? rlmpc::Tanh::apply(v[i]) : std::tanh(v[i]);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * 1024);
}
BENCHMARK(BM_TanhArray<float, true>)->Name("TanhArray1024/rational/float");
BENCHMARK(BM_TanhArray<float, false>)->Name("TanhArray1024/std/float");

BENCHMARK(rlmpc_bench::BM_FmaPeak<float>)->Name("Calibration/FmaPeak/float");
BENCHMARK(rlmpc_bench::BM_FmaPeak<double>)->Name("Calibration/FmaPeak/double");

}  // namespace
