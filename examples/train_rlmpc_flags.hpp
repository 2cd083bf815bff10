// train_rlmpc's command line (examples/cli.hpp): every flag with its description, default and
// range, the --config file keys (the same names), and the NNMPC the run starts from. The flags
// fill the library's settings (rlmpc::RlmpcExperimentSettings, rlmpc::RlmpcTable3Settings);
// the rest are the example's own (which run, output, diagnosis).
#pragma once

#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <rlmpc/control/lqr_network.hpp>
#include <rlmpc/control/rlmpc_experiment_settings.hpp>
#include <rlmpc/control/rlmpc_table3.hpp>
#include <rlmpc/control/rlmpc_training_run.hpp>
#include <rlmpc/io/lab_profile.hpp>
#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/qube_offset_free_settings.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/nn/weight_file.hpp>

#include "cli.hpp"

namespace train_rlmpc {

using Net = rlmpc::QubeRlmpcNet;  // = the NNMPC's 10-128-1 network
using Arch = rlmpc::RlmpcArchitecture;
using Selection = rlmpc::CheckpointSelection;

struct Options {
  rlmpc::RlmpcExperimentSettings run;  // the phases, learner, safety, checkpoint selection
  rlmpc::RlmpcTable3Settings table;    // --evaluate: seeds (amplitudes 0.5 .. 1.4)
  Arch arch = Arch::RlPlusMpc;
  bool evaluate = false;
  std::uint64_t seed = 1;
  bool quiet = false;
  std::string plant = "lab";    // --plant: the "real world" of phase 2 and of every evaluation
  bool trace = false;           // --trace: print the last plant states before a fault
  bool trace_eval = false;      // --trace-eval: print every evaluation episode's cost
  std::vector<double> trace_amplitudes;  // --trace-amplitude A (repeatable): with --trace-eval, also
                                         // print J on A sin(t) (diagnosis only, never selects)
  int progress_every = 25;      // --evaluate, unless --quiet: a line on stderr every N episodes of a run
  std::filesystem::path out = "build/results/rlmpc";
  std::filesystem::path nnmpc = std::filesystem::path(RLMPC_SOURCE_DIR) / "examples/weights/nnmpc_qube_float.rlw";
};

// The longest runs the flags allow (each lab episode is 7 s of simulated time, ~0.05 s of CPU).
constexpr int kMaxEpisodes = 100000;
constexpr int kMaxSeeds = 1000;

// Flags whose meaning is "off" (the settings' fields say what they switch off).
struct Switches {
  bool full = false, ddpg = false, no_shield = false, shield_linear = false, keep_last = false,
       denormals = false, stand_in = false, print_config = false;
  std::string base = "nnmpc";  // --base: RL + MPC's base input
  // The offset-free MPC's covariances (scalars times I; defaults: rlmpc::qube_offset_free_settings).
  double of_state_noise = rlmpc::qube_offset_free_settings<double>().state_noise(0, 0);
  double of_disturbance_noise = rlmpc::qube_offset_free_settings<double>().disturbance_noise(0, 0);
  double of_measurement_noise = rlmpc::qube_offset_free_settings<double>().measurement_noise(0, 0);
  std::string out = Options().out.string();
  std::string nnmpc = Options().nnmpc.string();
};

// Every flag, with its description, default and range (the config file uses the same names).
inline void add_flags(rlmpc_examples::CommandLine& cli, Options& o, Switches& w) {
  using rlmpc_examples::closed;
  using rlmpc_examples::left_open;
  using rlmpc_examples::Infinity;
  cli.add_config_file("--config", "read the flags below from a TOML/INI file (key = value, the flag names "
                      "without --; examples/config/table3.toml); the command line wins");
  cli.add_flag("--print-config", w.print_config, "print the settings (TOML, usable as --config) and exit");
  cli.not_configurable("--print-config");
  cli.add_flag("--evaluate", o.evaluate, "the Table III analog: MPC, offset-free MPC, NNMPC and both RL architectures on 5 amplitudes");
  cli.add_choice("--arch", o.arch, {{"warm", Arch::WarmStartRl}, {"plus", Arch::RlPlusMpc}},
                 "architecture trained (not with --evaluate, which trains both)");
  cli.add_choice("--plant", o.plant, {{"lab", std::string("lab")}, {"heavy", std::string("heavy")}},
                 "the real world of the lab phase and every evaluation: lab (the tuned-on profile) or "
                 "heavy (+15 % pendulum mass, more friction, 2 samples of delay; io/lab_profile.hpp)");
  cli.add_flag("--full", w.full, "the paper's run: 50 simulation + 300 lab episodes (unless given)");
  cli.add_number("--episodes", o.run.lab_episodes, "lab episodes (7 s each)", closed(1, kMaxEpisodes));
  cli.add_number("--pretrain", o.run.pretrain_episodes, "simulation episodes of critic pre-training", closed(0, kMaxEpisodes));
  cli.add_number("--seed", o.seed, "seed of a training run",
                 closed<std::uint64_t>(0, std::numeric_limits<std::uint64_t>::max()));
  cli.add_number("--seeds", o.table.seeds, "--evaluate: training runs per architecture", closed(1, kMaxSeeds));
  cli.add_number("--first-seed", o.table.first_seed, "--evaluate: the seeds are first-seed .. first-seed + seeds - 1",
                 closed(0, 1000000000));
  cli.add_text("--out", w.out, "directory of the CSV and weight files (created if its parent exists)", "DIR");
  cli.add_text("--nnmpc", w.nnmpc, "the NNMPC weight file (10-128-1 float network)", "FILE");
  cli.add_flag("--stand-in-nnmpc", w.stand_in, "use an LQR tracking law written as a 10-128-1 network instead "
               "of an NNMPC file (not with --nnmpc)");
  cli.add_flag("--quiet", o.quiet, "no per-episode lines (--evaluate: no progress lines on stderr)");
  cli.add_number("--progress-every", o.progress_every, "--evaluate: a progress line on stderr every N episodes (0: none)",
                 closed(0, kMaxEpisodes));
  cli.add_choice("--base", w.base,
                 {{"nnmpc", std::string("nnmpc")}, {"offset-free", std::string("offset-free")}},
                 "RL + MPC's base input: the NNMPC (the paper) or the offset-free MPC (RL on top of it)");
  // The offset-free MPC (the row of --evaluate, and --base offset-free; rlmpc::qube_offset_free_settings).
  cli.add_number("--of-state-noise", w.of_state_noise, "offset-free MPC: Kalman W of the states (x I)",
                 left_open(0.0, 1e6));
  cli.add_number("--of-disturbance-noise", w.of_disturbance_noise, "offset-free MPC: Kalman W of the input disturbance",
                 left_open(0.0, 1e6));
  cli.add_number("--of-measurement-noise", w.of_measurement_noise, "offset-free MPC: Kalman V of the measured state (x I)",
                 left_open(0.0, 1e6));
  // The learner.
  cli.add_flag("--ddpg", w.ddpg, "plain DDPG instead of TD3 (twin critics, smoothing, delayed actor)");
  cli.add_number("--critic", o.run.critic_layers, "hidden layers of the critic (1x128 or 2x128)", closed(1, 2));
  cli.add_number("--actor-lr", o.run.actor_lr, "Adam step of the RL + MPC actor in the lab", closed(0.0f, 1.0f));
  cli.add_number("--warm-actor-lr", o.run.warm_actor_lr, "Adam step of the Warm Start RL actor in the lab", closed(0.0f, 1.0f));
  cli.add_number("--critic-lr", o.run.critic_lr, "Adam step of the critic(s)", left_open(0.0f, 1.0f));
  cli.add_number("--tau", o.run.tau, "soft target update factor", left_open(0.0f, 1.0f));
  cli.add_number("--reward-scale", o.run.reward_scale, "rewards are stored times this (critic scale)", left_open(0.0f, 1000.0f));
  cli.add_number("--anchor", o.run.anchor, "Warm Start RL: weight of the actor's anchor to the NNMPC (0: off)",
                 closed(0.0f, 1e6f));
  cli.add_number("--plus-anchor", o.run.plus_anchor, "RL + MPC: weight of the anchor to the initial correction",
                 closed(0.0f, 1e6f));
  cli.add_number("--actor-lr-decay", o.run.checkpoint.actor_lr_decay, "actor step lr / (1 + episode / T) (0: constant)",
                 closed(0.0, 1e9));
  cli.add_number("--updates-per-step", o.run.updates_per_step, "learner updates per control step (0: no learning)",
                 closed(0, 100));
  cli.add_flag("--denormals", w.denormals, "keep IEEE subnormals (default: flushed to zero, x86 FTZ/DAZ)");
  // Safety.
  cli.add_number("--lookahead", o.run.lookahead, "soft-range lookahead [s] (0: the paper's table)", closed(0.0f, 1.0f));
  cli.add_flag("--no-shield", w.no_shield, "no recovery shield");
  cli.add_number("--shield-horizon", o.run.shield_horizon, "prediction horizon of the shield [steps]", closed(1, 1000));
  cli.add_number("--shield-alpha", o.run.shield_alpha, "alpha limit of the shield's fallback prediction [rad] (hard limit 0.5)",
                 left_open(0.0f, 0.5f));
  cli.add_number("--shield-theta", o.run.shield_theta, "theta limit of the shield's fallback prediction [rad] (hard limit 2)",
                 left_open(0.0f, 2.0f));
  cli.add_flag("--shield-linear", w.shield_linear, "the shield predicts with the linear model A, B (default: nonlinear)");
  cli.add_number("--recovery-rate", o.run.recovery_rate, "rate of the recovery reference [rad/s] (inf: the paper's reset)",
                 left_open(0.0f, std::numeric_limits<float>::infinity()), Infinity::Allowed);
  cli.add_flag("--trace", o.trace, "print the last plant states before a fault or a soft violation");
  // Selection of the deployed actor and rollback.
  cli.add_choice("--select", o.run.checkpoint.selection,
                 {{"eval", Selection::Evaluation}, {"return", Selection::Return}, {"last", Selection::Last}},
                 "deployed actor: lowest evaluation cost, best 10-episode return, or the last");
  cli.add_flag("--keep-last", w.keep_last, "the same as --select last");
  cli.add_number("--eval-every", o.run.checkpoint.eval_every, "--select eval: lab episodes between two evaluations",
                 closed(1, kMaxEpisodes));
  cli.add_number("--eval-phase", o.run.checkpoint.eval_phase, "phase of the first evaluation episode's sin reference [rad]",
                 closed(-7.0, 7.0));
  cli.add_number("--eval-phases", o.run.checkpoint.eval_phases, "evaluation episodes per evaluation (phases spread over the period)",
                 closed(1, 100));
  cli.add_number("--revert", o.run.checkpoint.revert, "RL + MPC: roll back when an evaluation costs > (1 + F) x the best (0: never)",
                 closed(0.0, 100.0));
  cli.add_number("--warm-revert", o.run.checkpoint.warm_revert, "the same for Warm Start RL (0: never)", closed(0.0, 100.0));
  cli.add_number("--revert-lr", o.run.checkpoint.revert_lr, "the actor's step is multiplied by G at each rollback",
                 left_open(0.0, 1.0));
  cli.add_flag("--trace-eval", o.trace_eval, "print every evaluation's cost");
  cli.add_numbers("--trace-amplitude", o.trace_amplitudes,
                  "with --trace-eval, also print J on A sin(t) (repeatable)", closed(0.0, 1.5));
}

// The settings after parsing: the switches applied, --full's episode counts where not given.
inline void finish(const rlmpc_examples::CommandLine& cli, Options& o, const Switches& w) {
  if (w.stand_in && cli.count("--nnmpc") > 0 && !w.nnmpc.empty()) {  // (--print-config writes nnmpc = "")
    throw rlmpc_examples::UsageError("--stand-in-nnmpc: not with --nnmpc (which NNMPC is meant?)");
  }
  if (w.base == "offset-free" && o.arch == Arch::WarmStartRl && !o.evaluate) {
    throw rlmpc_examples::UsageError("--base offset-free: the base input of RL + MPC; not with --arch warm "
                                     "(Warm Start RL's actor drives the plant alone)");
  }
  if (w.full && cli.count("--episodes") == 0) o.run.lab_episodes = 300;
  if (w.full && cli.count("--pretrain") == 0) o.run.pretrain_episodes = 50;
  if (w.ddpg) o.run.td3 = false;
  if (w.no_shield) o.run.shield = false;
  if (w.shield_linear) o.run.shield_nonlinear = false;
  if (w.keep_last) o.run.checkpoint.selection = Selection::Last;
  if (w.denormals) o.run.flush_denormals = false;
  if (o.plant == "heavy") o.run.lab = rlmpc::heavy_lab_profile<double>();
  o.run.offset_free_base = w.base == "offset-free";
  o.run.offset_free.state_noise = Eigen::Matrix4d::Identity() * w.of_state_noise;
  o.run.offset_free.disturbance_noise(0, 0) = w.of_disturbance_noise;
  o.run.offset_free.measurement_noise = Eigen::Matrix4d::Identity() * w.of_measurement_noise;
  o.out = w.out;
  o.nnmpc = w.nnmpc;
}

// Stand-in NNMPC: u = 12 tanh(-K (x - [c0 0 0 0]) / 12), K the discrete LQR gain of the
// nominal model with the paper's weights, as two ReLU units of a 10-128-1 network
// (control/lqr_network.hpp), with an input normalisation of the typical magnitudes (so the
// actor inherits a sensible one).
inline Net stand_in_nnmpc() {
  const auto paper = rlmpc::qube_paper_mpc_settings<double>();
  const auto k = rlmpc::discrete_lqr_gain(rlmpc::discretize_zoh(rlmpc::QubeServo2<double>().linearized(), rlmpc::kQubePaperSampleTime),
                                          paper.state_weight, paper.input_weight);
  Net::Input scale;
  scale << 1.0f, 5.0f, 0.2f, 0.1f, 1, 1, 1, 1, 1, 1;
  return rlmpc::lqr_tracking_network<Net>(k, 12.0f, scale);
}

// The NNMPC of --nnmpc, or the stand-in with --stand-in-nnmpc (never as a substitute for a file
// that is missing or does not load: those are usage errors naming the flag).
inline Net load_nnmpc(const Options& o, bool stand_in) {
  if (stand_in) {
    std::printf("NNMPC: the stand-in (--stand-in-nnmpc: LQR tracking law as a 10-128-1 network)\n");
    return stand_in_nnmpc();
  }
  rlmpc_examples::require_input_file(o.nnmpc, "--nnmpc");
  Net net;
  try {
    rlmpc::load_weights(net, o.nnmpc.string());
  } catch (const std::exception& e) {
    const std::string what = e.what();  // the loader's messages usually name the file already
    throw rlmpc_examples::UsageError(what.find(o.nnmpc.string()) != std::string::npos
                                         ? "--nnmpc " + what
                                         : "--nnmpc " + o.nnmpc.string() + ": " + what);
  }
  std::printf("NNMPC weights: %s\n", o.nnmpc.string().c_str());
  return net;
}

}  // namespace train_rlmpc
