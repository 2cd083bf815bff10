// Shared by the trainer tests: a small float DDPG learner (actor 10-32-1, one-hidden-layer
// critic), the LQR fixture network as the NNMPC, and a plant wrapper that corrupts readings on
// demand (NaN, an angle offset) to drive the supervisor into its fault and penalty paths.
#pragma once

#include <limits>
#include <memory>

#include "control/rlmpc_fixture.hpp"
#include "rlmpc/control/rlmpc_trainer.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/rl/ddpg.hpp"

namespace rlmpc::test {

using SmallActor = DdpgActor<float, 10, 1, 32>;
using SmallCritic = DdpgCriticOneHidden<float, 10, 1, 32>;
using SmallLearner = Ddpg<float, SmallActor, SmallCritic, 4096, 16>;
using SmallTrainer = RlmpcTrainer<SmallLearner, SmallActor>;

inline DdpgSettings<float> small_learner_settings(RlmpcArchitecture arch, std::uint64_t seed) {
  DdpgSettings<float> s;
  s.action_bound = arch == RlmpcArchitecture::WarmStartRl ? 15.0f : 3.0f;
  s.warmup_steps = 32;
  s.seed = seed;
  s.noise.scale = arch == RlmpcArchitecture::WarmStartRl ? 0.02f : 0.2f;
  return s;
}

inline RlmpcTrainerSettings<float> short_trainer_settings(RlmpcArchitecture arch) {
  RlmpcTrainerSettings<float> s;
  s.architecture = arch;
  s.supervisor.episode_steps = 60;
  s.supervisor.settle_steps = 10;
  s.seed = 7;
  return s;
}

// A learner configured as the example does: NNMPC normalisation, warm start for Warm Start RL.
inline std::unique_ptr<SmallLearner> make_learner(RlmpcArchitecture arch, std::uint64_t seed) {
  auto learner = std::make_unique<SmallLearner>(small_learner_settings(arch, seed));
  if (arch == RlmpcArchitecture::WarmStartRl) {
    learner->set_actor(SmallActor(lqr_network<float, 32>(15.0f)));
  }
  return learner;
}

// SimulatedQube with readings corrupted on demand.
struct CorruptiblePlant {
  SimulatedQube<double> plant{lab_profile<double>()};
  bool nan = false;
  double alpha_offset = 0.0;

  Measurement<double> read() noexcept {
    Measurement<double> m = plant.read();
    if (nan) m.theta = std::numeric_limits<double>::quiet_NaN();
    m.alpha += alpha_offset;
    return m;
  }
  IoStatus step(double u) noexcept { return plant.step(u); }
};

}  // namespace rlmpc::test
