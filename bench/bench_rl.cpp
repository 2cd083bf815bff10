// DDPG costs (Table IV analog, learner part): one update step (sample a minibatch, TD targets,
// critic step, actor step, soft target updates) for batch 64 and 128 in float, with the default
// two-hidden-layer critic 11-128-128-1 and the one-hidden-layer critic 11-128-1, the actor
// 10-128-1 of the paper; plus the latency of act() and explore(), and the TD3 variant. Next to
// each time: its FLOP count ("FLOP", flop_count.hpp, from the network sizes) and its share of
// this process's float FMA peak ("peak_share", fma_peak.hpp).
#include <benchmark/benchmark.h>

#include <memory>

#include <rlmpc/rl/ddpg.hpp>

#include "ddpg_fixture.hpp"
#include "flop_count.hpp"
#include "fma_peak.hpp"

namespace {

constexpr int kStates = 10;  // [x (4), downsampled reference C(1,:) (6)]
constexpr int kCapacity = 100000;

using Actor = rlmpc::DdpgActor<float, kStates>;
using Critic2 = rlmpc::DdpgCritic<float, kStates>;
using Critic1 = rlmpc::DdpgCriticOneHidden<float, kStates>;

// A learner with a full buffer of random transitions (ddpg_fixture.hpp), created once per benchmark.
template <typename Critic, int Batch>
auto make_learner(bool td3) {
  rlmpc::DdpgSettings<float> s = rlmpc_bench::update_benchmark_settings(15.0f);
  s.twin_delayed = td3;
  return rlmpc_bench::filled_learner<rlmpc::Ddpg<float, Actor, Critic, kCapacity, Batch>>(s, kCapacity);
}

template <typename Critic, int Batch, bool Td3 = false>
void BM_DdpgUpdate(benchmark::State& state) {
  auto learner = make_learner<Critic, Batch>(Td3);
  const double peak = rlmpc_bench::peak_gflops<float>();
  rlmpc_bench::time_updates(state, *learner);
  state.counters["critic_params"] = Critic::kParameterCount;
  // TD3: two critics, the actor step on every policy_delay-th update.
  const rlmpc::DdpgSettings<float> defaults;
  const double flops = Td3 ? rlmpc_bench::ddpg_update_flops<Actor, Critic>(Batch, 2, 1.0 / defaults.policy_delay)
                           : rlmpc_bench::ddpg_update_flops<Actor, Critic>(Batch);
  rlmpc_bench::flop_counters(state, flops, peak);
}
BENCHMARK(BM_DdpgUpdate<Critic2, 64>)->Name("BM_DdpgUpdate/critic_2x128/batch_64")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DdpgUpdate<Critic2, 128>)->Name("BM_DdpgUpdate/critic_2x128/batch_128")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DdpgUpdate<Critic1, 64>)->Name("BM_DdpgUpdate/critic_1x128/batch_64")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DdpgUpdate<Critic1, 128>)->Name("BM_DdpgUpdate/critic_1x128/batch_128")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DdpgUpdate<Critic2, 64, true>)->Name("BM_Td3Update/critic_2x128/batch_64")->Unit(benchmark::kMicrosecond);

void BM_DdpgAct(benchmark::State& state) {
  auto learner = make_learner<Critic1, 64>(false);
  Actor::Input x = Actor::Input::Constant(0.1f);
  const double peak = rlmpc_bench::peak_gflops<float>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(learner->act(x));
  }
  rlmpc_bench::flop_counters(state, rlmpc_bench::forward_flops<Actor>(), peak);
}
BENCHMARK(BM_DdpgAct);

void BM_DdpgExplore(benchmark::State& state) {
  auto learner = make_learner<Critic1, 64>(false);
  Actor::Input x = Actor::Input::Constant(0.1f);
  const double peak = rlmpc_bench::peak_gflops<float>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(learner->explore(x));
  }
  rlmpc_bench::flop_counters(state, rlmpc_bench::forward_flops<Actor>(), peak);
}
BENCHMARK(BM_DdpgExplore);

// This machine's FMA peak in the same run (fma_peak.hpp): read the update times against it.
BENCHMARK(rlmpc_bench::BM_FmaPeak<float>)->Name("Calibration/FmaPeak/float");

}  // namespace
