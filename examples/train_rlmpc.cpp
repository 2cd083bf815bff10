// train_rlmpc: the paper's RLMPC training (Algorithm 1) and the Table III analog, as library calls
// (include/rlmpc/control/rlmpc_training_run.hpp, rlmpc_table3.hpp; docs/rlmpc.md, "Running
// Algorithm 1 on your plant").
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
//               [--plant lab|heavy] [--base nnmpc|offset-free]
//               [--of-state-noise W] [--of-disturbance-noise W] [--of-measurement-noise V]
//   selection of the deployed actor: [--select eval|return|last] [--eval-every N] [--eval-phases K]
//   diagnosis: [--trace-eval [--trace-amplitude A]...] (every evaluation's cost, also on A sin(t))
//
// --evaluate: the Table III analog on the lab plant. MPC, the offset-free MPC (issue 18:
// rlmpc::qube_offset_free_settings, its covariances the --of-* flags), NNMPC, Warm Start RL and
// RL + MPC track 0.5, 0.8, 1.0, 1.2, 1.4 sin(t) from x = 0 for 14 s; J_ac over 7-14 s on the true state;
// RL trained on sin(t) only, once per seed (K seeds, default 5); the table shows the mean over
// seeds and the spread (min..max). The 7-14 s trajectories of the first seed and every run's
// episode returns go to --out as CSV. --plant heavy: the second, untuned real world
// (rlmpc::heavy_lab_profile) for the lab phase and every evaluation. --base offset-free: RL + MPC's
// residual actor trained and deployed on top of the offset-free MPC instead of the NNMPC
// (control/rl_base_input.hpp; its column is then "RL + offset-free MPC", files still "plus").
//
// Defaults are short for CI: 3 pre-training and 5 lab episodes. --full: 50 + 300. The deployed
// actor: the lowest mean cost over noise-free evaluation episodes on sin(t) at 3 phases, every
// 10 lab episodes (--select eval; docs/rlmpc.md "Checkpoint selection"), --select return (best
// 10-episode mean training return) or --select last. RL + MPC's learner is rolled back to the
// best evaluated one when an evaluation costs more than 1.1 x the best, and its actor's step is
// halved (--revert 0.1 --revert-lr 0.5; --revert 0: off; Warm Start RL: --warm-revert, off).
// Safety and speed (docs/rlmpc.md, "Recovery shield" and "Speed"): the recovery shield with the
// nonlinear nominal model and a 0.5 rad/s recovery reference, Warm Start RL's actor anchored to
// the NNMPC (--anchor 1000), the 11-128-1 critic with TD3, subnormals flushed to zero; each is a
// flag (--no-shield, --shield-linear, --recovery-rate inf, --anchor 0, --critic 2, --ddpg,
// --denormals); --trace prints the states before a fault. The NNMPC: --nnmpc FILE (default
// examples/weights/nnmpc_qube_float.rlw; a missing or unreadable file: exit 2), or
// --stand-in-nnmpc (an LQR tracking law written as a 10-128-1 network) for a plant whose NNMPC
// is not trained yet. --help lists the flags with their ranges (train_rlmpc_flags.hpp);
// --config FILE reads them from a TOML/INI file (examples/config/table3.toml: the Table III
// run), --print-config prints the settings.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>

#include <rlmpc/control/rlmpc_lab_evaluation.hpp>
#include <rlmpc/control/rlmpc_table3.hpp>
#include <rlmpc/control/rlmpc_training_run.hpp>
#include <rlmpc/control/warm_start_rl.hpp>
#include <rlmpc/nn/flush_denormals.hpp>
#include <rlmpc/nn/weight_file.hpp>

#include "cli.hpp"
#include "train_rlmpc_flags.hpp"
#include "train_rlmpc_report.hpp"

