// Compares the MPC step (the paper's Mpc<4, 1, 50>) of two versions of the library in ONE
// process: this file is compiled twice, once against each version's include/ (the baseline's
// namespaces renamed with -Drlmpc=rlmpc_baseline -Drlmpc_bench=rlmpc_bench_baseline, RUN_NAME
// naming the entry point), and tools/ab/mpc-step-ab.sh links both objects with the driver below
// (AB_DRIVER). Each version replays the closed loops of bench/mpc_scenarios.hpp (S1 sin t,
// S3 square, S4 kicked sine, and S3's states solved cold), passes alternating between the
// versions, every step timed on its own; the report is the median, p99 and max per step, the
// same over the steps that call the solver, and the candidate / baseline ratios; also the mean
// of the middle 80 % (p10 to p90), which resolves differences below the clock's granularity
// (steady_clock steps of about 10 ns on the 2-vCPU EPYC, where a median moves only by whole steps).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

struct AbSample {
  double us;
  bool solver;
};

#ifdef AB_DRIVER
extern "C" void run_baseline(int scenario, int cold, AbSample* out);
extern "C" void run_candidate(int scenario, int cold, AbSample* out);
constexpr int kSteps = 1000;

namespace {
struct Stats {
  double median = 0, p99 = 0, max = 0, mid_mean = 0;
};
Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto q = [&](double f) { return v[static_cast<std::size_t>(f * static_cast<double>(v.size() - 1))]; };
  s.median = q(0.5);
  s.p99 = q(0.99);
  s.max = v.back();
  const auto lo = static_cast<std::size_t>(0.1 * static_cast<double>(v.size()));
  const auto hi = std::max(lo + 1, static_cast<std::size_t>(0.9 * static_cast<double>(v.size())));
  double sum = 0;
  for (std::size_t i = lo; i < hi; ++i) sum += v[i];
  s.mid_mean = sum / static_cast<double>(hi - lo);
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  const int passes = argc > 1 ? std::atoi(argv[1]) : 20;
  const char* names[] = {"S1 sin t", "S3 square", "S4 kicked sine", "S3 cold steps"};
  const int scenario[] = {0, 2, 3, 2};
  const int cold[] = {0, 0, 0, 1};
  std::vector<AbSample> buffer(kSteps);
  for (int c = 0; c < 4; ++c) {
    std::vector<double> all[2], solver[2];
    for (int p = 0; p < passes; ++p) {
      for (int version = 0; version < 2; ++version) {
        (version == 0 ? run_baseline : run_candidate)(scenario[c], cold[c], buffer.data());
        if (p == 0) continue;  // warm-up pass
        for (const auto& s : buffer) {
          all[version].push_back(s.us);
          if (s.solver) solver[version].push_back(s.us);
        }
      }
    }
    const Stats b = stats(all[0]), k = stats(all[1]), bs = stats(solver[0]), ks = stats(solver[1]);
    std::printf("%-15s all steps   median %.3f -> %.3f (x%.2f)  mid-mean %.4f -> %.4f (x%.3f)  p99 %.3f -> %.3f (x%.2f)  max %.1f -> %.1f us\n",
                names[c], b.median, k.median, k.median / b.median, b.mid_mean, k.mid_mean, k.mid_mean / b.mid_mean, b.p99,
                k.p99, k.p99 / b.p99, b.max, k.max);
    if (!solver[0].empty()) {
      std::printf("%-15s solver steps median %.3f -> %.3f (x%.2f)  mid-mean %.4f -> %.4f (x%.3f)  p99 %.3f -> %.3f (x%.2f)  max %.1f -> %.1f us (%zu steps)\n",
                  "", bs.median, ks.median, ks.median / bs.median, bs.mid_mean, ks.mid_mean, ks.mid_mean / bs.mid_mean,
                  bs.p99, ks.p99, ks.p99 / bs.p99, bs.max, ks.max, solver[1].size() / static_cast<std::size_t>(passes - 1));
    }
  }
}
#else
#include <chrono>
#include <memory>

#include "../../bench/mpc_scenarios.hpp"

namespace {
using PaperMpc = rlmpc::Mpc<4, 1, rlmpc::kQubePaperHorizon>;
struct Replay {
  std::unique_ptr<PaperMpc> mpc;
  std::vector<PaperMpc::State> states[4];
};
}  // namespace

extern "C" void RUN_NAME(int scenario, int cold, AbSample* out) {
  static Replay r = [] {
    Replay x;
    x.mpc = std::make_unique<PaperMpc>(rlmpc_bench::paper_model<double>(), rlmpc::qube_paper_mpc_settings<double>());
    for (int s = 0; s < 4; ++s) x.states[s] = rlmpc_bench::record_scenario(*x.mpc, static_cast<rlmpc_bench::Scenario>(s));
    return x;
  }();
  const auto s = static_cast<rlmpc_bench::Scenario>(scenario);
  PaperMpc::ReferenceWindow w;
  r.mpc->reset();
  for (int k = 0; k < rlmpc_bench::kScenarioSteps; ++k) {
    rlmpc_bench::fill_scenario_window(s, k, w);
    if (cold) r.mpc->reset();
    const auto start = std::chrono::steady_clock::now();
    const auto step = r.mpc->step(r.states[scenario][static_cast<std::size_t>(k)], w);
    const auto stop = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(step);
    out[k] = {std::chrono::duration<double, std::micro>(stop - start).count(), !step.unconstrained};
  }
}
#endif
