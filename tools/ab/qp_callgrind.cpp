// Instruction counts of the QP solver inside the paper's MPC (docs/qp.md, "Speed of the solver
// steps"): records the S3 and S4 closed loops of bench/mpc_scenarios.hpp, then replays their
// states through Mpc::step, warm (mode 0: the MPC's own warm start from step to step) or cold
// (mode 1: reset before every step); mode 2 prints every step's status, iterations and u (a
// version's results, for diffing two versions). Run under valgrind, which counts instructions
// reliably on a loaded machine where wall time does not: tools/ab/qp-callgrind.sh.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "mpc_scenarios.hpp"

using PaperMpc = rlmpc::Mpc<4, 1, rlmpc::kQubePaperHorizon>;

int main(int argc, char** argv) {
  const int mode = argc > 1 ? std::atoi(argv[1]) : 0;
  auto mpc = std::make_unique<PaperMpc>(rlmpc_bench::paper_model<double>(), rlmpc::qube_paper_mpc_settings<double>());
  const rlmpc_bench::Scenario scenarios[] = {rlmpc_bench::Scenario::Square, rlmpc_bench::Scenario::KickedSine};
  std::vector<PaperMpc::State> states[2];
  for (int s = 0; s < 2; ++s) states[s] = rlmpc_bench::record_scenario(*mpc, scenarios[s]);
  PaperMpc::ReferenceWindow window;
  long solver_calls = 0;
  double checksum = 0;
  for (int s = 0; s < 2; ++s) {
    mpc->reset();
    for (int k = 0; k < rlmpc_bench::kScenarioSteps; ++k) {
      rlmpc_bench::fill_scenario_window(scenarios[s], k, window);
      if (mode == 1) mpc->reset();
      const auto step = mpc->step(states[s][static_cast<std::size_t>(k)], window);
      if (!step.unconstrained) ++solver_calls;
      checksum += step.u(0);
      if (mode == 2) std::printf("%d %d %d %d %.17g\n", s, k, static_cast<int>(step.status), step.iterations, step.u(0));
    }
  }
  std::fprintf(stderr, "solver calls %ld checksum %.17g\n", solver_calls, checksum);
}