namespace {

using namespace train_rlmpc;

// One run of Algorithm 1 (--arch, --seed): train, save, and compare the deployed actor with the
// NNMPC on the lab plant.
int train_one(const Options& o, const Net& nnmpc, const rlmpc::NnmpcObservations<Net>& observations) {
  std::printf("training %s: %d simulation + %d lab episodes, seed %llu\n", rlmpc::to_string(o.arch),
              o.run.pretrain_episodes, o.run.lab_episodes, static_cast<unsigned long long>(o.seed));
  const auto file = [&](const char* what) { return o.out / rlmpc::rlmpc_run_file_name(o.arch, o.seed, what); };
  Report report(o, nnmpc, o.arch, !o.quiet);
  report.critic_file = file("critic.rlw");
  // Phase 1 (simulation, critic pre-training), phase 2 (the lab plant), checkpoint selection.
  const Run run = rlmpc::run_qube_rlmpc_training(o.arch, nnmpc, observations, o.run, o.seed, report);
  rlmpc::write_returns_csv(run, file("returns.csv"));
  rlmpc::save_weights(run.actor, file("actor.rlw").string());
  const auto& lab = run.lab_counters;
  const auto& sim = run.sim_counters;
  const long steps = lab.training_steps + lab.recovery_steps + sim.training_steps + sim.recovery_steps;
  std::printf("done in %.2f s (%ld updates, %.1f us per control step incl. update); lab: %ld episodes, %ld soft "
              "violations, %ld shield interventions, %ld hard violations%s\n",
              run.seconds, run.updates, 1e6 * run.seconds / std::max<long>(1, steps),
              static_cast<long>(run.lab_returns.size()), lab.soft_violations, lab.predicted_violations,
              lab.hard_violations, run.fault ? " FAULT" : "");
  // The deployed actor against the NNMPC on the lab plant: J_ac over 7-14 s on sin(t).
  const double j_rl = rlmpc::evaluate_deployed_actor(o.arch, nnmpc, run.actor, 1.0, nullptr, 0.0, o.run);
  const double j_nn = rlmpc::evaluate_nnmpc(nnmpc, 1.0, nullptr, o.run.lab);
  std::printf("%s plant, sin(t), J_ac 7-14 s: NNMPC %.4f, %s %.4f (%+.1f %%)\n", o.plant.c_str(), j_nn,
              rlmpc::to_string(o.arch), j_rl, 100.0 * (j_rl - j_nn) / j_nn);
  std::printf("deployed actor: after lab episode %ld (%s), %d reverts\n", run.kept_episode,
              rlmpc::to_string(o.run.checkpoint.selection), run.reverts);
  std::printf("wrote %s/%s\n", o.out.string().c_str(),
              rlmpc::rlmpc_run_file_name(o.arch, o.seed, "{returns.csv,actor.rlw,critic.rlw}").c_str());
  return run.fault ? 1 : 0;
}

int train_or_evaluate(const Options& o, bool stand_in) {
  // Subnormals flushed to zero for the whole run, not only inside the learner's update: the tiny
  // outputs of the near-zero last layers reach the subnormal range in the simulation too.
  const rlmpc::ScopedFlushDenormals flush(o.run.flush_denormals);
  const Net nnmpc = load_nnmpc(o, stand_in);
  // Where the warm-started actor must reproduce the NNMPC: its closed loop on the nominal model.
  const auto observations = rlmpc::nnmpc_closed_loop_observations(nnmpc, o.run.simulation);
  const auto fit = rlmpc::warm_start_fit(nnmpc, rlmpc::warm_start_actor(nnmpc, 15.0f, observations), observations);
  std::printf("warm start (15 V actor from the 12 V NNMPC) on %ld closed-loop samples: mean |du| %.4f V, worst %.4f V\n",
              static_cast<long>(observations.cols()), fit.mean, fit.worst);
  if (!o.evaluate) return train_one(o, nnmpc, observations);

  // Table III: MPC and NNMPC, then both architectures trained on every seed and evaluated.
  Report report(o, nnmpc, Arch::WarmStartRl, false);
  const auto table = rlmpc::run_qube_rlmpc_table3(nnmpc, observations, o.run, o.table, o.out, report);
  print_table3(table, o, stand_in);
  return table.any_fault ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  Switches w;
  rlmpc_examples::CommandLine cli(
      "The paper's RLMPC training (Algorithm 1): critic pre-training on the nominal model, transfer "
      "to the simulated lab plant; --evaluate: the Table III analog. Exit 1 when a run faulted.",
      "train_rlmpc");
  cli.set_column_width(40);
  add_flags(cli, o, w);
  return cli.run(argc, argv, [&] {
    finish(cli, o, w);
    if (w.print_config) {
      // With the stand-in, no NNMPC file (so that the printed settings read back without a conflict).
      if (w.stand_in) cli.clear_default("--nnmpc");
      std::fputs(cli.settings_text().c_str(), stdout);
      return 0;
    }
    rlmpc_examples::require_output_directory(cli, "--out", o.out);  // before any work
    return train_or_evaluate(o, w.stand_in);
  });
}
