// train_nnmpc: builds the NNMPC of the paper ("MPC design and NNMPC training"): generates the
// data (random samples, DRMPC rollouts, DAgger rounds; control/nnmpc_dataset.hpp), fits the
// 10-128-1 network (nn/supervised_training.hpp) with a progress line per epoch, saves the
// weights (nn/weight_file.hpp) and prints the validation error, then checks the result in
// closed loop against the MPC on Table II's references (sin(t), 0.8 sin(t), sin(2t), x0 = 0,
// linear and nonlinear plant, J_ac over 7 s).
//
//   ./train_nnmpc [--full | --smoke] [--ship] [--quiet] [--out FILE] [--seed S]
//     default  a short run for CI (seconds); writes FILE (default nnmpc_qube_float.rlw in the
//              working directory, i.e. the build tree), never the shipped weights
//     --full   the run that produced the shipped weights (docs/nnmpc.md)
//     --smoke  every stage on a tiny dataset (the network is not usable): for the tests of the
//              program's own behaviour (its outputs, its errors), which run under sanitizers too
//     --ship   also write examples/weights/nnmpc_qube_float.rlw and .hpp in the source tree
//     --quiet  no per-epoch lines

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <rlmpc/control/nnmpc.hpp>
#include <rlmpc/control/nnmpc_dataset.hpp>
#include <rlmpc/control/nnmpc_training.hpp>
#include <rlmpc/eval/closed_loop.hpp>
#include <rlmpc/eval/plant.hpp>
#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/drmpc.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/nn/header_export.hpp>
#include <rlmpc/nn/supervised_training.hpp>
#include <rlmpc/nn/weight_file.hpp>

#include "cli.hpp"

