// What train_rlmpc prints while the library runs Algorithm 1: an observer of
// rlmpc::run_qube_rlmpc_training / rlmpc::run_rlmpc_table3 (a line per episode, progress lines
// on stderr, --trace-eval's evaluation costs, --trace's plant states before a fault), the
// per-seed line and the Table III rows.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <rlmpc/control/rlmpc_lab_evaluation.hpp>
#include <rlmpc/control/rlmpc_table3.hpp>
#include <rlmpc/control/rlmpc_training_run.hpp>
#include <rlmpc/nn/weight_file.hpp>

#include "train_rlmpc_flags.hpp"

namespace train_rlmpc {

using Run = rlmpc::RlmpcTrainingRun<Net>;

struct Report : rlmpc::RlmpcTable3Observer {
  const Options& o;
  const Net& nnmpc;
  Arch arch;
  bool episode_lines;                                   // a line per episode (not --quiet, not --evaluate)
  std::filesystem::path critic_file;                    // the lab critic is saved there (if not empty)
  std::string label;                                    // --evaluate: "architecture seed" of the progress lines

  Report(const Options& options, const Net& net, Arch a, bool lines) : o(options), nnmpc(net), arch(a), episode_lines(lines) {}

  void on_episode(const rlmpc::RlmpcEpisodeReport& r) {
    const auto& e = r.episode;
    const auto& c = r.counters;
    const std::size_t n = r.history.size();
    if (episode_lines) {
      const double eta = n == 0 ? 0.0 : r.phase_seconds / n * (r.total - static_cast<long>(n));
      std::printf("%s episode %4ld/%ld  return %9.2f  mean10 %9.2f  steps %3d%s  soft %ld shield %ld hard %ld  loss %.3g  ETA %.0f s\n",
                  r.phase, e.index + 1, r.total, e.episode_return, rlmpc::mean_episode_return(r.history, n - std::min<std::size_t>(10, n), n),
                  e.steps, e.predicted_violation ? " (shield)" : (e.soft_violation ? " (soft violation)" : ""),
                  c.soft_violations, c.predicted_violations, c.hard_violations, static_cast<double>(e.critic_loss), eta);
      std::fflush(stdout);
    }
    if (label.empty() || o.progress_every <= 0) return;
    if (n % static_cast<std::size_t>(o.progress_every) != 0 && n != static_cast<std::size_t>(r.total)) return;
    std::fprintf(stderr, "  [%s] %s episode %zu/%ld, %.1f s\n", label.c_str(), r.phase, n, r.total, r.run_seconds);
  }
  void on_evaluation(long episode, double cost, bool best, const Net& actor) {
    if (!o.trace_eval) return;
    std::printf("  eval episode %ld: J %.4f%s", episode, cost, episode > 0 && best ? " (best)" : "");
    for (double a : o.trace_amplitudes) {  // --trace-amplitude: diagnosis, never selects
      std::printf("  %.1f sin(t): %.4f", a, rlmpc::evaluate_deployed_actor(arch, nnmpc, actor, a, nullptr, 0.0, o.run));
    }
    std::printf("\n");
  }
  void on_revert(long kept_episode) {
    if (o.trace_eval) std::printf("  reverted to the learner of episode %ld\n", kept_episode);
  }
  void on_violation(const rlmpc::EpisodeSummary<float>& e, const rlmpc::TracedQube& traced) {
    if (!o.trace) return;
    std::printf("  episode %ld ended by a %s:\n", e.index + 1, e.predicted_violation ? "shield intervention" : "soft violation");
    print(traced);
  }
  template <typename State>
  void on_fault(rlmpc::TrainerStatus status, const State& x, std::size_t episodes, const rlmpc::TracedQube& traced) {
    std::printf("  lab run stopped (%s) at x = [%.3f %.3f %.3f %.3f] after %zu episodes\n", rlmpc::to_string(status),
                x(0), x(1), x(2), x(3), episodes);
    if (o.trace) print(traced);
  }
  template <typename Learner>
  void on_lab_learner(const Learner& lab) {
    if (!critic_file.empty()) rlmpc::save_weights(lab.critic(), critic_file.string());
  }
  void on_run_start(Arch a, std::uint64_t seed) {
    arch = a;
    if (!o.quiet) label = std::string(rlmpc::to_string(a)) + " seed " + std::to_string(seed);
  }
  void on_run(Arch a, std::uint64_t seed, const Run& run, const std::vector<double>& costs) {
    const auto& h = run.lab_returns;
    const auto one = std::find(o.table.amplitudes.begin(), o.table.amplitudes.end(), 1.0) - o.table.amplitudes.begin();
    std::printf("%-13s seed %d: %.1f s, actor of episode %ld, reverts %d, lab soft violations %ld, shield %ld, hard %ld, "
                "first-10 mean return %.1f, last-10 %.1f, selection J best %.4f final %.4f, J_ac sin(t) %.4f\n",
                rlmpc::to_string(a), static_cast<int>(seed), run.seconds, run.kept_episode, run.reverts,
                run.lab_counters.soft_violations, run.lab_counters.predicted_violations, run.lab_counters.hard_violations,
                rlmpc::mean_episode_return(h, 0, std::min<std::size_t>(10, h.size())),
                rlmpc::mean_episode_return(h, h.size() - std::min<std::size_t>(10, h.size()), h.size()), run.best_cost, run.final_cost,
                costs[static_cast<std::size_t>(one) < costs.size() ? static_cast<std::size_t>(one) : 0]);
    std::fflush(stdout);
  }

