// One run of the paper's Algorithm 1 "RLMPC Training" for one architecture and seed, as
// examples/train_rlmpc does it (docs/rlmpc.md, "Running Algorithm 1 on your plant"):
//   1. simulation: critic pre-training on the nominal plant (settings.simulation), the actor
//      frozen (Warm Start RL: initialised from the NNMPC, warm_start_actor), the NNMPC-based
//      policy drives; pretrain_episodes episodes (0: none, the lab critic starts fresh);
//   2. transfer to the "real world" (settings.lab): the critic and the actor copied into a fresh
//      learner (new replay buffer and optimiser, seed + 1000), both learn for lab_episodes;
//      the deployed actor is chosen and a drifting learner rolled back by RlmpcCheckpoint
//      (control/rlmpc_checkpoint.hpp), whose evaluation cost is the mean J_ac 7-14 s of
//      eval_phases noise-free lab episodes on sin(t + eval_phase + 2 pi k / K)
//      (control/rlmpc_lab_evaluation.hpp).
// With settings.offset_free_base, RL + MPC's base input in both phases and in every evaluation
// is the offset-free MPC of settings.offset_free (control/rl_base_input.hpp) instead of the NNMPC.
// Progress and diagnosis go to an observer (RlmpcRunObserver: derive and hide the hooks you
// need; the library prints nothing). Set-up side code: allocates, may throw.
//
//   auto run = run_rlmpc_training<QubeRlmpcLearner<QubeRlmpcCriticOneHidden>>(arch, nnmpc, observations,
//                                                                             settings, seed);
//   run.actor   // the deployed actor;   write_returns_csv(run, "returns.csv");
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "rlmpc/control/rl_base_input.hpp"
#include "rlmpc/control/rlmpc_checkpoint.hpp"
#include "rlmpc/control/rlmpc_experiment_settings.hpp"
#include "rlmpc/control/rlmpc_lab_evaluation.hpp"
#include "rlmpc/control/rlmpc_trainer.hpp"
#include "rlmpc/control/safety_supervisor.hpp"
#include "rlmpc/control/warm_start_rl.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"
#include "rlmpc/mpc/qube_offset_free_settings.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "rlmpc/rl/ddpg.hpp"
#include "rlmpc/rl/random.hpp"

