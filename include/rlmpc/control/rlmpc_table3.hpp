// The paper's Table III on the lab plant, extended by issue 18's offset-free MPC: MPC,
// offset-free MPC (mpc/qube_offset_free_settings.hpp), NNMPC, Warm Start RL and RL + MPC track
// A sin(t) for each amplitude from x = 0 for 14 s, J_ac over 7-14 s on the true state
// (control/rlmpc_lab_evaluation.hpp). The RL architectures are trained on sin(t) only
// (control/rlmpc_training_run.hpp), once per seed; the table reports, per amplitude, the mean
// over seeds and the spread (min..max) of the per-seed costs (rlmpc_cost_spread).
//
//   RlmpcTable3Settings table;                                      // 5 amplitudes, seeds 1-5
//   auto result = run_qube_rlmpc_table3(nnmpc, observations, settings, table, out_dir, observer);
//   CostSpread s = result.spread(RlmpcArchitecture::RlPlusMpc, 2);  // 1.0 sin(t)
//
// With a non-empty `out_dir`: the 7-14 s trajectories of MPC, offset-free MPC, NNMPC and of the first seed of
// each architecture (trajectory_<mpc|offsetfree|nnmpc|offsetfreennmpc|warm|plus>_<A>sin.csv) and every run's returns
// (rlmpc_<arch>_seed<S>_returns.csv) are written there.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

#include "rlmpc/control/offset_free_nnmpc.hpp"
#include "rlmpc/control/rlmpc_experiment_settings.hpp"
#include "rlmpc/control/rlmpc_lab_evaluation.hpp"
#include "rlmpc/control/rlmpc_training_run.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/eval/csv_log.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/qube_offset_free_settings.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"

namespace rlmpc {

struct RlmpcTable3Settings {
  std::vector<double> amplitudes{0.5, 0.8, 1.0, 1.2, 1.4};  // A of A sin(t): finite, >= 0, at least one
  int seeds = 5;       // training runs per architecture, >= 1
  int first_seed = 1;  // seeds first_seed .. first_seed + seeds - 1, >= 0
};

// std::invalid_argument naming the field.
inline void validate(const RlmpcTable3Settings& s) {
  if (s.amplitudes.empty()) RLMPC_THROW(std::invalid_argument, "RlmpcTable3Settings: amplitudes must not be empty");
  for (double a : s.amplitudes) {
    if (!(a >= 0) || !std::isfinite(a)) {
      RLMPC_THROW(std::invalid_argument, "RlmpcTable3Settings: amplitudes must be finite and >= 0");
    }
  }
  if (s.seeds < 1) RLMPC_THROW(std::invalid_argument, "RlmpcTable3Settings: seeds must be >= 1");
  if (s.first_seed < 0) RLMPC_THROW(std::invalid_argument, "RlmpcTable3Settings: first_seed must be >= 0");
}

struct CostSpread {
  double mean = 0;
  double min = 0;
  double max = 0;
};

// Mean, min and max of per_seed[s][amplitude] over the seeds s. std::invalid_argument when
// there is no seed or a seed lacks that amplitude.
[[nodiscard]] inline CostSpread rlmpc_cost_spread(const std::vector<std::vector<double>>& per_seed,
                                                  std::size_t amplitude) {
  if (per_seed.empty()) RLMPC_THROW(std::invalid_argument, "rlmpc_cost_spread: no seed");
  CostSpread s{0, std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const auto& v : per_seed) {
    if (amplitude >= v.size()) RLMPC_THROW(std::invalid_argument, "rlmpc_cost_spread: amplitude index out of range");
    s.mean += v[amplitude] / static_cast<double>(per_seed.size());
    s.min = std::min(s.min, v[amplitude]);
    s.max = std::max(s.max, v[amplitude]);
  }
  return s;
}

struct RlmpcTable3Result {
  std::vector<double> amplitudes;
  std::vector<double> mpc, offset_free, nnmpc, offset_free_nnmpc;  // J_ac per amplitude
  // J_ac per architecture (0: Warm Start RL, 1: RL + MPC), seed (in order) and amplitude.
  std::vector<std::vector<double>> rl[2];
  bool any_fault = false;  // a run faulted or saw a hard violation
  double total_seconds = 0;
  int runs = 0;

