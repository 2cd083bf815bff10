// Compares the DDPG update of two versions of the library in ONE process, so that both see the
// same machine noise: this file is compiled twice, once against each version's include/ (the
// baseline's namespace renamed with -Drlmpc=rlmpc_baseline, RUN_NAME naming the entry point),
// and tools/ab/ddpg-update-ab.sh links both objects with the driver below (AB_DRIVER).
// Chunks of updates alternate between the versions; the report is the mean of each and their
// ratio. Learners: actor 10-128-1, critic 11-128-128-1 or 11-128-1, batch 64, float, replay
// buffer of 10^5 random transitions (bench/ddpg_fixture.hpp, the bench_rl set-up).
#include <chrono>
#include <cstdio>
#include <memory>

#ifdef AB_DRIVER
extern "C" double run_baseline(int critic_layers, int updates);
extern "C" double run_candidate(int critic_layers, int updates);
int main() {
  for (const int critic_layers : {2, 1}) {
    const int per_chunk = critic_layers == 2 ? 20 : 80;
    constexpr int kChunks = 60;
    double baseline = 0, candidate = 0;
    run_baseline(critic_layers, 1);  // set-up outside the timing
    run_candidate(critic_layers, 1);
    for (int c = 0; c < kChunks; ++c) {
      baseline += run_baseline(critic_layers, per_chunk);
      candidate += run_candidate(critic_layers, per_chunk);
    }
    std::printf("critic %dx128, batch 64: baseline %.1f us, candidate %.1f us per update, ratio %.2f\n",
                critic_layers, baseline / kChunks, candidate / kChunks, baseline / candidate);
  }
}
#else
#include <rlmpc/rl/ddpg.hpp>

#include "../../bench/ddpg_fixture.hpp"

namespace {
using Actor = rlmpc::DdpgActor<float, 10>;

template <typename Critic>
class Learner {
 public:
  using Ddpg = rlmpc::Ddpg<float, Actor, Critic, 100000, 64>;
  Learner() {
    learner_ = rlmpc_bench::filled_learner<Ddpg>(rlmpc_bench::update_benchmark_settings(15.0f), 100000);
  }
  // Mean wall time of one update over `updates` updates, in microseconds.
  double time(int updates) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < updates; ++i) {
      volatile auto status = learner_->update().status;
      (void)status;
    }
    return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() / updates;
  }

 private:
  std::unique_ptr<Ddpg> learner_;
};
}  // namespace

extern "C" double RUN_NAME(int critic_layers, int updates) {
  static Learner<rlmpc::DdpgCritic<float, 10>> two_hidden;
  static Learner<rlmpc::DdpgCriticOneHidden<float, 10>> one_hidden;
  return critic_layers == 2 ? two_hidden.time(updates) : one_hidden.time(updates);
}
#endif
