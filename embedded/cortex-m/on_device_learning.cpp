// The paper's Algorithm 1 learning on the microcontroller itself: RL + MPC's trainer
// (control/rlmpc_trainer.hpp, as examples/train_rlmpc runs it) with a DDPG learner whose replay
// buffer holds 4096 transitions and whose critic has one hidden layer (11-128-1, bench_rl's
// "1x128"), in float, in closed loop with the QUBE model. The same source for the Cortex-M7
// (QEMU mps2-an500) and the host; tools/test-cortex-m.sh runs both and compares the learning
// (tools/cortex_m_report.py learning), docs/embedded.md has the figures.
//
// The loop: the trainer's supervisor starts in Recovering (the NNMPC settles the plant at the
// origin), then an episode of 700 steps on a sin(t) reference of random phase: each step
// u = sat_15(NNMPC(s) + mu(s) + OU noise), the transition stored, and, once the buffer holds a
// batch, one DDPG update (updates_per_step = 1, as the paper). The learner's settings are the
// training run's for RL + MPC (rlmpc_learner_settings: 3 V actor bound, tau 0.005, Adam 1e-5 /
// 1e-3, gradient clipped to norm 10, OU noise of 0.3 V) with plain DDPG (not TD3) and no
// warm-up beyond the first batch; the trainer's the paper's supervisor without the recovery
// shield (its 50-step prediction per step is not part of Algorithm 1).
//
// Every control step prints its supervisor mode, the voltage (float bits), the guest
// instructions of the whole step, of the learner's update in it and of the plant's integration
// (not part of the controller), and the plant's state; every 32 updates a hash of the actor's
// and critic's parameters; at the end every parameter of the actor and the critic (float bits).
//
// The plant: the nonlinear QUBE model (RK4, 10 sub-steps, double) as in closed_loops.cpp, whose
// state is rounded to float after every sample: the double sin/cos of the two machines' libms
// (glibc, newlib) differ in last bits, and the upright pendulum amplifies such a difference
// (about 1e3 per second) until the closed loops part, as closed_loops' do after 260-300 steps;
// rounded every sample, a last-bit difference vanishes instead of growing, so the comparison
// sees the learner's arithmetic only. The controller reads float angles anyway.
//
// Macros: RLMPC_MCU_BATCH (default 64, DDPG's batch), RLMPC_MCU_UPDATE_EVERY (an update every
// k-th training step; default 1), RLMPC_MCU_LEARNING_STEPS (control steps; default 800).
#include <bit>
#include <cstdint>

#include <Eigen/Core>

#include <rlmpc/control/nnmpc.hpp>
#include <rlmpc/control/rlmpc_trainer.hpp>
#include <rlmpc/io/plant_io.hpp>
#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/rk4.hpp>
#include <rlmpc/rl/ddpg.hpp>

#include "board.hpp"
#include "line.hpp"
#include "measure.hpp"
#include "weights/nnmpc_qube_float.hpp"

#ifndef RLMPC_MCU_BATCH
#define RLMPC_MCU_BATCH 64
#endif
#ifndef RLMPC_MCU_UPDATE_EVERY
#define RLMPC_MCU_UPDATE_EVERY 1
#endif
#ifndef RLMPC_MCU_LEARNING_STEPS
#define RLMPC_MCU_LEARNING_STEPS 800
#endif

namespace {

constexpr int kCapacity = 4096;
constexpr int kBatch = RLMPC_MCU_BATCH;
constexpr int kUpdateEvery = RLMPC_MCU_UPDATE_EVERY;
constexpr int kSteps = RLMPC_MCU_LEARNING_STEPS;
constexpr double kTs = 0.01;
constexpr int kHashEvery = 32;  // updates between two parameter hashes

using Network = rlmpc::NnmpcNetwork;  // 10-128-1: the NNMPC and the RL + MPC actor
using Critic = rlmpc::DdpgCriticOneHidden<float, 10, 1, 128>;
using Learner = rlmpc::Ddpg<float, Network, Critic, kCapacity, kBatch>;

// The learner with its update timed (and thinned to every kUpdateEvery-th call): the trainer
// calls update() once per training step after storing the transition.
class TimedLearner : public Learner {
 public:
  using Learner::Learner;