  [[nodiscard]] static int index(RlmpcArchitecture a) { return a == RlmpcArchitecture::WarmStartRl ? 0 : 1; }
  [[nodiscard]] CostSpread spread(RlmpcArchitecture a, std::size_t amplitude) const {
    return rlmpc_cost_spread(rl[index(a)], amplitude);
  }
};

// Observer of run_rlmpc_table3: the training runs' hooks (RlmpcRunObserver) and
// on_run_start(arch, seed) / on_run(arch, seed, run, costs) around each run.
struct RlmpcTable3Observer : RlmpcRunObserver {
  void on_run_start(RlmpcArchitecture, std::uint64_t) {}
  template <typename Run>
  void on_run(RlmpcArchitecture, std::uint64_t, const Run&, const std::vector<double>& /*costs*/) {}
};

namespace detail {
inline std::filesystem::path trajectory_path(const std::filesystem::path& dir, const char* who, double amplitude) {
  char name[64];
  std::snprintf(name, sizeof name, "trajectory_%s_%.1fsin.csv", who, amplitude);
  return dir / name;
}
}  // namespace detail

// J_ac of `actor` (architecture `arch`) for every amplitude; the trajectories to `traj_dir` if
// it is not empty. As the settings deploy it (evaluate_deployed_actor: the base of RL + MPC).
template <typename Net>
std::vector<double> evaluate_rl_actor_amplitudes(RlmpcArchitecture arch, const Net& nnmpc, const Net& actor,
                                                 const std::vector<double>& amplitudes,
                                                 const std::filesystem::path& traj_dir,
                                                 const RlmpcExperimentSettings& o) {
  std::vector<double> j;
  for (double a : amplitudes) {
    LabLog log;
    const double value = evaluate_deployed_actor(arch, nnmpc, actor, a, traj_dir.empty() ? nullptr : &log, 0.0, o);
    if (!traj_dir.empty()) {
      write_csv(log, detail::trajectory_path(traj_dir, arch == RlmpcArchitecture::WarmStartRl ? "warm" : "plus", a));
    }
    j.push_back(value);
  }
  return j;
}

// The baselines, per amplitude: the paper's MPC (horizon 50 on the nominal linearisation), the
// offset-free MPC (the same design, an input disturbance estimated with o.offset_free), both
// through evaluate_mpc_on_lab, the NNMPC, and the offset-free NNMPC (control/offset_free_nnmpc.hpp:
// the NNMPC with the same estimator and target). Throws what OffsetFreeMpc's constructor throws.
template <typename Net>
void rlmpc_table3_baselines(const Net& nnmpc, const RlmpcExperimentSettings& o, RlmpcTable3Result& result,
                            const std::filesystem::path& out_dir) {
  const QubeServo2<double> qube(o.simulation.parameters);
  auto mpc = std::make_unique<Mpc<4, 1, 50>>(discretize_zoh(qube.linearized(), kLabSampleTime),
                                             qube_paper_mpc_settings<double>());
  auto offset_free = make_qube_offset_free_mpc(o);
  auto offset_free_nnmpc = std::make_unique<OffsetFreeNnmpc<Net>>(
      nnmpc, input_disturbance_model(discretize_zoh(qube.linearized(), kLabSampleTime)), o.offset_free);
  for (double a : result.amplitudes) {
    LabLog log;
    LabLog* log_ptr = out_dir.empty() ? nullptr : &log;
    result.mpc.push_back(evaluate_mpc_on_lab(*mpc, a, log_ptr, o.lab));
    if (log_ptr != nullptr) write_csv(log, detail::trajectory_path(out_dir, "mpc", a));
    result.offset_free.push_back(evaluate_mpc_on_lab(*offset_free, a, log_ptr, o.lab));
    if (log_ptr != nullptr) write_csv(log, detail::trajectory_path(out_dir, "offsetfree", a));
    result.nnmpc.push_back(evaluate_nnmpc(nnmpc, a, log_ptr, o.lab));
    if (log_ptr != nullptr) write_csv(log, detail::trajectory_path(out_dir, "nnmpc", a));
    result.offset_free_nnmpc.push_back(evaluate_points_policy_on_lab(*offset_free_nnmpc, a, log_ptr, o.lab));
    if (log_ptr != nullptr) write_csv(log, detail::trajectory_path(out_dir, "offsetfreennmpc", a));
  }
}

// The whole table (header comment) with the learner type Learner (rl/ddpg.hpp's Ddpg on Net):
// the baselines, then table.seeds runs of Warm Start RL, then of RL + MPC, each evaluated on
// every amplitude. Throws std::invalid_argument on invalid settings.
template <typename Learner, typename Net, typename Observer = RlmpcTable3Observer>
RlmpcTable3Result run_rlmpc_table3(const Net& nnmpc, const NnmpcObservations<Net>& observations,
                                   const RlmpcExperimentSettings& o, const RlmpcTable3Settings& table,
                                   const std::filesystem::path& out_dir, Observer&& observer = Observer{}) {
  validate(o);
  validate(table);
  RlmpcTable3Result result;
  result.amplitudes = table.amplitudes;
  rlmpc_table3_baselines(nnmpc, o, result, out_dir);
  for (const RlmpcArchitecture arch : {RlmpcArchitecture::WarmStartRl, RlmpcArchitecture::RlPlusMpc}) {
    for (int s = 0; s < table.seeds; ++s) {
      const auto seed = static_cast<std::uint64_t>(table.first_seed + s);
      observer.on_run_start(arch, seed);
      const auto run = run_rlmpc_training<Learner>(arch, nnmpc, observations, o, seed, observer);
      result.total_seconds += run.seconds;
      ++result.runs;
      result.any_fault = result.any_fault || run.fault || run.lab_counters.hard_violations > 0 ||
                         run.sim_counters.hard_violations > 0;
      if (!out_dir.empty()) write_returns_csv(run, out_dir / rlmpc_run_file_name(arch, seed, "returns.csv"));
      auto& costs = result.rl[RlmpcTable3Result::index(arch)];
      costs.push_back(evaluate_rl_actor_amplitudes(arch, nnmpc, run.actor, table.amplitudes,
                                                   s == 0 ? out_dir : std::filesystem::path(), o));
      observer.on_run(arch, seed, run, costs.back());
    }
  }
  return result;
}

// The QUBE table with the critic of settings.critic_layers (1: 1x128, 2: 2x128).
template <typename Observer = RlmpcTable3Observer>
RlmpcTable3Result run_qube_rlmpc_table3(const QubeRlmpcNet& nnmpc, const NnmpcObservations<QubeRlmpcNet>& observations,
                                        const RlmpcExperimentSettings& o, const RlmpcTable3Settings& table,
                                        const std::filesystem::path& out_dir, Observer&& observer = Observer{}) {
  if (o.critic_layers == 1) {
    return run_rlmpc_table3<QubeRlmpcLearner<QubeRlmpcCriticOneHidden>>(nnmpc, observations, o, table, out_dir, observer);
  }
  return run_rlmpc_table3<QubeRlmpcLearner<QubeRlmpcCriticTwoHidden>>(nnmpc, observations, o, table, out_dir, observer);
}

}  // namespace rlmpc
