// io benchmarks: the estimator update, one Ts of the simulated QUBE (10 RK4 sub-steps; ideal
// and lab profile), and a loop step (read, estimate, window, act, write, checks) with a
// zero policy (the loop's own overhead) and with the paper's MPC on the lab plant, all on the
// simulated clock so that they measure CPU time, not sleeping.
#include <benchmark/benchmark.h>

#include <memory>
#include <numbers>

#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/io/state_estimator.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace {

using namespace rlmpc;

struct ZeroPolicy {
  using Scalar = double;
  static constexpr int kStates = 4;
  static constexpr int kInputs = 1;
  static constexpr int kHorizon = 50;
  using State = Eigen::Matrix<double, 4, 1>;
  using ReferenceWindow = Eigen::Matrix<double, 4, 51>;
  PolicyAction<double, 1> act(const State& x, const ReferenceWindow& w) {
    benchmark::DoNotOptimize(x.data());
    benchmark::DoNotOptimize(w.data());
    return {};
  }
  void reset() {}
};

void BM_EstimatorUpdate(benchmark::State& state) {
  StateEstimator<double> estimator;
  estimator.reset(0.0, 0.0);
  double y = 0;
  for (auto _ : state) {
    y += 1e-3;
    benchmark::DoNotOptimize(estimator.update(y, -y).data());
  }
}
BENCHMARK(BM_EstimatorUpdate);

void BM_SimulatedQubeStep(benchmark::State& state) {
  SimulatedQube<double> plant(state.range(0) ? lab_profile<double>() : nominal_profile<double>());
  plant.reset(SimulatedQube<double>::State(0.0, std::numbers::pi, 0.0, 0.0));
  double u = 0.5;
  for (auto _ : state) {
    plant.step(u);
    u = -u;
    benchmark::DoNotOptimize(plant.read());
  }
  state.SetLabel(state.range(0) ? "lab" : "nominal");
}
BENCHMARK(BM_SimulatedQubeStep)->Arg(0)->Arg(1);

// One loop run of 100 steps per iteration; items = steps.
template <typename P>
void loop_benchmark(benchmark::State& state, P& policy, const SimulatedQubeSettings<double>& profile) {
  auto loop = std::make_unique<FixedRateLoop<P>>();
  SimulatedQube<double> plant(profile);
  const SineReference<double> reference{1.0};
  for (auto _ : state) {
    plant.reset(SimulatedQube<double>::State::Zero());
    const auto r = loop->run(plant, policy, reference, 1.0);
    benchmark::DoNotOptimize(r.average_cost);
  }
  state.SetItemsProcessed(state.iterations() * 100);
}

void BM_LoopStepZeroPolicy(benchmark::State& state) {
  ZeroPolicy policy;
  loop_benchmark(state, policy, lab_profile<double>());
}
BENCHMARK(BM_LoopStepZeroPolicy)->Unit(benchmark::kMicrosecond);

void BM_LoopStepMpcLab(benchmark::State& state) {
  using PaperMpc = Mpc<4, 1, kQubePaperHorizon, double>;
  const auto model = discretize_zoh(QubeServo2<double>().linearized(), kQubePaperSampleTime);
  auto mpc = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  loop_benchmark(state, *mpc, lab_profile<double>());
}
BENCHMARK(BM_LoopStepMpcLab)->Unit(benchmark::kMicrosecond);

}  // namespace