namespace {

using PaperDrmpc = rlmpc::Drmpc<4, 1, 50, 10>;
using PaperMpc = rlmpc::Mpc<4, 1, 50>;
using Generator = rlmpc::NnmpcDatasetGenerator<PaperDrmpc>;
using Dataset = Generator::Dataset;
using Network = rlmpc::NnmpcNetwork;
using NonlinearPlant = rlmpc::RungeKuttaPlant<rlmpc::QubeServo2<double>>;

struct Options {
  bool full = false;
  bool smoke = false;
  bool ship = false;
  bool quiet = false;
  std::string out = "nnmpc_qube_float.rlw";
  std::uint64_t seed = 20240601;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The trained network is minutes of work: if --out cannot be written after all (the disk
// filled up during training; the path was checked writable before it), it is saved next to the
// system's temporary files instead and the error names both paths, so nothing is lost.
void save_or_rescue(const Network& network, const std::string& out) {
  try {
    rlmpc::save_weights(network, out);
  } catch (const std::exception& e) {
    const std::string rescue =
        (std::filesystem::temp_directory_path() / "train_nnmpc.rescue.rlw").string();
    std::string where = "could not be saved anywhere";
    try {
      rlmpc::save_weights(network, rescue);
      where = "was saved to " + rescue + " instead";
    } catch (const std::exception&) {
    }
    throw std::runtime_error(std::string(e.what()) + "; the trained network " + where);
  }
}

int train(const Options& options) {
  const auto start = std::chrono::steady_clock::now();
  const double ts = rlmpc::kQubePaperSampleTime;
  const rlmpc::QubeServo2<double> qube;
  const auto model = rlmpc::discretize_zoh(qube.linearized(), ts);
  const NonlinearPlant nonlinear(qube, ts, 10);
  const auto mpc_settings = rlmpc::qube_paper_mpc_settings<double>();
  auto drmpc = std::make_unique<PaperDrmpc>(model, mpc_settings);

  rlmpc::NnmpcTrainingSettings<4> settings;  // defaults: the full run
  settings.dataset.seed = options.seed;
  if (!options.full) {
    settings.random_samples = 40000;
    settings.expert_rollouts = 80;
    settings.dagger_rounds = 1;
    settings.dagger_rollouts = 40;
  }
  if (options.smoke) {  // ~700 DRMPC labels: under the sanitizers seconds, not minutes
    settings.random_samples = 500;
    settings.expert_rollouts = 1;
    settings.dagger_rounds = 1;
    settings.dagger_rollouts = 1;
    settings.dataset.rollout_steps = 100;
  }
  auto generator = std::make_unique<Generator>(*drmpc, settings.dataset);

  // The fit: a step-decayed learning rate (three train_supervised stages per round, each with
  // early stopping and best-epoch restore); normalisation fitted once, on the first round's data,
  // so that later rounds warm-start the same parameterisation.
  struct Stage {
    float learning_rate;
    int epochs;
  };
  const std::vector<Stage> first_round = options.full
                                             ? std::vector<Stage>{{1e-3f, 40}, {3e-4f, 20}, {1e-4f, 20}}
                                             : options.smoke ? std::vector<Stage>{{1e-3f, 2}}
                                                             : std::vector<Stage>{{1e-3f, 25}, {3e-4f, 10}};
  const std::vector<Stage> later_rounds = options.full    ? std::vector<Stage>{{3e-4f, 15}, {1e-4f, 15}}
                                           : options.smoke ? std::vector<Stage>{{3e-4f, 1}}
                                                           : std::vector<Stage>{{3e-4f, 10}};
  double last_validation_mse = 0;
  auto fit = [&](Network& net, const Dataset& d, int round) {
    const Eigen::MatrixXf inputs = d.features().cast<float>();
    const Eigen::MatrixXf targets = d.labels().cast<float>();
    if (round == 0) {
      net.initialize(options.seed, rlmpc::Initialization::PerActivation);
      rlmpc::fit_input_normalization(net, inputs);
      net.output_scale()(0) = 12.0f;  // the paper's input bound, |u| <= 12 V
    }
    const auto& stages = round == 0 ? first_round : later_rounds;
    int total = 0;
    for (const Stage& st : stages) total += st.epochs;
    int done = 0;
    const auto fit_start = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < stages.size(); ++k) {
      rlmpc::SupervisedTrainingSettings<float> ts;
      ts.max_epochs = stages[k].epochs;
      ts.patience = 8;
      ts.validation_fraction = 0.1;
      ts.seed = options.seed + static_cast<std::uint64_t>(round);  // same split in every stage
      ts.adam.learning_rate = stages[k].learning_rate;
      const auto result = rlmpc::train_supervised<256>(net, inputs, targets, ts, [&](const rlmpc::EpochReport& e) {
        ++done;
        if (!options.quiet) {
          const double elapsed = seconds_since(fit_start);
          const double eta = elapsed / done * (total - done);
          std::printf("  round %d stage %zu (lr %.0e) epoch %3d/%d  train MSE %.5f  val MSE %.5f  best %.5f"
                      "  [%.1f s, ETA <= %.1f s]\n",
                      round, k + 1, static_cast<double>(stages[k].learning_rate), done, total, e.train_mse,
                      e.validation_mse, e.best_validation_mse, elapsed, eta);
          std::fflush(stdout);
        }
      });
      done += stages[k].epochs - result.epochs;  // early stop: skip the rest of this stage
      last_validation_mse = result.best_validation_mse;
      std::printf("  round %d stage %zu: %d epochs (%s), best validation MSE %.5f V^2 at epoch %d, "
                  "%d train / %d validation samples\n",
                  round, k + 1, result.epochs,
                  rlmpc::to_string(result.stop),
                  result.best_validation_mse, result.best_epoch, result.train_samples, result.validation_samples);
    }
  };

  std::printf("NNMPC training (%s run): %d random samples, %d DRMPC rollouts, %d DAgger rounds of %d "
              "rollouts, %d-step rollouts, seed %llu\n",
              options.full ? "full" : (options.smoke ? "smoke" : "short"), settings.random_samples, settings.expert_rollouts,
              settings.dagger_rounds, settings.dagger_rollouts, settings.dataset.rollout_steps,
              static_cast<unsigned long long>(options.seed));
  auto network = std::make_unique<Network>();
  Dataset data;
  const auto report = rlmpc::train_nnmpc(
      *generator, *drmpc, model, nonlinear, settings, *network, data,
      fit,
      [&](const char* stage, int round, const Dataset& d) {
        std::printf("[%6.1f s] %s round %d: %d labelled samples\n", seconds_since(start), stage, round, d.size());
        std::fflush(stdout);
      });
  std::printf("Dataset: %d samples (random %d, DRMPC rollouts %d, DAgger %d; %d label failures, "
              "%d aborted rollouts)\n",
              report.samples, report.random.added, report.expert.added, report.dagger.added,
              report.random.label_failures + report.expert.label_failures + report.dagger.label_failures,
              report.expert.rollouts_aborted + report.dagger.rollouts_aborted);
  std::printf("Validation MSE %.5f V^2 (RMS %.3f V) after %.1f s\n", last_validation_mse,
              std::sqrt(last_validation_mse), seconds_since(start));

  save_or_rescue(*network, options.out);
  std::printf("Weights written to %s\n", options.out.c_str());
  if (options.ship) {
    const std::string dir = std::string(RLMPC_SOURCE_DIR) + "/examples/weights/";
    rlmpc::save_weights(*network, dir + "nnmpc_qube_float.rlw");
    rlmpc::export_weights_header(*network, dir + "nnmpc_qube_float.hpp", "nnmpc_qube_float");
    std::printf("Shipped weights written to %snnmpc_qube_float.{rlw,hpp}\n", dir.c_str());
  }

  // Closed-loop check: Table II's references from x = 0, J_ac over [0, 7] s, vs the MPC.
  rlmpc::ClosedLoopSettings<double> loop;
  rlmpc::ClosedLoopSimulator<4, 1> simulator(loop);
  auto mpc = std::make_unique<PaperMpc>(model, mpc_settings);
  rlmpc::QubeNnmpc nnmpc(*network);
  struct Ref {
    const char* label;
    rlmpc::SineReference<double> signal;
  };
  const Ref refs[] = {{"sin(t)", {1.0, 1.0, 0.0, 0.0}}, {"0.8 sin(t)", {0.8, 1.0, 0.0, 0.0}}, {"sin(2t)", {1.0, 2.0, 0.0, 0.0}}};
  std::printf("\n%-10s %-11s %10s %10s %8s\n", "plant", "f_ref", "MPC J_ac", "NNMPC J_ac", "%");
  double worst = 0;
  for (int p = 0; p < 2; ++p) {
    for (const Ref& r : refs) {
      const Eigen::Vector4d x0 = Eigen::Vector4d::Zero();
      const auto jm = p == 0 ? simulator.run(model, *mpc, r.signal, x0) : simulator.run(nonlinear, *mpc, r.signal, x0);
      const auto jn = p == 0 ? simulator.run(model, nnmpc, r.signal, x0) : simulator.run(nonlinear, nnmpc, r.signal, x0);
      const double pct = 100.0 * (jn.average_cost - jm.average_cost) / jm.average_cost;
      worst = std::max(worst, std::abs(pct));
      std::printf("%-10s %-11s %10.5f %10.5f %+8.2f%s\n", p == 0 ? "linear" : "nonlinear", r.label,
                  jm.average_cost, jn.average_cost, pct, jn.failed_steps > 0 ? " [failed steps]" : "");
    }
  }
  std::printf("Largest |NNMPC - MPC| J_ac difference: %.2f %% (target <= 2 %%). Total time %.1f s.\n",
              worst, seconds_since(start));
  if (options.smoke) std::printf("(--smoke: the network is barely trained, so these figures only show that the check runs.)\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  rlmpc_examples::CommandLine cli(
      "Builds the paper's NNMPC: DRMPC data (random samples, rollouts, DAgger), the 10-128-1 fit, "
      "the weight file, then a closed-loop check against the MPC on Table II's references.",
      "train_nnmpc");
  cli.add_flag("--full", o.full, "the run that produced the shipped weights (default: a short run for CI)");
  cli.add_flag("--smoke", o.smoke, "every stage on a tiny dataset, seconds (the network is not usable): for tests");
  cli.add_flag("--ship", o.ship, "also write examples/weights/nnmpc_qube_float.{rlw,hpp} in the source tree");
  cli.excludes("--smoke", "--full");
  cli.excludes("--ship", "--smoke");
  cli.add_flag("--quiet", o.quiet, "no per-epoch progress lines");
  cli.add_text("--out", o.out, "weight file to write (never the shipped one)", "FILE");
  cli.add_number("--seed", o.seed, "seed of the data, the split and the initialisation",
                 rlmpc_examples::closed<std::uint64_t>(0, std::numeric_limits<std::uint64_t>::max()));
  return cli.run(argc, argv, [&] {
    // Every output is checked before the training, which would otherwise be lost at the end.
    rlmpc_examples::require_output_file(o.out, "--out");
    if (o.ship) {
      const std::filesystem::path dir = std::filesystem::path(RLMPC_SOURCE_DIR) / "examples/weights";
      rlmpc_examples::require_output_file(dir / "nnmpc_qube_float.rlw", "--ship");
      rlmpc_examples::require_output_file(dir / "nnmpc_qube_float.hpp", "--ship");
    }
    return train(o);
  });
}
