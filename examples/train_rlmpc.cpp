// train_rlmpc: the paper's RLMPC training (Algorithm 1) and the Table III analog.
//
// Training (default): critic pre-training in simulation on the nominal QUBE-Servo 2 model (the
// actor frozen, the NNMPC-initialised policy drives), then transfer of the critic and the actor
// to the "real world", the simulated QUBE with the lab mismatch profile (io/lab_profile.hpp),
// where both learn. Episodes of 7 s at Ts = 0.01 s, sin(t) with a random phase per episode, one
// DDPG update per control step after the warm-up, the safety supervisor resetting the plant
// with the NNMPC between episodes. A progress line per episode; returns as CSV; actor and
// critic weights saved.
//
//   train_rlmpc [--arch warm|plus] [--full | --episodes N] [--pretrain N] [--seed S]
//               [--out DIR] [--nnmpc FILE] [--quiet]
//   train_rlmpc --evaluate [--full | --episodes N] [--seeds K] [--first-seed S] [--out DIR] [--nnmpc FILE]
//   selection of the deployed actor: [--select eval|return|last] [--eval-every N] [--eval-phases K]
//   diagnosis: [--trace-eval [--trace-amplitude A]...] (every evaluation's cost, also on A sin(t))
//
// --evaluate: the Table III analog on the lab plant. MPC, NNMPC, Warm Start RL and RL + MPC
// track 0.5, 0.8, 1.0, 1.2, 1.4 sin(t) from x = 0 for 14 s; J_ac over 7-14 s on the true state
// (eval/average_cost.hpp); RL trained on sin(t) only, once per seed (K seeds, default 5); the
// table shows the mean over seeds and the spread (min..max). The 7-14 s trajectories of the
// first seed and every run's episode returns go to --out as CSV.
//
// Defaults are short for CI: 3 pre-training and 5 lab episodes. --full: 50 + 300.
// The deployed actor (saved, evaluated): the one with the lowest mean cost over noise-free
// evaluation episodes on the training reference sin(t) at 3 phases, every 10 lab episodes
// (--select eval, default; docs/rlmpc.md "Checkpoint selection"), --select return (best
// 10-episode mean training return) or --select last. RL + MPC's learner is rolled back to the
// best evaluated one when an evaluation costs more than 1.1 x the best, and its actor's step is
// halved (--revert 0.1 --revert-lr 0.5; --revert 0: off; Warm Start RL: --warm-revert, off).
// Safety and speed (docs/rlmpc.md, "Recovery shield" and "Speed"): the recovery shield with the
// nonlinear nominal model and a 0.5 rad/s recovery reference, Warm Start RL's actor anchored to
// the NNMPC (--anchor 1000), the 11-128-1 critic with TD3, subnormals flushed to zero; each is a
// flag (--no-shield, --shield-linear, --recovery-rate inf, --anchor 0, --critic 2, --ddpg,
// --denormals) so that every choice can be re-measured; --trace prints the states before a fault.
// The NNMPC: --nnmpc FILE (an rlmpc weight file of the 10-128-1 float network), default
// examples/weights/nnmpc_qube_float.rlw; a missing or unreadable file is an error (exit 2).
// --stand-in-nnmpc: a stand-in instead (an LQR tracking law written as a 10-128-1 network,
// printed as such), for a plant whose NNMPC is not trained yet.
// Flags: --help lists them with their ranges; --config FILE reads them from a TOML/INI file
// (examples/config/table3.toml: the Table III run), --print-config prints the settings.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include <rlmpc/control/lqr_network.hpp>
#include <rlmpc/control/rl_plus_mpc.hpp>
#include <rlmpc/control/rlmpc_trainer.hpp>
#include <rlmpc/control/warm_start_rl.hpp>
#include <rlmpc/eval/average_cost.hpp>
#include <rlmpc/eval/csv_log.hpp>
#include <rlmpc/io/lab_profile.hpp>
#include <rlmpc/io/simulated_qube.hpp>
#include <rlmpc/io/state_estimator.hpp>
#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/nn/flush_denormals.hpp>
#include <rlmpc/nn/weight_file.hpp>
#include <rlmpc/reference/horizon_window.hpp>
#include <rlmpc/rl/ddpg.hpp>

#include "cli.hpp"

