// NNMPC costs (issue 4, "Speed"): the policy's act (downsampling + one 10-128-1 forward pass +
// conversions), as throughput (independent inputs) and latency (each state depends on the
// previous output); the DRMPC it replaces, for scale; dataset generation throughput (labelled
// samples per second: random samples and closed-loop rollouts); and the time of a short fixed
// training run to the target validation error (bench_nnmpc_training below).
#include <benchmark/benchmark.h>

#include <memory>

#include <rlmpc/control/nnmpc.hpp>
#include <rlmpc/control/nnmpc_dataset.hpp>
#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/drmpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/reference/horizon_window.hpp>
#include <rlmpc/reference/reference_signal.hpp>

namespace {

using PaperDrmpc = rlmpc::Drmpc<4, 1, 50, 10>;
using Generator = rlmpc::NnmpcDatasetGenerator<PaperDrmpc>;

rlmpc::DiscreteLtiModel<4, 1> plant_model() {
  return rlmpc::discretize_zoh(rlmpc::QubeServo2<double>{}.linearized(), 0.01);
}

rlmpc::NnmpcNetwork bench_network() {
  rlmpc::NnmpcNetwork net;
  net.initialize(1, rlmpc::Initialization::PerActivation);
  net.output_scale()(0) = 12.0f;
  return net;
}

// A window per sample of sin(2t): the realistic input of one control step.
std::vector<rlmpc::QubeNnmpc::ReferenceWindow> sine_windows(int count) {
  std::vector<rlmpc::QubeNnmpc::ReferenceWindow> windows(static_cast<std::size_t>(count));
  const rlmpc::SineReference<double> sine{1.0, 2.0, 0.0, 0.0};
  for (int k = 0; k < count; ++k) rlmpc::fill_horizon_window(sine, 0.01 * k, 0.01, windows[static_cast<std::size_t>(k)]);
  return windows;
}

void BM_NnmpcActThroughput(benchmark::State& state) {
  rlmpc::QubeNnmpc policy(bench_network());
  const auto windows = sine_windows(64);
  const rlmpc::QubeNnmpc::State x(0.1, 0.02, -0.3, 0.4);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(policy.act(x, windows[k++ & 63]));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_NnmpcActThroughput);

void BM_NnmpcActFromPointsLatency(benchmark::State& state) {
  rlmpc::QubeNnmpc policy(bench_network());
  rlmpc::QubeNnmpc::State x(0.1, 0.02, -0.3, 0.4);
  const rlmpc::QubeNnmpc::Points points = rlmpc::QubeNnmpc::Points::Constant(0.5);
  for (auto _ : state) {
    const auto a = policy.act_from_points(x, points);
    x(2) = 1e-3 * a.u(0);  // the next input depends on this output
  }
  benchmark::DoNotOptimize(x);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_NnmpcActFromPointsLatency);

void BM_DrmpcActFromPoints(benchmark::State& state) {
  auto drmpc = std::make_unique<PaperDrmpc>(plant_model(), rlmpc::qube_paper_mpc_settings<double>());
  const auto model = plant_model();
  const rlmpc::SineReference<double> sine{1.0, 2.0, 0.0, 0.0};
  PaperDrmpc::ReferenceWindow w;
  PaperDrmpc::Points points;
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  int k = 0;
  for (auto _ : state) {
    rlmpc::fill_horizon_window(sine, 0.01 * (k % 700), 0.01, w);
    rlmpc::Downsampler<50, 10>::downsample_row(w, 0, points);
    const auto a = drmpc->act_from_points(x, points);
    x = model.next(x, a.u);
    if (++k % 700 == 0) x.setZero();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DrmpcActFromPoints)->Unit(benchmark::kMicrosecond);

// Labelled samples per second: uniform states x the reference family.
void BM_DatasetRandomSamples(benchmark::State& state) {
  auto drmpc = std::make_unique<PaperDrmpc>(plant_model(), rlmpc::qube_paper_mpc_settings<double>());
  auto generator = std::make_unique<Generator>(*drmpc, Generator::Settings{});
  Generator::Dataset data;
  const int batch = 1000;
  for (auto _ : state) {
    data.clear();
    benchmark::DoNotOptimize(generator->add_random_samples(batch, data));
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_DatasetRandomSamples)->Unit(benchmark::kMillisecond);

// Labelled samples per second: DRMPC rollouts on the linear plant (driver + label solves).
void BM_DatasetDrmpcRollouts(benchmark::State& state) {
  auto drmpc = std::make_unique<PaperDrmpc>(plant_model(), rlmpc::qube_paper_mpc_settings<double>());
  auto driver = std::make_unique<PaperDrmpc>(*drmpc);
  auto generator = std::make_unique<Generator>(*drmpc, Generator::Settings{});
  const auto model = plant_model();
  Generator::Dataset data;
  std::int64_t samples = 0;
  for (auto _ : state) {
    data.clear();
    samples += generator->add_rollouts(model, *driver, 2, data).added;
  }
  state.SetItemsProcessed(samples);
}
BENCHMARK(BM_DatasetDrmpcRollouts)->Unit(benchmark::kMillisecond);

}  // namespace
