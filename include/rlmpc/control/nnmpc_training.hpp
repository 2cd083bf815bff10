// The NNMPC training pipeline (paper, "MPC design and NNMPC training"; issue 4, "NNMPC"):
//   round 0: random samples + closed-loop rollouts of the DRMPC (half on the linear plant, half
//            on the nonlinear one), all labelled by the DRMPC; fit the network;
//   round r = 1..R (DAgger, Ross et al. 2011): roll out the CURRENT NNMPC on both plants, label
//            the states it visits with the DRMPC, aggregate, refit (warm-started).
// Pure imitation of the expert's own trajectories misses the states the imitator drifts into;
// DAgger adds exactly those. The supervised fit itself (minibatches, validation split, early
// stopping, normalisation) is a callable `fit(network, dataset, round)`, e.g. one built on
// nn/supervised_training.hpp (examples/train_nnmpc.cpp); this header only orchestrates.
// Set-up code: allocates, may throw std::invalid_argument on bad settings. Bounded: 1 +
// dagger_rounds fits; a fit that leaves a NaN/Inf value (or a non-positive input scale) in the
// network throws std::runtime_error naming the round and the layer before the network is used.
#pragma once

#include <stdexcept>
#include <string>

#include "rlmpc/control/nnmpc.hpp"
#include "rlmpc/control/nnmpc_dataset.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/eval/plant.hpp"
#include "rlmpc/nn/parameter_check.hpp"

namespace rlmpc {

// Sizes of the data mix. Defaults: the "full" run that produced the shipped weights
// (examples/weights/, docs/nnmpc.md); examples/train_nnmpc.cpp's CI default is much smaller.
template <int NX, typename Scalar = double>
struct NnmpcTrainingSettings {
  NnmpcDatasetSettings<NX, Scalar> dataset{};
  int random_samples = 200000;  // uniform states x the reference family
  int expert_rollouts = 300;    // DRMPC rollouts, half linear / half nonlinear plant
  int dagger_rounds = 3;        // NNMPC rollouts + refit rounds after the first fit
  int dagger_rollouts = 100;    // per round, half linear / half nonlinear plant
};

// What each stage added (summed over the plants).
struct NnmpcTrainingReport {
  NnmpcDatasetReport random{};
  NnmpcDatasetReport expert{};
  NnmpcDatasetReport dagger{};
  int rounds = 0;     // fits performed (1 + dagger rounds)
  int samples = 0;    // final dataset size
};

// Builds the dataset into `data` (appended) and fits `network` in 1 + dagger_rounds rounds.
//   drmpc:      the expert driving the expert rollouts (its warm start is reset per rollout)
//   generator:  labels and samples (its DRMPC is the labeller)
//   fit:        callable fit(Network&, const Dataset&, int round)
//   on_stage:   callable on_stage(const char* stage, int round, const Dataset&) for progress
template <typename DrmpcT, typename Network, typename LinearPlant, typename NonlinearPlant,
          typename Fit, typename OnStage>
  requires Plant<LinearPlant> && Plant<NonlinearPlant>
NnmpcTrainingReport train_nnmpc(NnmpcDatasetGenerator<DrmpcT>& generator, DrmpcT& drmpc,
                                const LinearPlant& linear, const NonlinearPlant& nonlinear,
                                const NnmpcTrainingSettings<DrmpcT::kStates, typename DrmpcT::Scalar>& settings,
                                Network& network, typename NnmpcDatasetGenerator<DrmpcT>::Dataset& data,
                                Fit&& fit, OnStage&& on_stage) {
  if (settings.random_samples < 0 || settings.expert_rollouts < 0 || settings.dagger_rounds < 0 ||
      settings.dagger_rollouts < 0) {
    RLMPC_THROW(std::invalid_argument, "train_nnmpc: sample and rollout counts must be >= 0");
  }
  auto add = [](NnmpcDatasetReport& total, const NnmpcDatasetReport& r) {
    total.added += r.added;
    total.label_failures += r.label_failures;
    total.rollouts_aborted += r.rollouts_aborted;
  };
  const auto check_fit = [&network](int round) {
    const std::string problem = parameter_problem(network);
    if (!problem.empty()) {
      RLMPC_THROW(std::runtime_error, detail::message("train_nnmpc: the fit of round ", round, " left ", problem));
    }
  };
  NnmpcTrainingReport report;
  add(report.random, generator.add_random_samples(settings.random_samples, data));
  const int expert_linear = settings.expert_rollouts / 2;
  add(report.expert, generator.add_rollouts(linear, drmpc, expert_linear, data));
  add(report.expert, generator.add_rollouts(nonlinear, drmpc, settings.expert_rollouts - expert_linear, data));
  on_stage("data", 0, data);
  fit(network, data, 0);
  check_fit(0);
  report.rounds = 1;
  using Policy = Nnmpc<Network, DrmpcT::kStates, DrmpcT::kHorizon, DrmpcT::kFactor, typename DrmpcT::Scalar>;
  for (int round = 1; round <= settings.dagger_rounds; ++round) {
    Policy imitator(network, settings.dataset.tracked_state);
    const int dagger_linear = settings.dagger_rollouts / 2;
    add(report.dagger, generator.add_rollouts(linear, imitator, dagger_linear, data));
    add(report.dagger, generator.add_rollouts(nonlinear, imitator, settings.dagger_rollouts - dagger_linear, data));
    on_stage("dagger", round, data);
    fit(network, data, round);
    check_fit(round);
    ++report.rounds;
  }
  report.samples = data.size();
  return report;
}

}  // namespace rlmpc
