// Accuracy of the solver on the cold 50-variable problems of
// ColdSolve.DenseFiftyVariableProblemsReachOptimalWithDefaults (tests/qp/test_cold_solves.cpp),
// 100 seeds for each m = 25, 50, 100 and cond(H) = 1e2 ... 1e8 instead of the test's 8: the worst
// scaled KKT residual (tests/qp's kkt_residuals) and the worst |z - z*| against the generator's
// known solution (docs/qp.md, "Accuracy" and "Refinement"). Build and run from the repository root:
//   g++ -O2 -DNDEBUG -std=c++20 -isystem /usr/include/eigen3 -Iinclude -Itests/qp
//     tools/ab/qp_accuracy.cpp tests/qp/qp_test_support.cpp -lgtest -pthread -o /tmp/qp_accuracy
//   /tmp/qp_accuracy
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "qp_solve_helpers.hpp"
#include "qp_test_support.hpp"
#include "rlmpc/qp/active_set_solver.hpp"

using namespace rlmpc;
using namespace rlmpc::test;

int main() {
  constexpr int n = 50;
  for (double condition : {1e2, 1e4, 1e6, 1e8}) {
    double worst_kkt = 0;
    double worst_z = 0;
    int optimal = 0;
    int total_runs = 0;
    for (int m : {25, 50, 100}) {
      for (int seed = 0; seed < 100; ++seed) {
        const KnownQp k = cold_dense_problem(n, m, condition, seed).known;
        ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(n, m);
        load(solver, k.qp);
        const Solved s = solve(solver, k.qp);
        ++total_runs;
        optimal += s.result.status == QpStatus::Optimal;
        worst_kkt = std::max(worst_kkt, kkt_residuals(k.qp, s.z, s.yb, s.yc).max());
        worst_z = std::max(worst_z, (s.z - k.z_star).cwiseAbs().maxCoeff());
      }
    }
    std::printf("cond %.0e: optimal %d/%d, worst scaled KKT %.2e, worst |z - z*| %.2e\n", condition, optimal, total_runs, worst_kkt, worst_z);
  }
}
