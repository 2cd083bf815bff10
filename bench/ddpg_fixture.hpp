// The learner set-up shared by the DDPG update benchmarks (bench_rl, bench_control) and the A/B
// tool (tools/ab/ddpg_update_ab.cpp), so that they time the same thing: a learner whose replay
// buffer holds `transitions` random transitions (states ~ N(0, state_sigma^2) per component,
// rewards in [-1, 0], an episode end every 700 steps as with 7 s episodes), so that update()
// samples and steps as in a run after the warm-up. Set-up code: allocates.
// Uses only the learner's public API (observe, explore), so the A/B tool can compile it against
// an older version of the library too.
#pragma once

#include <memory>

#include <rlmpc/rl/ddpg.hpp>
#include <rlmpc/rl/random.hpp>

namespace rlmpc_bench {

// The settings every update benchmark times: no warm-up (the buffer is full), the gradient
// clipped to norm 10 (the trainer's setting), seed 1; action_bound as the benchmark's actor.
inline rlmpc::DdpgSettings<float> update_benchmark_settings(float action_bound) {
  rlmpc::DdpgSettings<float> s;
  s.action_bound = action_bound;
  s.warmup_steps = 0;
  s.gradient_clip_norm = 10.0f;
  s.seed = 1;
  return s;
}

template <typename Learner, typename Settings>
std::unique_ptr<Learner> filled_learner(const Settings& settings, int transitions, double state_sigma = 1.0) {
  auto learner = std::make_unique<Learner>(settings);
  rlmpc::RandomEngine rng(2);
  typename Learner::State x, next;
  using Scalar = typename Learner::State::Scalar;
  for (int k = 0; k < transitions; ++k) {
    for (int i = 0; i < x.size(); ++i) {
      x(i) = static_cast<Scalar>(state_sigma * rng.normal());
      next(i) = static_cast<Scalar>(state_sigma * rng.normal());
    }
    const auto a = learner->explore(x);
    learner->observe(x, a, static_cast<Scalar>(-rng.uniform()), next, k % 700 == 699);
  }
  return learner;
}

// The timed loop of an update benchmark (BenchmarkState: benchmark::State). A skipped update (a
// non-finite batch) costs a fraction of a real one, so it ends the benchmark with an error
// instead of being reported as an update.
template <typename BenchmarkState, typename Learner>
void time_updates(BenchmarkState& state, Learner& learner) {
  for ([[maybe_unused]] auto _ : state) {
    const auto d = learner.update();
    if (d.status != rlmpc::DdpgStatus::Updated) {
      state.SkipWithError("the DDPG update did not take a step");
      break;
    }
  }
}

}  // namespace rlmpc_bench