  static void print(const rlmpc::TracedQube& traced) {
    traced.for_each_recent([](long k, const Eigen::Vector4d& x, double u) {
      std::printf("    k %ld  x = [%7.3f %7.3f %8.3f %8.3f]  u %7.3f\n", k, x(0), x(1), x(2), x(3), u);
    });
  }
};

// The Table III rows: MPC, offset-free MPC (%down against MPC), NNMPC (%up against MPC), the
// offset-free NNMPC (%down), both RL architectures (mean [min..max] over the seeds, %down).
inline void print_table3(const rlmpc::RlmpcTable3Result& t, const Options& o, bool stand_in) {
  std::printf("\nTable III analog: %s plant, J_ac over 7-14 s, %s, %d seeds (mean [min..max]), %d+%d episodes%s\n",
              o.plant.c_str(), stand_in ? "STAND-IN NNMPC" : "shipped NNMPC", o.table.seeds, o.run.pretrain_episodes,
              o.run.lab_episodes, t.any_fault ? "  (a run faulted!)" : "");
  std::printf("%-10s %8s %11s %7s %8s %7s %8s %7s %26s %7s %26s %7s\n", "f_ref", "MPC", "Offset-free", "%down", "NNMPC",
              "%up", "OF-NNMPC", "%down", "Warm Start RL", "%down",
              o.run.offset_free_base ? "RL + offset-free MPC" : "RL + MPC", "%down");
  for (std::size_t i = 0; i < t.amplitudes.size(); ++i) {
    std::printf("%.1f sin(t) %8.4f %11.4f %+7.2f %8.4f %+7.2f %8.4f %+7.2f", t.amplitudes[i], t.mpc[i], t.offset_free[i],
                100 * (t.mpc[i] - t.offset_free[i]) / t.mpc[i], t.nnmpc[i], 100 * (t.nnmpc[i] - t.mpc[i]) / t.mpc[i],
                t.offset_free_nnmpc[i], 100 * (t.mpc[i] - t.offset_free_nnmpc[i]) / t.mpc[i]);
    for (const Arch a : {Arch::WarmStartRl, Arch::RlPlusMpc}) {
      const rlmpc::CostSpread s = t.spread(a, i);
      char cell[64];
      std::snprintf(cell, sizeof cell, "%.4f [%.4f..%.4f]", s.mean, s.min, s.max);
      std::printf(" %26s %+7.2f", cell, 100 * (t.mpc[i] - s.mean) / t.mpc[i]);
    }
    std::printf("\n");
  }
  std::printf("training time: %.1f s per run (mean of %d)\n", t.total_seconds / t.runs, t.runs);
}

}  // namespace train_rlmpc
