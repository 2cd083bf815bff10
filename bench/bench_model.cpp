// Model costs: one nonlinear derivative evaluation, one RK4 control period of the simulated
// plant (10 sub-steps of 1 ms), and the ZOH discretization (set-up cost).
#include <benchmark/benchmark.h>

#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/rk4.hpp>
#include <rlmpc/model/zoh_discretization.hpp>

namespace {

using Model = rlmpc::QubeServo2<double>;

void BM_QubeDerivative(benchmark::State& state) {
  const Model model{};
  Model::State x;
  x << 0.1, 0.05, 0.3, -0.2;
  const Model::Input u = Model::Input::Constant(1.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(model.derivative(x, u));
  }
}
BENCHMARK(BM_QubeDerivative);

void BM_QubeRk4ControlPeriod(benchmark::State& state) {
  const Model model{};
  Model::State x;
  x << 0.1, 0.05, 0.3, -0.2;
  const Model::Input u = Model::Input::Constant(1.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(rlmpc::rk4_integrate(model, x, u, 0.01, 10));
  }
}
BENCHMARK(BM_QubeRk4ControlPeriod);

void BM_ZohDiscretization(benchmark::State& state) {
  const auto linear = Model{}.linearized();
  for (auto _ : state) benchmark::DoNotOptimize(rlmpc::discretize_zoh(linear, 0.01));
}
BENCHMARK(BM_ZohDiscretization);

}  // namespace