namespace rlmpc {

// The QUBE-Servo 2 shape of the paper: the NNMPC's 10-128-1 network as actor, a 1x128 or 2x128
// critic, TD3/DDPG with a 2^18 replay buffer and batches of 64.
using QubeRlmpcNet = DdpgActor<float, 10, 1, 128>;
using QubeRlmpcCriticOneHidden = DdpgCriticOneHidden<float, 10, 1, 128>;
using QubeRlmpcCriticTwoHidden = DdpgCritic<float, 10, 1, 128>;
template <typename Critic, typename Net = QubeRlmpcNet>
using QubeRlmpcLearner = Ddpg<float, Net, Critic, 1 << 18, 64>;

// Closed-loop samples s = [x, C] of an observation-width matrix (one column each).
template <typename Net>
using NnmpcObservations = Eigen::Matrix<typename Net::ScalarType, Net::Input::RowsAtCompileTime, Eigen::Dynamic>;

// Closed-loop observations of the NNMPC on the nominal plant (12 runs of 7 s on sin references
// of random amplitude 0.3-1.5 and phase): where the warm-started actor must reproduce it.
template <typename Net>
NnmpcObservations<Net> nnmpc_closed_loop_observations(const Net& nnmpc,
                                                      const SimulatedQubeSettings<double>& plant_settings = {}) {
  using Plant = SimulatedQube<double>;
  using Sample = typename Net::Input;
  std::vector<Sample> samples;
  RandomEngine rng(12345);
  for (int run = 0; run < 12; ++run) {
    Plant plant(plant_settings);
    plant.reset(Plant::State::Zero());
    const SineReference<double> ref{0.3 + 1.2 * rng.uniform(), 1.0, 6.283 * rng.uniform(), 0.0};
    for (int k = 0; k < 700; ++k) {
      const double t = k * kLabSampleTime;
      Sample s;
      s.template head<4>() = plant.true_state().template cast<float>();
      for (int j = 0; j < 6; ++j) s(4 + j) = static_cast<float>(ref.value(t + j * 10 * kLabSampleTime));
      samples.push_back(s);
      plant.step(static_cast<double>(nnmpc.forward(s)(0)));
    }
  }
  NnmpcObservations<Net> m(Sample::RowsAtCompileTime, static_cast<Eigen::Index>(samples.size()));
  for (std::size_t j = 0; j < samples.size(); ++j) m.col(static_cast<Eigen::Index>(j)) = samples[j];
  return m;
}

// How closely the warm-started actor (warm_start_actor(nnmpc, bound, observations)) reproduces
// the NNMPC on the observations: mean and worst |actor(s) - nnmpc(s)| [V].
struct WarmStartFit {
  double mean = 0;
  double worst = 0;
};
template <typename Net>
WarmStartFit warm_start_fit(const Net& nnmpc, const Net& actor, const NnmpcObservations<Net>& observations) {
  WarmStartFit fit;
  for (Eigen::Index j = 0; j < observations.cols(); ++j) {
    const typename Net::Input s = observations.col(j);
    const double e = std::abs(actor.forward(s)(0) - nnmpc.forward(s)(0));
    fit.worst = std::max(fit.worst, e);
    fit.mean += e / static_cast<double>(observations.cols());
  }
  return fit;
}

// A plant that remembers its last kKeep true states and written voltages (what the fallback
// faced before a fault or a violation; RlmpcRunObserver::on_violation / on_fault).
template <typename Plant>
struct TracedPlant {
  static constexpr int kKeep = 40;
  Plant& plant;
  std::array<Eigen::Vector4d, kKeep> truth{};
  std::array<double, kKeep> voltage{};
  long steps = 0;
  auto read() noexcept { return plant.read(); }
  auto step(double u) noexcept {
    truth[static_cast<std::size_t>(steps % kKeep)] = plant.true_state();
    voltage[static_cast<std::size_t>(steps % kKeep)] = u;
    ++steps;
    return plant.step(u);
  }
  // f(k, x_true, u) for the remembered steps, oldest first.
  template <typename F>
  void for_each_recent(F&& f) const {
    for (long k = std::max(0L, steps - kKeep); k < steps; ++k) {
      f(k, truth[static_cast<std::size_t>(k % kKeep)], voltage[static_cast<std::size_t>(k % kKeep)]);
    }
  }
};
using TracedQube = TracedPlant<SimulatedQube<double>>;

// What one episode reports to the observer.
struct RlmpcEpisodeReport {
  const char* phase;                                  // "sim" (phase 1) or "lab" (phase 2)
  const EpisodeSummary<float>& episode;
  const std::vector<EpisodeSummary<float>>& history;  // this phase's episodes so far, this one last
  long total;                                         // this phase's episodes
  const SupervisorCounters& counters;
  double phase_seconds;                               // since this phase began (sim: the run)
  double run_seconds;                                 // since the run began
};

// The observer's hooks, in the order a run calls them. Derive and hide the ones you need.
struct RlmpcRunObserver {
  void on_episode(const RlmpcEpisodeReport&) {}
  // Every evaluation (CheckpointSelection::Evaluation), episode 0 = the initial actor.
  template <typename Net>
  void on_evaluation(long /*episode*/, double /*cost*/, bool /*best*/, const Net& /*actor*/) {}
  void on_revert(long /*kept_episode*/) {}  // rolled back to the learner of that lab episode
  void on_violation(const EpisodeSummary<float>&, const TracedQube&) {}  // a lab episode ended by one
  template <typename State>
  void on_fault(TrainerStatus, const State& /*x*/, std::size_t /*episodes*/, const TracedQube&) {}
  template <typename Learner>
  void on_lab_learner(const Learner&) {}  // the lab learner after the run (e.g. save its critic)
};

template <typename Net = QubeRlmpcNet>
struct RlmpcTrainingRun {
  Net actor;              // the deployed actor (CheckpointSettings::selection)
  long kept_episode = 0;  // the lab episode after which `actor` was taken
  int reverts = 0;        // how often the learner was rolled back to the best one
  // Evaluation: the best and the last evaluation cost (how far the final learner is from the
  // best one it passed), NaN otherwise.
  double best_cost = std::numeric_limits<double>::quiet_NaN();
  double final_cost = std::numeric_limits<double>::quiet_NaN();
  std::vector<EpisodeSummary<float>> pretrain_returns, lab_returns;
  SupervisorCounters lab_counters, sim_counters;
  bool fault = false;     // a phase stopped (supervisor fault or a trainer stop)
  double seconds = 0;     // wall time of the run
  long updates = 0;       // critic updates of both phases
};

// The offset-free MPC of the settings (o.offset_free, the input disturbance on the linearisation
// of o.simulation's parameters, the paper's MPC design). Set-up: allocates, may throw.
[[nodiscard]] inline std::unique_ptr<QubeOffsetFreeMpc> make_qube_offset_free_mpc(const RlmpcExperimentSettings& o) {
  const auto model = discretize_zoh(QubeServo2<double>(o.simulation.parameters).linearized(), kLabSampleTime);
  return std::make_unique<QubeOffsetFreeMpc>(input_disturbance_model(model), qube_paper_mpc_settings<double>(),
                                             o.offset_free);
}

// J_ac of a trained actor as the settings deploy it: evaluate_rl_actor, or for RL + MPC with
// o.offset_free_base u = sat(offset-free MPC + actor) (evaluate_rl_on_mpc, a fresh controller).
template <typename Net>
double evaluate_deployed_actor(RlmpcArchitecture arch, const Net& nnmpc, const Net& actor, double amplitude, LabLog* log,
                               double phase, const RlmpcExperimentSettings& o) {
  if (arch == RlmpcArchitecture::RlPlusMpc && o.offset_free_base) {
    auto base = make_qube_offset_free_mpc(o);
    return evaluate_rl_on_mpc(actor, *base, amplitude, log, phase, o.lab);
  }
  return evaluate_rl_actor(arch, nnmpc, actor, amplitude, log, phase, o.lab);
}

// The mean J_ac of `actor` over eval_phases noise-free lab episodes on sin(t + phase_k): the
// evaluation cost of checkpoint selection.
template <typename Net>
double rlmpc_selection_cost(RlmpcArchitecture arch, const Net& nnmpc, const Net& actor,
                            const RlmpcExperimentSettings& o) {
  const int phases = o.checkpoint.eval_phases;
  double j = 0;
  for (int k = 0; k < phases; ++k) {
    const double phase = o.checkpoint.eval_phase + 2.0 * std::numbers::pi * k / phases;
    j += evaluate_deployed_actor(arch, nnmpc, actor, 1.0, nullptr, phase, o) / phases;
  }
  return j;
}

// One training run (header comment); RL + MPC on the offset-free MPC with o.offset_free_base
// (both phases). Throws std::invalid_argument on invalid settings.
template <typename Learner, typename Net, typename Observer = RlmpcRunObserver>
RlmpcTrainingRun<Net> run_rlmpc_training(RlmpcArchitecture arch, const Net& nnmpc,
                                         const NnmpcObservations<Net>& observations,
                                         const RlmpcExperimentSettings& o, std::uint64_t seed,
                                         Observer&& observer = Observer{}) {
  using Trainer = RlmpcTrainer<Learner, Net>;
  using Plant = SimulatedQube<double>;
  using Critic = std::remove_cvref_t<decltype(std::declval<const Learner&>().critic())>;
  validate(o);
  // RL + MPC's base: the offset-free MPC if asked for (one controller for both phases, reset at
  // each phase's start), else the NNMPC network (no base object).
  std::unique_ptr<QubeOffsetFreeMpc> offset_free;
  std::unique_ptr<MpcBaseInput<QubeOffsetFreeMpc>> base;
  if (arch == RlmpcArchitecture::RlPlusMpc && o.offset_free_base) {
    offset_free = make_qube_offset_free_mpc(o);
    base = std::make_unique<MpcBaseInput<QubeOffsetFreeMpc>>(*offset_free, kLabSampleTime);
  }
  RlmpcTrainingRun<Net> run;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const long max_steps = 200000000;
  Net initial_actor;
  Critic critic;
  {
    // 1. Simulation: the nominal model, the actor frozen, the critic learns Q of the initial policy.
    auto sim = std::make_unique<Learner>(rlmpc_learner_settings(arch, seed, false, o));
    sim->set_observation_normalization(nnmpc.input_offset(), nnmpc.input_scale());
    if (arch == RlmpcArchitecture::WarmStartRl) sim->set_actor(warm_start_actor(nnmpc, 15.0f, observations));
    Plant plant(o.simulation);
    Trainer trainer(rlmpc_trainer_settings(arch, seed, o, o.simulation), nnmpc, *sim);
    trainer.set_base_input(base.get());
    if (o.pretrain_episodes > 0) {
      const auto mode = trainer.run(plant, o.pretrain_episodes, max_steps, [&](const EpisodeSummary<float>& e) {
        run.pretrain_returns.push_back(e);
        const double now = elapsed();
        observer.on_episode(RlmpcEpisodeReport{"sim", e, run.pretrain_returns, o.pretrain_episodes,
                                               trainer.supervisor().counters(), now, now});
      });
      run.fault = run.fault || mode == SupervisorMode::Fault;
    }
    run.sim_counters = trainer.supervisor().counters();
    critic = sim->critic();
    initial_actor = sim->actor();
    run.updates += sim->critic_updates();
  }
  // 2. Transfer to the lab plant: critic and actor copied, a fresh replay buffer and optimiser.
  auto lab = std::make_unique<Learner>(rlmpc_learner_settings(arch, seed + 1000, true, o));
  lab->set_observation_normalization(nnmpc.input_offset(), nnmpc.input_scale());
  lab->set_actor(initial_actor);
  if (o.pretrain_episodes > 0) lab->set_critic(critic);
  Plant plant(o.lab);
  Trainer trainer(rlmpc_trainer_settings(arch, seed + 1000, o, o.lab), nnmpc, *lab);
  trainer.set_base_input(base.get());
  const double lab_start = elapsed();
  TracedPlant<Plant> traced{plant};
  const double revert = arch == RlmpcArchitecture::WarmStartRl ? o.checkpoint.warm_revert : o.checkpoint.revert;
  RlmpcCheckpoint<Learner> checkpoint(o.checkpoint, revert, o.lab_episodes, *lab);
  const auto cost = [&](const Net& actor) { return rlmpc_selection_cost(arch, nnmpc, actor, o); };
  checkpoint.start(cost);
  if (o.checkpoint.selection == CheckpointSelection::Evaluation) {
    observer.on_evaluation(0L, checkpoint.best_cost(), false, initial_actor);
  }
  const auto on_evaluated = [&](long n, double j, bool best, const Net& actor) {
    observer.on_evaluation(n, j, best, actor);
  };
  const auto mode = trainer.run(traced, o.lab_episodes, max_steps, [&](const EpisodeSummary<float>& e) {
    run.lab_returns.push_back(e);
    if (checkpoint.after_episode(run.lab_returns, cost, on_evaluated)) observer.on_revert(checkpoint.kept_episode());
    if (e.soft_violation) observer.on_violation(e, traced);
    const double now = elapsed();
    observer.on_episode(RlmpcEpisodeReport{"lab", e, run.lab_returns, o.lab_episodes,
                                           trainer.supervisor().counters(), now - lab_start, now});
  });
  run.fault = run.fault || mode == SupervisorMode::Fault;
  if (mode == SupervisorMode::Fault) {
    observer.on_fault(trainer.status(), trainer.last_observation(), run.lab_returns.size(), traced);
  }
  run.lab_counters = trainer.supervisor().counters();
  checkpoint.finish(static_cast<long>(run.lab_returns.size()));
  run.actor = checkpoint.actor();
  run.kept_episode = checkpoint.kept_episode();
  run.reverts = checkpoint.reverts();
  run.best_cost = checkpoint.best_cost();
  run.final_cost = checkpoint.final_cost();
  observer.on_lab_learner(*lab);
  run.updates += lab->critic_updates();
  run.seconds = elapsed();
  return run;
}
// The QUBE run with the critic of settings.critic_layers (1: 1x128, 2: 2x128).
template <typename Observer = RlmpcRunObserver>
RlmpcTrainingRun<QubeRlmpcNet> run_qube_rlmpc_training(RlmpcArchitecture arch, const QubeRlmpcNet& nnmpc,
                                                       const NnmpcObservations<QubeRlmpcNet>& observations,
                                                       const RlmpcExperimentSettings& o, std::uint64_t seed,
                                                       Observer&& observer = Observer{}) {
  if (o.critic_layers == 1) {
    return run_rlmpc_training<QubeRlmpcLearner<QubeRlmpcCriticOneHidden>>(arch, nnmpc, observations, o, seed, observer);
  }
  return run_rlmpc_training<QubeRlmpcLearner<QubeRlmpcCriticTwoHidden>>(arch, nnmpc, observations, o, seed, observer);
}

// "rlmpc_<warm|plus>_seed<seed>_<what>", the file names of a run's outputs.
[[nodiscard]] inline std::string rlmpc_run_file_name(RlmpcArchitecture a, std::uint64_t seed, const char* what) {
  char name[96];  // snprintf: g++ 12 -O3 warns falsely on chained string +
  std::snprintf(name, sizeof name, "rlmpc_%s_seed%llu_%s", a == RlmpcArchitecture::WarmStartRl ? "warm" : "plus",
                static_cast<unsigned long long>(seed), what);
  return name;
}

// Every episode of both phases as CSV (phase,episode,return,steps,soft_violation,amplitude,
// phase_rad,critic_loss). std::runtime_error naming the file if it cannot be written.
template <typename Net>
void write_returns_csv(const RlmpcTrainingRun<Net>& run, const std::filesystem::path& path) {
  std::ofstream f(path);
  f << "phase,episode,return,steps,soft_violation,amplitude,phase_rad,critic_loss\n";
  for (const auto* list : {&run.pretrain_returns, &run.lab_returns}) {
    for (const auto& e : *list) {
      f << (list == &run.pretrain_returns ? "sim" : "lab") << ',' << e.index << ',' << e.episode_return << ','
        << e.steps << ',' << (e.soft_violation ? 1 : 0) << ',' << e.amplitude << ',' << e.phase << ','
        << e.critic_loss << '\n';
    }
  }
  f.close();
  if (!f) RLMPC_THROW(std::runtime_error, detail::message("writing ", path.string(), " failed"));
}

}  // namespace rlmpc