  rlmpc::DdpgDiagnostics<float> update() noexcept {
    if (++calls_ % kUpdateEvery != 0) return {};
    const std::uint32_t start = rlmpc_mcu::counter_now();
    const rlmpc::DdpgDiagnostics<float> d = Learner::update();
    step_update_ticks += rlmpc_mcu::ticks_since(start);
    if (d.status == rlmpc::DdpgStatus::Updated) ++step_updates;
    return d;
  }

  std::uint32_t step_update_ticks = 0;  // of the current control step (reset by the loop)
  int step_updates = 0;

 private:
  long calls_ = 0;
};

// The QUBE model behind the trainer's plant interface (read, step), timed.
struct QubeModelPlant {
  using Scalar = double;
  rlmpc::QubeServo2<double> model;
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  std::uint32_t step_ticks = 0;

  [[nodiscard]] rlmpc::Measurement<double> read() const noexcept {
    rlmpc::Measurement<double> m;
    m.theta = x(0);
    m.alpha = x(1);
    return m;
  }
  void step(double u) noexcept {
    const std::uint32_t start = rlmpc_mcu::counter_now();
    const Eigen::Matrix<double, 1, 1> input(u);
    x = rlmpc::rk4_integrate(model, x, input, kTs, 10).cast<float>().cast<double>();
    step_ticks = rlmpc_mcu::ticks_since(start);
  }
};

using Trainer = rlmpc::RlmpcTrainer<TimedLearner, Network>;

// The training run's RL + MPC learner (control/rlmpc_experiment_settings.hpp,
// rlmpc_learner_settings with td3 = false), updating from the first full batch on.
rlmpc::DdpgSettings<float> learner_settings() {
  rlmpc::DdpgSettings<float> s;
  s.action_bound = 3.0f;
  s.discount = 0.99f;
  s.target_smoothing = 0.005f;
  s.actor_learning_rate = 1e-5f;
  s.critic_learning_rate = 1e-3f;
  s.twin_delayed = false;
  s.warmup_steps = 0;  // update() starts when the buffer holds one batch
  s.gradient_clip_norm = 10.0f;
  s.noise.kind = rlmpc::NoiseKind::OrnsteinUhlenbeck;
  s.noise.scale = 0.1f;  // of the 3 V bound: 0.3 V
  s.noise.time_step = 0.01f;
  s.noise.episode_decay = 0.99f;
  s.noise.min_scale = 0.025f;
  s.seed = 1;
  return s;
}

rlmpc::RlmpcTrainerSettings<float> trainer_settings() {
  rlmpc::RlmpcTrainerSettings<float> s;
  s.architecture = rlmpc::RlmpcArchitecture::RlPlusMpc;
  s.sample_time = static_cast<float>(kTs);
  s.reward_scale = 0.1f;  // the training run's
  s.updates_per_step = 1;
  s.seed = 1;
  return s;
}

// FNV-1a over the float bit patterns of a parameter vector.
template <typename Vector>
std::uint32_t hash(const Vector& v) {
  std::uint32_t h = 2166136261u;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    h = (h ^ std::bit_cast<std::uint32_t>(v(i))) * 16777619u;
  }
  return h;
}

template <typename Vector>
void print_parameters(const char* name, const Vector& v) {
  rlmpc_mcu::Line line;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    line.text("param ").text(name).space().integer(i).space().bits(v(i)).end();
  }
}

// Where an update's instructions go: its building blocks (Ddpg's public ones) timed once each
// on a batch sampled from the final buffer, after the run (they change no parameter).
// "profile sample T td_targets T critic_gradient T actor_gradient T" in ticks (target only).
Learner::Sample g_profile_batch;
void profile(Learner& learner) {
  rlmpc::RandomEngine rng(99);
  std::uint32_t start = rlmpc_mcu::counter_now();
  learner.buffer().sample(rng, g_profile_batch);
  const std::uint32_t sample = rlmpc_mcu::ticks_since(start);
  start = rlmpc_mcu::counter_now();
  learner.compute_td_targets(g_profile_batch);
  const std::uint32_t td = rlmpc_mcu::ticks_since(start);
  start = rlmpc_mcu::counter_now();
  learner.compute_critic_gradient(0, g_profile_batch);
  const std::uint32_t critic = rlmpc_mcu::ticks_since(start);
  start = rlmpc_mcu::counter_now();
  learner.compute_actor_gradient(g_profile_batch.states);
  const std::uint32_t actor = rlmpc_mcu::ticks_since(start);
  rlmpc_mcu::Line line;
  line.text("profile sample ").integer(sample).text(" td_targets ").integer(td);
  line.text(" critic_gradient ").integer(critic).text(" actor_gradient ").integer(actor).end();
}

