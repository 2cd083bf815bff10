// pendulum_compare: the analog of the paper's Table II ("MPC, DRMPC, NNMPC Comparison").
// MPC and DRMPC (N = 50, Ts = 0.01 s, Q = diag(5, 5, 0, 0), R = 0.5, |u| <= 12 V, soft
// |x1| <= 2 rad, DRMPC factor 10 -> C = 6 points, linear regeneration) track sin(t),
// 0.8 sin(t) and sin(2t) on the QUBE-Servo 2 from x = 0, on the linear plant (the controller's
// own ZOH model) and on the nonlinear plant (RK4, 10 sub-steps per sample). Printed:
//   1. the true average cost J_ac of equation (AverageCost) over the stated window, with
//      DRMPC's % difference from MPC;
//   2. the "paper scale" table: the MATLAB toolbox's weight semantics (Q = diag(25, 25, 0, 0),
//      R = 0.25, cost on x(1..N)), linear plant, J = (sum_{k=0}^{699} l_k) / 7 s, beside the
//      paper's published numbers (docs/mpc.md explains why they are ~100x a true J_ac).
// Trajectories go to <out>/<plant>_<reference>_<policy>.csv (eval/csv_log.hpp).
//
//   ./pendulum_compare [--out DIR] [--seconds T] [--no-csv]
//       DIR defaults to build/results (relative to the working directory); T (default 7, at
//       most kMaxSeconds = 600) is the simulated time and the J_ac window [0, T] s of table 1.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <rlmpc/control/nnmpc.hpp>
#include <rlmpc/eval/closed_loop.hpp>
#include <rlmpc/eval/csv_log.hpp>
#include <rlmpc/eval/plant.hpp>
#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/drmpc.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/reference/reference_signal.hpp>

#include "cli.hpp"
#include "weights/nnmpc_qube_float.hpp"