namespace {

using Net = rlmpc::DdpgActor<float, 10, 1, 128>;  // = the NNMPC's 10-128-1 network
using CriticTwoHidden = rlmpc::DdpgCritic<float, 10, 1, 128>;
using CriticOneHidden = rlmpc::DdpgCriticOneHidden<float, 10, 1, 128>;
constexpr int kCapacity = 1 << 18;
constexpr int kBatch = 64;
template <typename Critic>
using Learner = rlmpc::Ddpg<float, Net, Critic, kCapacity, kBatch>;
template <typename Critic>
using Trainer = rlmpc::RlmpcTrainer<Learner<Critic>, Net>;
using Arch = rlmpc::RlmpcArchitecture;
using Plant = rlmpc::SimulatedQube<double>;

// Which of the lab actors a run deploys (docs/rlmpc.md, "Checkpoint selection"): online DDPG
// improves and then drifts, so the final actor is rarely the best one seen.
enum class Selection {
  Evaluation,  // lowest cost of a noise-free evaluation episode every eval_every lab episodes
  Return,      // best mean training return of 10 consecutive lab episodes
  Last,        // the final actor
};

struct Options {
  Arch arch = Arch::RlPlusMpc;
  bool evaluate = false;
  int episodes = 5;
  int pretrain = 3;
  int seeds = 5;
  int first_seed = 1;           // --evaluate: seeds first_seed .. first_seed + seeds - 1 (--first-seed)
  std::uint64_t seed = 1;
  bool quiet = false;
  bool td3 = true;              // TD3's twin critics, smoothing and delayed actor (--ddpg: plain DDPG)
  float actor_lr = 1e-5f;       // Adam step of the actor in the lab
  float critic_lr = 1e-3f;      // --critic-lr: Adam step of the critic(s)
  float tau = 0.005f;           // --tau: soft target update
  float reward_scale = 0.1f;    // rewards are stored x this (critic scale)
  float lookahead = 0.0f;       // soft-range lookahead [s] (0: the paper's table)
  bool shield = true;           // recovery shield (control/recovery_shield.hpp); --no-shield: off
  int shield_horizon = 50;      // its prediction horizon [steps]
  float recovery_rate = 0.5f;   // [rad/s] of the recovery reference (--recovery-rate inf: the paper's reset)
  float shield_alpha = 0.45f;   // limits of its predicted fallback trajectory [rad]
  float shield_theta = 1.8f;
  bool shield_nonlinear = true; // nonlinear nominal model in the shield (--shield-linear: A, B)
  bool trace = false;           // --trace: print the last plant states before a fault
  Selection select = Selection::Evaluation;  // which lab actor is deployed (--select eval|return|last)
  int eval_every = 10;          // --select eval: lab episodes between two evaluation episodes
  double eval_phase = 1.0;      // [rad] phase of the evaluation episode's sin reference (Table III uses 0)
  int eval_phases = 3;          // --eval-phases K: the selection cost is the mean over K phases
                                // eval_phase + 2 pi k / K (K episodes per evaluation; 1: session 3's rule)
  double actor_lr_decay = 0;    // --actor-lr-decay T: lab actor step lr / (1 + episode / T) (0: constant)
  double revert = 0.1;          // --revert F, RL + MPC: an evaluation costing > (1 + F) x the best so far
                                // restores the best learner (Ddpg::restore) and scales the actor's step
                                // (0: never; docs/rlmpc.md "Rolling back a drifting learner")
  double warm_revert = 0;       // --warm-revert F: the same for Warm Start RL (off: it lost 1-3 points)
  double revert_lr = 0.5;       // --revert-lr G: the actor's step is multiplied by G at each revert
  bool trace_eval = false;      // --trace-eval: print every evaluation episode's cost
  std::vector<double> trace_amplitudes;  // --trace-amplitude A (repeatable): with --trace-eval, also
                                         // print J on A sin(t) (diagnosis only, never selects)
  float anchor = 1000.0f;       // actor anchor weight (DdpgSettings::anchor_weight), Warm Start RL
  float plus_anchor = 0.0f;     // the same for RL + MPC's correction (anchor: the initial ~0 correction)
  float warm_actor_lr = 1e-5f;  // Adam step of the Warm Start RL actor in the lab
  int critic_layers = 1;        // hidden layers of the critic: 1 (1x128, default: docs/rlmpc.md) or 2 (2x128)
  bool flush_denormals = true;  // FTZ/DAZ on (x86); --denormals keeps IEEE subnormals
  int updates_per_step = 1;     // learner updates per training step (0: profile the loop without learning)
  int progress_every = 25;      // --evaluate, unless --quiet: a line on stderr every N episodes of a run
  std::string progress_label;   // its "architecture seed" prefix
  std::filesystem::path out = "build/results/rlmpc";
  std::filesystem::path nnmpc = std::filesystem::path(RLMPC_SOURCE_DIR) / "examples/weights/nnmpc_qube_float.rlw";
};

// The longest runs the flags allow (each lab episode is 7 s of simulated time, ~0.05 s of CPU).
constexpr int kMaxEpisodes = 100000;
constexpr int kMaxSeeds = 1000;

// Flags whose meaning is "off" (the Options fields say what they switch off).
struct Switches {
  bool full = false, ddpg = false, no_shield = false, shield_linear = false, keep_last = false,
       denormals = false, stand_in = false, print_config = false;
  std::string out = Options().out.string();
  std::string nnmpc = Options().nnmpc.string();
};

// Every flag, with its description, default and range (the config file uses the same names).
void add_flags(CLI::App& app, Options& o, Switches& w) {
  using rlmpc_examples::add_number;
  using rlmpc_examples::closed;
  using rlmpc_examples::left_open;
  using rlmpc_examples::Infinity;
  app.set_config("--config", "", "read the flags below from a TOML/INI file (key = value, the flag names "
                 "without --; examples/config/table3.toml); the command line wins")
      ->type_name("FILE");
  app.allow_config_extras(CLI::config_extras_mode::error);
  app.add_flag("--print-config", w.print_config, "print the settings (TOML, usable as --config) and exit")
      ->configurable(false);
  app.add_flag("--evaluate", o.evaluate, "the Table III analog: MPC, NNMPC and both RL architectures on 5 amplitudes");
  rlmpc_examples::add_choice(app, "--arch", o.arch, {{"warm", Arch::WarmStartRl}, {"plus", Arch::RlPlusMpc}},
                             "architecture trained (not with --evaluate, which trains both)");
  app.add_flag("--full", w.full, "the paper's run: 50 simulation + 300 lab episodes (unless given)");
  add_number(app, "--episodes", o.episodes, "lab episodes (7 s each)", closed(1, kMaxEpisodes));
  add_number(app, "--pretrain", o.pretrain, "simulation episodes of critic pre-training", closed(0, kMaxEpisodes));
  add_number(app, "--seed", o.seed, "seed of a training run",
             closed<std::uint64_t>(0, std::numeric_limits<std::uint64_t>::max()));
  add_number(app, "--seeds", o.seeds, "--evaluate: training runs per architecture", closed(1, kMaxSeeds));
  add_number(app, "--first-seed", o.first_seed, "--evaluate: the seeds are first-seed .. first-seed + seeds - 1",
             closed(0, 1000000000));
  app.add_option("--out", w.out, "directory of the CSV and weight files (created if its parent exists)")
      ->type_name("DIR");
  app.add_option("--nnmpc", w.nnmpc, "the NNMPC weight file (10-128-1 float network)")->type_name("FILE");
  app.add_flag("--stand-in-nnmpc", w.stand_in, "use an LQR tracking law written as a 10-128-1 network instead "
               "of an NNMPC file (not with --nnmpc)");
  app.add_flag("--quiet", o.quiet, "no per-episode lines (--evaluate: no progress lines on stderr)");
  add_number(app, "--progress-every", o.progress_every, "--evaluate: a progress line on stderr every N episodes (0: none)",
             closed(0, kMaxEpisodes));
  // The learner.
  app.add_flag("--ddpg", w.ddpg, "plain DDPG instead of TD3 (twin critics, smoothing, delayed actor)");
  add_number(app, "--critic", o.critic_layers, "hidden layers of the critic (1x128 or 2x128)", closed(1, 2));
  add_number(app, "--actor-lr", o.actor_lr, "Adam step of the RL + MPC actor in the lab", closed(0.0f, 1.0f));
  add_number(app, "--warm-actor-lr", o.warm_actor_lr, "Adam step of the Warm Start RL actor in the lab", closed(0.0f, 1.0f));
  add_number(app, "--critic-lr", o.critic_lr, "Adam step of the critic(s)", left_open(0.0f, 1.0f));
  add_number(app, "--tau", o.tau, "soft target update factor", left_open(0.0f, 1.0f));
  add_number(app, "--reward-scale", o.reward_scale, "rewards are stored times this (critic scale)", left_open(0.0f, 1000.0f));
  add_number(app, "--anchor", o.anchor, "Warm Start RL: weight of the actor's anchor to the NNMPC (0: off)",
             closed(0.0f, 1e6f));
  add_number(app, "--plus-anchor", o.plus_anchor, "RL + MPC: weight of the anchor to the initial correction",
             closed(0.0f, 1e6f));
  add_number(app, "--actor-lr-decay", o.actor_lr_decay, "actor step lr / (1 + episode / T) (0: constant)",
             closed(0.0, 1e9));
  add_number(app, "--updates-per-step", o.updates_per_step, "learner updates per control step (0: no learning)",
             closed(0, 100));
  app.add_flag("--denormals", w.denormals, "keep IEEE subnormals (default: flushed to zero, x86 FTZ/DAZ)");
  // Safety.
  add_number(app, "--lookahead", o.lookahead, "soft-range lookahead [s] (0: the paper's table)", closed(0.0f, 1.0f));
  app.add_flag("--no-shield", w.no_shield, "no recovery shield");
  add_number(app, "--shield-horizon", o.shield_horizon, "prediction horizon of the shield [steps]", closed(1, 1000));
  add_number(app, "--shield-alpha", o.shield_alpha, "alpha limit of the shield's fallback prediction [rad] (hard limit 0.5)",
             left_open(0.0f, 0.5f));
  add_number(app, "--shield-theta", o.shield_theta, "theta limit of the shield's fallback prediction [rad] (hard limit 2)",
             left_open(0.0f, 2.0f));
  app.add_flag("--shield-linear", w.shield_linear, "the shield predicts with the linear model A, B (default: nonlinear)");
  add_number(app, "--recovery-rate", o.recovery_rate, "rate of the recovery reference [rad/s] (inf: the paper's reset)",
             left_open(0.0f, std::numeric_limits<float>::infinity()), Infinity::Allowed);
  app.add_flag("--trace", o.trace, "print the last plant states before a fault or a soft violation");
  // Selection of the deployed actor and rollback.
  rlmpc_examples::add_choice(app, "--select", o.select,
                             {{"eval", Selection::Evaluation}, {"return", Selection::Return}, {"last", Selection::Last}},
                             "deployed actor: lowest evaluation cost, best 10-episode return, or the last");
  app.add_flag("--keep-last", w.keep_last, "the same as --select last");
  add_number(app, "--eval-every", o.eval_every, "--select eval: lab episodes between two evaluations",
             closed(1, kMaxEpisodes));
  add_number(app, "--eval-phase", o.eval_phase, "phase of the first evaluation episode's sin reference [rad]",
             closed(-7.0, 7.0));
  add_number(app, "--eval-phases", o.eval_phases, "evaluation episodes per evaluation (phases spread over the period)",
             closed(1, 100));
  add_number(app, "--revert", o.revert, "RL + MPC: roll back when an evaluation costs > (1 + F) x the best (0: never)",
             closed(0.0, 100.0));
  add_number(app, "--warm-revert", o.warm_revert, "the same for Warm Start RL (0: never)", closed(0.0, 100.0));
  add_number(app, "--revert-lr", o.revert_lr, "the actor's step is multiplied by G at each rollback",
             left_open(0.0, 1.0));
  app.add_flag("--trace-eval", o.trace_eval, "print every evaluation's cost");
  rlmpc_examples::add_numbers(app, "--trace-amplitude", o.trace_amplitudes,
                              "with --trace-eval, also print J on A sin(t) (repeatable)", closed(0.0, 1.5));
}

// The settings after parsing: the switches applied, --full's episode counts where not given.
void finish(const CLI::App& app, Options& o, const Switches& w) {
  if (w.stand_in && app.count("--nnmpc") > 0 && !w.nnmpc.empty()) {  // (--print-config writes nnmpc = "")
    throw rlmpc_examples::UsageError("--stand-in-nnmpc: not with --nnmpc (which NNMPC is meant?)");
  }
  if (w.full && app.count("--episodes") == 0) o.episodes = 300;
  if (w.full && app.count("--pretrain") == 0) o.pretrain = 50;
  if (w.ddpg) o.td3 = false;
  if (w.no_shield) o.shield = false;
  if (w.shield_linear) o.shield_nonlinear = false;
  if (w.keep_last) o.select = Selection::Last;
  if (w.denormals) o.flush_denormals = false;
  o.out = w.out;
  o.nnmpc = w.nnmpc;
}

// ---- the NNMPC ---------------------------------------------------------------------------

// Stand-in NNMPC: u = 12 tanh(-K (x - [c0 0 0 0]) / 12), K the discrete LQR gain of the
// nominal model with the paper's weights, as two ReLU units of a 10-128-1 network
// (control/lqr_network.hpp), with an input normalisation of the typical magnitudes (so the
// actor inherits a sensible one).
Net stand_in_nnmpc() {
  const auto paper = rlmpc::qube_paper_mpc_settings<double>();
  const auto k = rlmpc::discrete_lqr_gain(rlmpc::discretize_zoh(rlmpc::QubeServo2<double>().linearized(), rlmpc::kQubePaperSampleTime),
                                          paper.state_weight, paper.input_weight);
  Net::Input scale;
  scale << 1.0f, 5.0f, 0.2f, 0.1f, 1, 1, 1, 1, 1, 1;
  return rlmpc::lqr_tracking_network<Net>(k, 12.0f, scale);
}

// The NNMPC of --nnmpc, or the stand-in with --stand-in-nnmpc (never as a substitute for a file
// that is missing or does not load: those are usage errors naming the flag).
Net load_nnmpc(const Options& o, bool stand_in) {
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

// ---- evaluation on the lab plant ---------------------------------------------------------

constexpr double kTs = 0.01;
constexpr int kEvalSteps = 1400;  // 14 s

// The 7-14 s of an evaluation on the true state, written with the library's CSV writer.
using LabLog = rlmpc::ClosedLoopLog<4, 1, double>;
using LabAction = rlmpc::PolicyAction<double, 1>;

// Runs `act(x_estimated, t, ref) -> LabAction` (u = 0 when the policy failed) on a fresh lab
// plant for 14 s from x = 0 on A sin(t + phase); returns J_ac over 7-14 s on the true state;
// fills `log` (7-14 s) if given.
template <typename Act>
double evaluate_lab(Act&& act, double amplitude, LabLog* log, double phase = 0.0) {
  Plant plant(rlmpc::lab_profile<double>());
  plant.reset(Plant::State::Zero());
  rlmpc::StateEstimator<double> estimator;
  estimator.reset(plant.read());
  rlmpc::AverageCost<double> cost(7.0, 14.0, kTs);
  const rlmpc::SineReference<double> ref{amplitude, 1.0, phase, 0.0};
  if (log != nullptr) {
    log->reserve(kEvalSteps);
    log->steps = 0;
  }
  for (int k = 0; k < kEvalSteps; ++k) {
    const double t = k * kTs;
    const Eigen::Vector4d x = estimator.update(plant.read());
    const LabAction action = act(x, t, ref);
    double u = action.u(0);
    if (!std::isfinite(u)) u = 0.0;
    u = std::clamp(u, -15.0, 15.0);
    const Eigen::Vector4d truth = plant.true_state();
    cost.add(t, truth, Eigen::Matrix<double, 1, 1>(u), ref.value(t));
    if (log != nullptr && t >= 7.0 - kTs / 2) {
      const int i = log->steps++;
      log->time(i) = t;
      log->state.col(i) = truth;
      log->input(0, i) = u;
      log->reference(i) = ref.value(t);
      log->status[static_cast<std::size_t>(i)] = action.status;
    }
    plant.step(u);
  }
  return cost.value();
}

// A float network policy on [x, C] evaluated from the double estimate.
template <typename PolicyT>
auto network_actor(PolicyT& policy) {
  return [&policy](const Eigen::Vector4d& x, double t, const rlmpc::SineReference<double>& ref) {
    Eigen::Matrix<float, 6, 1> points;
    for (int j = 0; j < 6; ++j) points(j) = static_cast<float>(ref.value(t + j * 10 * kTs));
    const auto a = policy.act_from_points(x.cast<float>(), points);
    LabAction action;
    action.status = a.status;
    if (a.status == rlmpc::PolicyStatus::Ok) action.u(0) = static_cast<double>(a.u(0));
    return action;
  };
}

// J_ac of a trained actor in its architecture (evaluate_lab).
double evaluate_rl(Arch arch, const Net& nnmpc, const Net& actor, double amplitude, LabLog* log,
                   double phase = 0.0) {
  if (arch == Arch::WarmStartRl) {
    rlmpc::WarmStartRl<Net> policy(actor);
    return evaluate_lab(network_actor(policy), amplitude, log, phase);
  }
  rlmpc::RlPlusMpc<Net, Net> policy(nnmpc, actor);
  return evaluate_lab(network_actor(policy), amplitude, log, phase);
}

// ---- training ------------------------------------------------------------------------------

rlmpc::DdpgSettings<float> learner_settings(Arch arch, std::uint64_t seed, bool train_actor, const Options& o) {
  rlmpc::DdpgSettings<float> s;
  const bool warm = arch == Arch::WarmStartRl;
  s.action_bound = warm ? 15.0f : 3.0f;
  s.discount = 0.99f;
  s.target_smoothing = o.tau;
  s.actor_learning_rate = train_actor ? (warm ? o.warm_actor_lr : o.actor_lr) : 0.0f;
  s.anchor_weight = warm ? o.anchor : o.plus_anchor;
  s.twin_delayed = o.td3;
  s.critic_learning_rate = o.critic_lr;
  s.warmup_steps = 1000;
  s.gradient_clip_norm = 10.0f;
  s.noise.kind = rlmpc::NoiseKind::OrnsteinUhlenbeck;
  s.noise.scale = warm ? 0.02f : 0.1f;  // fractions of the bound: 0.3 V sigma for both
  s.noise.time_step = 0.01f;
  s.noise.episode_decay = 0.99f;
  s.noise.min_scale = warm ? 0.005f : 0.025f;
  s.flush_denormals = o.flush_denormals;
  s.seed = seed;
  return s;
}

// The shield predicts with the controller's own knowledge: the nominal model (nonlinear by
// default, the MPC's linearisation with --shield-linear), never the lab profile's parameters,
// and the plant's actuation delay (the lab rig's one sample, a measurable property of the I/O).
rlmpc::RlmpcTrainerSettings<float> trainer_settings(Arch arch, std::uint64_t seed, const Options& o,
                                                    const rlmpc::SimulatedQubeSettings<double>& plant) {
  rlmpc::RlmpcTrainerSettings<float> s;
  s.architecture = arch;
  s.seed = seed;
  s.reward_scale = o.reward_scale;
  s.updates_per_step = o.updates_per_step;
  s.supervisor.constraints.soft_lookahead = o.lookahead;
  s.shield.enabled = o.shield;
  s.recovery_reference_rate = o.recovery_rate;
  s.shield.horizon = o.shield_horizon;
  s.shield.alpha_limit = o.shield_alpha;
  s.shield.theta_limit = o.shield_theta;
  s.shield.actuation_delay = plant.actuation_delay > 0 ? 1 : 0;
  const auto model = rlmpc::discretize_zoh(rlmpc::QubeServo2<double>().linearized(), kTs).cast<float>();
  s.shield.a = model.A;
  s.shield.b = model.B;
  s.shield.nonlinear = o.shield_nonlinear;
  s.shield.sample_time = static_cast<float>(kTs);
  return s;
}

// Closed-loop observations of the NNMPC on the nominal model (sin references of several
// amplitudes and phases): where the warm-started actor must reproduce it.
Eigen::Matrix<float, 10, Eigen::Dynamic> nnmpc_observations(const Net& nnmpc) {
  std::vector<Eigen::Matrix<float, 10, 1>> samples;
  rlmpc::RandomEngine rng(12345);
  for (int run = 0; run < 12; ++run) {
    Plant plant;  // nominal
    plant.reset(Plant::State::Zero());
    const rlmpc::SineReference<double> ref{0.3 + 1.2 * rng.uniform(), 1.0, 6.283 * rng.uniform(), 0.0};
    for (int k = 0; k < 700; ++k) {
      const double t = k * kTs;
      Eigen::Matrix<float, 10, 1> s;
      s.head<4>() = plant.true_state().cast<float>();
      for (int j = 0; j < 6; ++j) s(4 + j) = static_cast<float>(ref.value(t + j * 10 * kTs));
      samples.push_back(s);
      plant.step(static_cast<double>(nnmpc.forward(s)(0)));
    }
  }
  Eigen::Matrix<float, 10, Eigen::Dynamic> m(10, static_cast<Eigen::Index>(samples.size()));
  for (std::size_t j = 0; j < samples.size(); ++j) m.col(static_cast<Eigen::Index>(j)) = samples[j];
  return m;
}

// The plant with a ring of its last true states and written voltages, printed (--trace) after
// a fault or a soft/predicted violation: what the fallback faced.
struct TracingPlant {
  static constexpr int kKeep = 40;
  Plant& plant;
  std::array<Eigen::Vector4d, kKeep> truth{};
  std::array<double, kKeep> voltage{};
  long steps = 0;
  rlmpc::Measurement<double> read() noexcept { return plant.read(); }
  rlmpc::IoStatus step(double u) noexcept {
    truth[static_cast<std::size_t>(steps % kKeep)] = plant.true_state();
    voltage[static_cast<std::size_t>(steps % kKeep)] = u;
    ++steps;
    return plant.step(u);
  }
  void print() const {
    for (long k = std::max(0L, steps - kKeep); k < steps; ++k) {
      const auto& x = truth[static_cast<std::size_t>(k % kKeep)];
      std::printf("    k %ld  x = [%7.3f %7.3f %8.3f %8.3f]  u %7.3f\n", k, x(0), x(1), x(2), x(3),
                  voltage[static_cast<std::size_t>(k % kKeep)]);
    }
  }
};

struct TrainingRun {
  Net actor;              // the deployed actor (Options::select)
  long kept_episode = 0;  // the lab episode after which `actor` was taken
  int reverts = 0;        // --revert: how often the learner was rolled back to the best one
  // --select eval: the best and the last selection cost (how far the final learner is from the
  // best one it passed: the learner's convergence), NaN otherwise.
  double best_cost = std::numeric_limits<double>::quiet_NaN();
  double final_cost = std::numeric_limits<double>::quiet_NaN();
  std::vector<rlmpc::EpisodeSummary<float>> pretrain_returns, lab_returns;
  rlmpc::SupervisorCounters lab_counters, sim_counters;
  bool fault = false;
  double seconds = 0;
  long updates = 0;
};

void print_episode(const char* phase, const rlmpc::EpisodeSummary<float>& e,
                   const std::vector<rlmpc::EpisodeSummary<float>>& history, long total,
                   const rlmpc::SupervisorCounters& c, double elapsed) {
  double mean10 = 0;
  const std::size_t n = std::min<std::size_t>(10, history.size());
  for (std::size_t i = history.size() - n; i < history.size(); ++i) mean10 += history[i].episode_return / n;
  const double eta = history.empty() ? 0.0 : elapsed / history.size() * (total - static_cast<long>(history.size()));
  std::printf("%s episode %4ld/%ld  return %9.2f  mean10 %9.2f  steps %3d%s  soft %ld shield %ld hard %ld  loss %.3g  ETA %.0f s\n",
              phase, e.index + 1, total, e.episode_return, mean10, e.steps,
              e.predicted_violation ? " (shield)" : (e.soft_violation ? " (soft violation)" : ""), c.soft_violations,
              c.predicted_violations, c.hard_violations, static_cast<double>(e.critic_loss), eta);
  std::fflush(stdout);
}

// --evaluate's runs print no episode lines: a line on stderr every progress_every episodes instead.
void print_progress(const Options& o, const char* phase, std::size_t done, int total, double elapsed) {
  if (o.progress_label.empty() || o.progress_every <= 0) return;
  if (done % static_cast<std::size_t>(o.progress_every) != 0 && done != static_cast<std::size_t>(total)) return;
  std::fprintf(stderr, "  [%s] %s episode %zu/%d, %.1f s\n", o.progress_label.c_str(), phase, done, total, elapsed);
}

// One training run; saves the lab critic to `critic_file` if given.
template <typename Critic>
TrainingRun train(Arch arch, const Net& nnmpc, const Eigen::Matrix<float, 10, Eigen::Dynamic>& observations,
                  const Options& o, std::uint64_t seed, const std::filesystem::path* critic_file) {
  using LearnerT = Learner<Critic>;
  using TrainerT = Trainer<Critic>;
  TrainingRun run;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const long max_steps = 200000000;
  Net initial_actor;
  Critic critic;
  {
    // 1. Simulation: the nominal model, the actor frozen, the critic learns Q of the initial policy.
    auto sim = std::make_unique<LearnerT>(learner_settings(arch, seed, false, o));
    sim->set_observation_normalization(nnmpc.input_offset(), nnmpc.input_scale());
    if (arch == Arch::WarmStartRl) sim->set_actor(rlmpc::warm_start_actor(nnmpc, 15.0f, observations));
    Plant plant(rlmpc::nominal_profile<double>());
    TrainerT trainer(trainer_settings(arch, seed, o, rlmpc::nominal_profile<double>()), nnmpc, *sim);
    if (o.pretrain > 0) {
      const auto mode = trainer.run(plant, o.pretrain, max_steps, [&](const rlmpc::EpisodeSummary<float>& e) {
        run.pretrain_returns.push_back(e);
        if (!o.quiet) print_episode("sim", e, run.pretrain_returns, o.pretrain, trainer.supervisor().counters(), elapsed());
        print_progress(o, "sim", run.pretrain_returns.size(), o.pretrain, elapsed());
      });
      run.fault = run.fault || mode == rlmpc::SupervisorMode::Fault;
    }
    run.sim_counters = trainer.supervisor().counters();
    critic = sim->critic();
    initial_actor = sim->actor();
    run.updates += sim->critic_updates();
  }
  // 2. Transfer to the lab plant: critic and actor copied, a fresh replay buffer and optimiser.
  auto lab = std::make_unique<LearnerT>(learner_settings(arch, seed + 1000, true, o));
  lab->set_observation_normalization(nnmpc.input_offset(), nnmpc.input_scale());
  lab->set_actor(initial_actor);
  if (o.pretrain > 0) lab->set_critic(critic);
  Plant plant(rlmpc::lab_profile<double>());
  TrainerT trainer(trainer_settings(arch, seed + 1000, o, rlmpc::lab_profile<double>()), nnmpc, *lab);
  const double lab_start = elapsed();
  TracingPlant traced{plant};
  // Checkpoint: online DDPG drifts after it has improved (docs/rlmpc.md), so the deployed actor is
  // chosen among the lab actors. Selection::Evaluation: every eval_every episodes the current
  // actor runs eval_phases noise-free 14 s episodes on the lab plant (from rest, sin(t + phase)
  // for phases spread over the period, nothing learned; in the lab extra episodes between two
  // training episodes) and the one with the lowest mean J over 7-14 s is kept: one phase is a
  // noisy estimate of the training reference's cost, and the minimum over 31 noisy estimates
  // favours a lucky actor (session 4's 0.5 sin(t) miss). The initial (episode 0) and the final actor included,
  // so a run never deploys an actor that evaluated worse than the one it started from. Selection::Return:
  // the end of the best window of 10 lab episodes by mean training return (no extra episodes).
  auto selection_cost = [&](const Net& actor) {
    double j = 0;
    for (int k = 0; k < o.eval_phases; ++k) {
      const double phase = o.eval_phase + 2.0 * std::numbers::pi * k / o.eval_phases;
      j += evaluate_rl(arch, nnmpc, actor, 1.0, nullptr, phase) / o.eval_phases;
    }
    return j;
  };
  double best_score = o.select == Selection::Evaluation
                          ? selection_cost(initial_actor)
                          : -std::numeric_limits<double>::infinity();
  run.actor = initial_actor;
  // --revert / --warm-revert: the learner state of the best evaluation so far, to roll back to.
  const double revert = arch == Arch::WarmStartRl ? o.warm_revert : o.revert;
  auto best_learner = std::make_unique<typename LearnerT::Checkpoint>();
  lab->save(*best_learner);
  double actor_lr_scale = 1.0;  // product of the --revert-lr factors so far
  // --trace-amplitude: the cost on other references, printed next to the selection's (diagnosis).
  auto trace_other_amplitudes = [&](const Net& actor) {
    for (double a : o.trace_amplitudes) std::printf("  %.1f sin(t): %.4f", a, evaluate_rl(arch, nnmpc, actor, a, nullptr));
    std::printf("\n");
  };
  if (o.trace_eval && o.select == Selection::Evaluation) {
    std::printf("  eval episode 0: J %.4f", best_score);
    trace_other_amplitudes(initial_actor);
  }
  const auto mode = trainer.run(traced, o.episodes, max_steps, [&](const rlmpc::EpisodeSummary<float>& e) {
    run.lab_returns.push_back(e);
    const std::size_t n = run.lab_returns.size();
    if (o.select == Selection::Return && n >= 10) {
      double mean10 = 0;
      for (std::size_t i = n - 10; i < n; ++i) mean10 += run.lab_returns[i].episode_return / 10.0;
      if (mean10 > best_score) {
        best_score = mean10;
        run.actor = lab->actor();
        run.kept_episode = static_cast<long>(n);
      }
    }
    if (o.select == Selection::Evaluation &&
        (n % static_cast<std::size_t>(o.eval_every) == 0 || n == static_cast<std::size_t>(o.episodes))) {
      const double j = selection_cost(lab->actor());
      run.final_cost = j;
      if (o.trace_eval) {
        std::printf("  eval episode %zu: J %.4f%s", n, j, j < best_score ? " (best)" : "");
        trace_other_amplitudes(lab->actor());
      }
      if (j < best_score) {
        best_score = j;
        run.actor = lab->actor();
        run.kept_episode = static_cast<long>(n);
        lab->save(*best_learner);
      } else if (revert > 0 && j > (1.0 + revert) * best_score) {
        // The learner drifted (docs/rlmpc.md): continue from the best one, with a smaller actor step.
        lab->restore(*best_learner);
        actor_lr_scale *= o.revert_lr;
        ++run.reverts;
        if (o.trace_eval) std::printf("  reverted to the learner of episode %ld\n", run.kept_episode);
      }
    }
    // The actor's step for the next episode: --actor-lr-decay's schedule times the --revert-lr
    // factors so far (one place, after a revert too).
    if (o.actor_lr_decay > 0 || actor_lr_scale != 1.0) {
      const double decay = o.actor_lr_decay > 0 ? 1.0 + static_cast<double>(n) / o.actor_lr_decay : 1.0;
      const double lr = lab->settings().actor_learning_rate * actor_lr_scale / decay;
      lab->set_learning_rates(static_cast<float>(lr), lab->critic_learning_rate());
    }
    if (o.trace && e.soft_violation) {
      std::printf("  episode %ld ended by a %s:\n", e.index + 1, e.predicted_violation ? "shield intervention" : "soft violation");
      traced.print();
    }
    if (!o.quiet) print_episode("lab", e, run.lab_returns, o.episodes, trainer.supervisor().counters(), elapsed() - lab_start);
    print_progress(o, "lab", n, o.episodes, elapsed());
  });
  run.fault = run.fault || mode == rlmpc::SupervisorMode::Fault;
  if (mode == rlmpc::SupervisorMode::Fault) {
    const auto& x = trainer.last_observation();
    std::printf("  lab run stopped (%s) at x = [%.3f %.3f %.3f %.3f] after %zu episodes\n",
                rlmpc::to_string(trainer.status()), x(0), x(1), x(2), x(3), run.lab_returns.size());
    if (o.trace) traced.print();
  }
  run.lab_counters = trainer.supervisor().counters();
  if (o.select == Selection::Evaluation) run.best_cost = best_score;
  if (o.select == Selection::Last || (o.select == Selection::Return && run.kept_episode == 0)) {
    run.actor = lab->actor();
    run.kept_episode = static_cast<long>(run.lab_returns.size());
  }
  if (critic_file != nullptr) rlmpc::save_weights(lab->critic(), critic_file->string());
  run.updates += lab->critic_updates();
  run.seconds = elapsed();
  return run;
}

TrainingRun train_any(Arch arch, const Net& nnmpc, const Eigen::Matrix<float, 10, Eigen::Dynamic>& observations,
                      const Options& o, std::uint64_t seed, const std::filesystem::path* critic_file) {
  return o.critic_layers == 1 ? train<CriticOneHidden>(arch, nnmpc, observations, o, seed, critic_file)
                              : train<CriticTwoHidden>(arch, nnmpc, observations, o, seed, critic_file);
}

void write_returns(const TrainingRun& run, const std::filesystem::path& path) {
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
  if (!f) throw std::runtime_error("writing " + path.string() + " failed");
}

const char* selection_name(Selection s) {
  switch (s) {
    case Selection::Evaluation: return "lowest cost of the evaluation episodes";
    case Selection::Return: return "best 10-episode mean return";
    case Selection::Last: return "the final one";
  }
  return "?";
}

const char* arch_file(Arch a) { return a == Arch::WarmStartRl ? "warm" : "plus"; }

// "rlmpc_<arch>_seed<seed>_<what>" (snprintf: g++ 12 -O3 warns falsely on chained string +).
std::string run_file(Arch a, std::uint64_t seed, const char* what) {
  char name[96];
  std::snprintf(name, sizeof name, "rlmpc_%s_seed%llu_%s", arch_file(a), static_cast<unsigned long long>(seed), what);
  return name;
}

// Evaluates one trained actor on the lab plant for every amplitude.
std::vector<double> evaluate_actor(Arch arch, const Net& nnmpc, const Net& actor, const std::vector<double>& amplitudes,
                                   const std::filesystem::path* traj_dir) {
  std::vector<double> j;
  for (double a : amplitudes) {
    LabLog log;
    const double value = evaluate_rl(arch, nnmpc, actor, a, traj_dir ? &log : nullptr);
    if (traj_dir) {
      char name[64];
      std::snprintf(name, sizeof name, "trajectory_%s_%.1fsin.csv", arch_file(arch), a);
      rlmpc::write_csv(log, *traj_dir / name);
    }
    j.push_back(value);
  }
  return j;
}

int train_or_evaluate(const Options& o, bool stand_in) {
  // Flush subnormals to zero for the whole run, not only inside the learner's update (which
  // does so itself, DdpgSettings::flush_denormals): the tiny outputs of the near-zero last
  // layers reach the subnormal range in the forward passes of the simulation too.
  const rlmpc::ScopedFlushDenormals flush(o.flush_denormals);
  const Net nnmpc = load_nnmpc(o, stand_in);
  const auto observations = nnmpc_observations(nnmpc);
  {
    const Net warm = rlmpc::warm_start_actor(nnmpc, 15.0f, observations);
    double worst = 0, mean = 0;
    for (Eigen::Index j = 0; j < observations.cols(); ++j) {
      const Eigen::Matrix<float, 10, 1> s = observations.col(j);
      const double e = std::abs(warm.forward(s)(0) - nnmpc.forward(s)(0));
      worst = std::max(worst, e);
      mean += e / static_cast<double>(observations.cols());
    }
    std::printf("warm start (15 V actor from the 12 V NNMPC) on %ld closed-loop samples: mean |du| %.4f V, worst %.4f V\n",
                static_cast<long>(observations.cols()), mean, worst);
  }

  if (!o.evaluate) {
    std::printf("training %s: %d simulation + %d lab episodes, seed %llu\n", rlmpc::to_string(o.arch), o.pretrain,
                o.episodes, static_cast<unsigned long long>(o.seed));
    const std::filesystem::path critic_file = o.out / run_file(o.arch, o.seed, "critic.rlw");
    const TrainingRun run = train_any(o.arch, nnmpc, observations, o, o.seed, &critic_file);
    write_returns(run, o.out / run_file(o.arch, o.seed, "returns.csv"));
    rlmpc::save_weights(run.actor, (o.out / run_file(o.arch, o.seed, "actor.rlw")).string());
    const long lab_steps = static_cast<long>(run.lab_returns.size());
    std::printf("done in %.2f s (%ld updates, %.1f us per control step incl. update); lab: %ld episodes, %ld soft "
                "violations, %ld shield interventions, %ld hard violations%s\n",
                run.seconds, run.updates, 1e6 * run.seconds / std::max<long>(1, run.lab_counters.training_steps + run.lab_counters.recovery_steps + run.sim_counters.training_steps + run.sim_counters.recovery_steps),
                lab_steps, run.lab_counters.soft_violations, run.lab_counters.predicted_violations,
                run.lab_counters.hard_violations, run.fault ? " FAULT" : "");
    const std::vector<double> amps{1.0};
    const double j_rl = evaluate_actor(o.arch, nnmpc, run.actor, amps, nullptr)[0];
    rlmpc::WarmStartRl<Net> nn_policy(nnmpc);  // the NNMPC itself: u = network(s)
    const double j_nn = evaluate_lab(network_actor(nn_policy), 1.0, nullptr);
    std::printf("lab plant, sin(t), J_ac 7-14 s: NNMPC %.4f, %s %.4f (%+.1f %%)\n", j_nn, rlmpc::to_string(o.arch),
                j_rl, 100.0 * (j_rl - j_nn) / j_nn);
    std::printf("deployed actor: after lab episode %ld (%s), %d reverts\n", run.kept_episode, selection_name(o.select), run.reverts);
    std::printf("wrote %s/%s\n", o.out.string().c_str(), run_file(o.arch, o.seed, "{returns.csv,actor.rlw,critic.rlw}").c_str());
    return run.fault ? 1 : 0;
  }

  // ---- Table III analog ----
  const std::vector<double> amplitudes{0.5, 0.8, 1.0, 1.2, 1.4};
  std::vector<double> j_mpc, j_nnmpc;
  {
    const rlmpc::QubeServo2<double> qube;
    auto mpc = std::make_unique<rlmpc::Mpc<4, 1, 50>>(rlmpc::discretize_zoh(qube.linearized(), kTs),
                                                       rlmpc::qube_paper_mpc_settings<double>());
    for (double a : amplitudes) {
      mpc->reset();
      auto window = std::make_unique<Eigen::Matrix<double, 4, 51>>();
      LabLog log;
      j_mpc.push_back(evaluate_lab(
          [&](const Eigen::Vector4d& x, double t, const rlmpc::SineReference<double>& ref) {
            rlmpc::fill_horizon_window(ref, t, kTs, *window);
            LabAction act = mpc->act(x, *window);  // an iteration-capped solve is still feasible
            if (act.status != rlmpc::PolicyStatus::Ok && act.status != rlmpc::PolicyStatus::IterationLimit) {
              act.u.setZero();
            }
            return act;
          },
          a, &log));
      char name[64];
      std::snprintf(name, sizeof name, "trajectory_mpc_%.1fsin.csv", a);
      rlmpc::write_csv(log, o.out / name);
      rlmpc::WarmStartRl<Net> nn_policy(nnmpc);
      j_nnmpc.push_back(evaluate_lab(network_actor(nn_policy), a, &log));
      std::snprintf(name, sizeof name, "trajectory_nnmpc_%.1fsin.csv", a);
      rlmpc::write_csv(log, o.out / name);
    }
  }
  std::vector<std::vector<double>> j_rl[2];
  bool any_fault = false;
  double total_seconds = 0;
  int runs = 0;
  for (int ai = 0; ai < 2; ++ai) {
    const Arch arch = ai == 0 ? Arch::WarmStartRl : Arch::RlPlusMpc;
    for (int s = 0; s < o.seeds; ++s) {
      const std::uint64_t seed = static_cast<std::uint64_t>(o.first_seed + s);
      Options quiet = o;
      quiet.quiet = true;
      if (!o.quiet) quiet.progress_label = std::string(rlmpc::to_string(arch)) + " seed " + std::to_string(seed);
      const TrainingRun run = train_any(arch, nnmpc, observations, quiet, seed, nullptr);
      total_seconds += run.seconds;
      ++runs;
      any_fault = any_fault || run.fault || run.lab_counters.hard_violations > 0 || run.sim_counters.hard_violations > 0;
      write_returns(run, o.out / run_file(arch, seed, "returns.csv"));
      const std::filesystem::path* traj = s == 0 ? &o.out : nullptr;
      j_rl[ai].push_back(evaluate_actor(arch, nnmpc, run.actor, amplitudes, traj));
      double last10 = 0;
      const std::size_t n = std::min<std::size_t>(10, run.lab_returns.size());
      for (std::size_t i = run.lab_returns.size() - n; i < run.lab_returns.size(); ++i) last10 += run.lab_returns[i].episode_return / n;
      std::printf("%-13s seed %d: %.1f s, actor of episode %ld, reverts %d, lab soft violations %ld, shield %ld, hard %ld, first-10 mean return %.1f, last-10 %.1f, selection J best %.4f final %.4f, J_ac sin(t) %.4f\n",
                  rlmpc::to_string(arch), static_cast<int>(seed), run.seconds, run.kept_episode, run.reverts, run.lab_counters.soft_violations,
                  run.lab_counters.predicted_violations, run.lab_counters.hard_violations,
                  [&] {
                    double f = 0;
                    const std::size_t m = std::min<std::size_t>(10, run.lab_returns.size());
                    for (std::size_t i = 0; i < m; ++i) f += run.lab_returns[i].episode_return / m;
                    return f;
                  }(),
                  last10, run.best_cost, run.final_cost, j_rl[ai].back()[2]);
      std::fflush(stdout);
    }
  }
  std::printf("\nTable III analog: lab plant, J_ac over 7-14 s, %s, %d seeds (mean [min..max]), %d+%d episodes%s\n",
              stand_in ? "STAND-IN NNMPC" : "shipped NNMPC", o.seeds, o.pretrain, o.episodes,
              any_fault ? "  (a run faulted!)" : "");
  std::printf("%-10s %8s %8s %7s %26s %7s %26s %7s\n", "f_ref", "MPC", "NNMPC", "%up", "Warm Start RL", "%down", "RL + MPC",
              "%down");
  for (std::size_t i = 0; i < amplitudes.size(); ++i) {
    std::printf("%.1f sin(t) %8.4f %8.4f %+7.2f", amplitudes[i], j_mpc[i], j_nnmpc[i], 100 * (j_nnmpc[i] - j_mpc[i]) / j_mpc[i]);
    for (int ai = 0; ai < 2; ++ai) {
      double mean = 0, lo = 1e300, hi = -1e300;
      for (const auto& v : j_rl[ai]) {
        mean += v[i] / j_rl[ai].size();
        lo = std::min(lo, v[i]);
        hi = std::max(hi, v[i]);
      }
      char cell[64];
      std::snprintf(cell, sizeof cell, "%.4f [%.4f..%.4f]", mean, lo, hi);
      std::printf(" %26s %+7.2f", cell, 100 * (j_mpc[i] - mean) / j_mpc[i]);
    }
    std::printf("\n");
  }
  std::printf("training time: %.1f s per run (mean of %d)\n", total_seconds / runs, runs);
  return any_fault ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  Switches w;
  CLI::App app("The paper's RLMPC training (Algorithm 1): critic pre-training on the nominal model, transfer "
               "to the simulated lab plant; --evaluate: the Table III analog. Exit 1 when a run faulted.",
               "train_rlmpc");
  rlmpc_examples::configure(app);
  app.get_formatter()->column_width(40);
  add_flags(app, o, w);
  return rlmpc_examples::run(app, argc, argv, [&] {
    finish(app, o, w);
    if (w.print_config) {
      // With the stand-in, no NNMPC file (so that the printed settings read back without a conflict).
      if (w.stand_in) app.get_option("--nnmpc")->default_function([] { return std::string(); });
      std::fputs(rlmpc_examples::settings_text(app).c_str(), stdout);
      return 0;
    }
    rlmpc_examples::require_output_directory(app, "--out", o.out);  // before any work
    return train_or_evaluate(o, w.stand_in);
  });
}