Network g_nnmpc;
rlmpc_mcu::Slot<TimedLearner> g_learner;
rlmpc_mcu::Slot<Trainer> g_trainer;
QubeModelPlant g_plant;

}  // namespace

int main() {
  rlmpc_mcu::counter_init();
  rlmpc_mcu::calibrate();
  rlmpc_mcu::Line line;
  line.text("learner batch ").integer(kBatch).text(" capacity ").integer(kCapacity);
  line.text(" update_every ").integer(kUpdateEvery).text(" steps ").integer(kSteps);
  line.text(" learner_bytes ").integer(static_cast<std::int64_t>(sizeof(TimedLearner)));
  line.text(" buffer_bytes ").integer(static_cast<std::int64_t>(sizeof(Learner::Buffer)));
  line.text(" trainer_bytes ").integer(static_cast<std::int64_t>(sizeof(Trainer))).end();
  rlmpc_mcu::report_stack("startup");
  nnmpc_qube_float_weights::load(g_nnmpc);
  TimedLearner& learner = g_learner.emplace(learner_settings());
  learner.set_observation_normalization(g_nnmpc.input_offset(), g_nnmpc.input_scale());
  Trainer& trainer = g_trainer.emplace(trainer_settings(), g_nnmpc, learner);
  rlmpc_mcu::report_stack("construction");
#if RLMPC_MCU_TARGET
  rlmpc_mcu::paint_stack_below(rlmpc_mcu::stack_pointer());
#endif
  trainer.begin(g_plant);
  long updates = 0;
  for (int k = 0; k < kSteps; ++k) {
    learner.step_update_ticks = 0;
    learner.step_updates = 0;
    const std::uint32_t start = rlmpc_mcu::counter_now();
    const rlmpc::TrainerStep<float> s = trainer.step(g_plant);
    const std::uint32_t ticks = rlmpc_mcu::ticks_since(start);
    updates += learner.step_updates;
    // step k mode status updates u_bits step_ticks update_ticks plant_ticks x0..x3 (after the step)
    line.text("step learning ").integer(k).space().integer(static_cast<int>(s.decision.mode)).space();
    line.integer(static_cast<int>(s.status)).space().integer(learner.step_updates).space().bits(s.voltage).space();
    line.integer(ticks).space().integer(learner.step_update_ticks).space().integer(g_plant.step_ticks);
    for (int i = 0; i < 4; ++i) line.space().bits(static_cast<float>(g_plant.x(i)));
    line.end();
    if (learner.step_updates > 0 && updates % kHashEvery == 0) {
      line.text("hash ").integer(updates).space().hex(hash(learner.actor().parameters()));
      line.space().hex(hash(learner.critic().parameters())).end();
    }
    if (s.episode_finished) {
      line.text("episode ").integer(trainer.summary().index).text(" steps ").integer(trainer.summary().steps);
      line.text(" return ").fixed(trainer.summary().episode_return, 4).text(" updates ").integer(trainer.summary().updates);
      line.text(" critic_loss ").fixed(trainer.summary().critic_loss, 6).end();
    }
    if (s.status != rlmpc::TrainerStatus::Running) break;
  }
  rlmpc_mcu::report_stack("loops");
  print_parameters("actor", learner.actor().parameters());
  print_parameters("critic", learner.critic().parameters());
  profile(learner);
  line.text("done updates ").integer(updates).text(" actor_hash ").hex(hash(learner.actor().parameters()));
  line.text(" critic_hash ").hex(hash(learner.critic().parameters()));
  line.text(" status ").integer(static_cast<int>(trainer.status())).end();
  return trainer.status() == rlmpc::TrainerStatus::Running ? 0 : 1;
}