namespace {

constexpr int kHorizon = rlmpc::kQubePaperHorizon;  // N = 50
constexpr int kFactor = 10;                          // CTs / Ts, C = 6
using Mpc = rlmpc::Mpc<4, 1, kHorizon>;
using Drmpc = rlmpc::Drmpc<4, 1, kHorizon, kFactor>;
using Model = rlmpc::DiscreteLtiModel<4, 1>;
using Simulator = rlmpc::ClosedLoopSimulator<4, 1>;
using Result = rlmpc::ClosedLoopResult<double>;
using NonlinearPlant = rlmpc::RungeKuttaPlant<rlmpc::QubeServo2<double>>;

enum class PlantKind { Linear, Nonlinear };

struct Reference {
  const char* label;  // as in Table II
  const char* file;   // CSV name part
  rlmpc::SineReference<double> signal;
  double paper_mpc;    // Table II, MPC J_ac
  double paper_drmpc;  // Table II, DRMPC J_ac
};

const Reference kReferences[] = {
    {"sin(t)", "sin_t", {1.0, 1.0, 0.0, 0.0}, 3.0908, 3.0875},
    {"0.8 sin(t)", "0.8sin_t", {0.8, 1.0, 0.0, 0.0}, 1.9781, 1.9760},
    {"sin(2t)", "sin_2t", {1.0, 2.0, 0.0, 0.0}, 12.1101, 12.0589},
};

struct Scenario {
  PlantKind plant;
  const Reference* reference;
};

// Everything a column of the table needs to run one scenario.
struct Bench {
  Model linear;
  NonlinearPlant nonlinear;
  Simulator* simulator;
};

// One column of the table: a name and how to run a scenario. The first column is the
// baseline the others' % difference refers to.
struct Column {
  std::string name;  // also the CSV name part
  std::function<Result(const Bench&, const Scenario&)> run;
};

template <typename PolicyT>
Result run_policy(const Bench& bench, const Scenario& s, PolicyT& policy) {
  const Eigen::Vector4d x0 = Eigen::Vector4d::Zero();
  return s.plant == PlantKind::Linear
             ? bench.simulator->run(bench.linear, policy, s.reference->signal, x0)
             : bench.simulator->run(bench.nonlinear, policy, s.reference->signal, x0);
}

template <typename PolicyT>
Column make_column(std::string name, std::shared_ptr<PolicyT> policy) {
  return {std::move(name), [policy](const Bench& bench, const Scenario& s) {
            return run_policy(bench, s, *policy);
          }};
}

double percent(double value, double baseline) { return 100.0 * (value - baseline) / baseline; }

// The longest run. Measured at 3600 s (shared 2-core machine): 27 MB resident, 7 minutes, 900 MB
// of CSV files; 600 s keeps a run to about a minute and its CSVs to ~150 MB.
constexpr double kMaxSeconds = 600.0;

struct Options {
  std::filesystem::path out = "build/results";
  double seconds = 7.0;
  bool csv = true;
};

// Runs every column on every scenario of the plants given, prints the table, writes CSVs.
// Returns the largest |% difference| from the baseline (column 0) of the DRMPC column (the
// paper's 0.5 % claim is about the DRMPC; the NNMPC approximates it and has its own figure).
double print_table(const std::vector<Column>& columns, const std::vector<PlantKind>& plants,
                   const Bench& bench, const Options& options, bool paper_scale,
                   const char* csv_prefix) {
  std::printf("%-10s %-11s", "plant", "f_ref");
  for (std::size_t c = 0; c < columns.size(); ++c) {
    std::printf(" %12s", (columns[c].name + " J").c_str());
    if (c > 0) std::printf(" %8s", "%");
  }
  if (paper_scale) std::printf(" %12s %8s %12s %8s", "paper MPC", "% MPC", "paper DRMPC", "% DRMPC");
  std::printf("\n");
  double worst = 0.0;
  for (PlantKind plant : plants) {
    for (const Reference& ref : kReferences) {
      const Scenario scenario{plant, &ref};
      const char* plant_name = plant == PlantKind::Linear ? "linear" : "nonlinear";
      std::printf("%-10s %-11s", plant_name, ref.label);
      std::vector<double> values;
      for (std::size_t c = 0; c < columns.size(); ++c) {
        const Result r = columns[c].run(bench, scenario);
        const double j = paper_scale ? r.paper_scale_cost : r.average_cost;
        values.push_back(j);
        std::printf(paper_scale ? " %12.4f" : " %12.6f", j);
        if (c > 0) {
          const double p = percent(j, values[0]);
          if (columns[c].name == "drmpc") worst = std::max(worst, std::abs(p));
          std::printf(" %+8.2f", p);
        }
        if (r.failed_steps > 0) {
          std::printf(" [%d failed steps: %s]", r.failed_steps, rlmpc::to_string(r.first_failure));
        }
        if (options.csv) {
          const auto path = options.out / (std::string(csv_prefix) + plant_name + "_" + ref.file +
                                            "_" + columns[c].name + ".csv");
          rlmpc::write_csv(bench.simulator->log(), path);
        }
      }
      if (paper_scale) {
        std::printf(" %12.4f %+8.2f %12.4f %+8.2f", ref.paper_mpc, percent(values[0], ref.paper_mpc),
                    ref.paper_drmpc,
                    values.size() > 1 ? percent(values[1], ref.paper_drmpc) : 0.0);
      }
      std::printf("\n");
      std::fflush(stdout);  // a row per scenario: the progress of a long --seconds run
    }
  }
  return worst;
}

int compare(const Options& options) {
  const auto start = std::chrono::steady_clock::now();

  const double ts = rlmpc::kQubePaperSampleTime;
  const rlmpc::QubeServo2<double> qube;  // Table I parameters
  const Model model = rlmpc::discretize_zoh(qube.linearized(), ts);

  rlmpc::ClosedLoopSettings<double> loop;
  loop.sample_time = ts;
  loop.steps = static_cast<int>(std::lround(options.seconds / ts));
  loop.cost_window_start = 0.0;
  loop.cost_window_end = loop.steps * ts;
  Simulator simulator(loop);
  const Bench bench{model, NonlinearPlant(qube, ts, 10), &simulator};

  // ---- Table 1: equation (2) literally, true J_ac ----------------------------------------
  const auto settings = rlmpc::qube_paper_mpc_settings<double>();
  std::vector<Column> columns;
  columns.push_back(make_column("mpc", std::make_shared<Mpc>(model, settings)));
  columns.push_back(make_column("drmpc", std::make_shared<Drmpc>(model, settings)));
  // NNMPC column: the shipped network, compiled in from examples/weights/nnmpc_qube_float.hpp
  // (the export of nnmpc_qube_float.rlw, trained by `train_nnmpc --full --ship` to imitate the
  // DRMPC with these settings; docs/nnmpc.md).
  rlmpc::NnmpcNetwork nnmpc_network;
  nnmpc_qube_float_weights::load(nnmpc_network);
  columns.push_back(make_column("nnmpc", std::make_shared<rlmpc::QubeNnmpc>(nnmpc_network)));

  std::printf("Table II analog: J_ac = 1/(t_f - t_s) int (5 (x1 - w1)^2 + 5 x2^2 + 0.5 u^2) dt,\n");
  std::printf("window [0, %.2f] s, samples t_k = k Ts (k = 0..%d), x(0) = 0.\n", loop.cost_window_end,
              loop.steps - 1);
  std::printf("Controllers: N = %d, Ts = %.2f s, Q = diag(5,5,0,0), R = 0.5, cost on x(0..N-1)\n",
              kHorizon, ts);
  std::printf("vs reference columns 0..N-1 (equation (2)), |u| <= 12 V, soft |x1| <= 2 rad;\n");
  std::printf("DRMPC: factor %d, C = %d points, linear regeneration.\n\n", kFactor,
              Drmpc::kPoints);
  const double worst = print_table(columns, {PlantKind::Linear, PlantKind::Nonlinear}, bench,
                                   options, false, "");

  // ---- Table 2: paper scale ----------------------------------------------------------------
  rlmpc::ClosedLoopSettings<double> paper_loop = loop;
  paper_loop.steps = 700;  // k = 0..699, 0-7 s
  paper_loop.cost_window_end = 7.0;
  Simulator paper_simulator(paper_loop);
  const Bench paper_bench{model, NonlinearPlant(qube, ts, 10), &paper_simulator};
  const auto paper_settings = rlmpc::qube_paper_scale_mpc_settings<double>();
  std::vector<Column> paper_columns;
  paper_columns.push_back(make_column("mpc", std::make_shared<Mpc>(model, paper_settings)));
  paper_columns.push_back(make_column("drmpc", std::make_shared<Drmpc>(model, paper_settings)));

  std::printf("\nPaper scale: MATLAB toolbox weight semantics Q = diag(25,25,0,0), R = 0.25, cost\n");
  std::printf("on x(1..N) vs the reference at t_k + i Ts; linear plant; J = (sum_{k=0}^{699} l_k) / 7 s\n");
  std::printf("(no dt factor), l = the J_ac stage cost. %% columns: difference from the paper.\n\n");
  print_table(paper_columns, {PlantKind::Linear}, paper_bench, options, true, "paper_scale_");

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("\nLargest |DRMPC - MPC| difference in table 1: %.3f %% (target <= 0.5 %%).\n", worst);
  if (options.csv) std::printf("Trajectories written to %s/\n", options.out.string().c_str());
  std::printf("Total run time %.2f s.\n", seconds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  std::string out = options.out.string();
  bool no_csv = false;
  rlmpc_examples::CommandLine cli(
      "Table II analog: MPC, DRMPC and NNMPC on the linear and the nonlinear QUBE-Servo 2 "
      "(sin(t), 0.8 sin(t), sin(2t)), then the paper-scale table; CSV trajectories.",
      "pendulum_compare");
  cli.add_text("--out", out, "directory of the CSV trajectories (created if its parent exists)", "DIR");
  cli.add_number("--seconds", options.seconds,
                 "simulated time and J_ac window [0, T] of table 1 [s]",
                 rlmpc_examples::closed(0.01, kMaxSeconds));
  cli.add_flag("--no-csv", no_csv, "write no CSV files");
  return cli.run(argc, argv, [&] {
    options.out = out;
    options.csv = !no_csv;
    if (options.csv) rlmpc_examples::require_output_directory(cli, "--out", options.out);  // before any work
    return compare(options);
  });
}
