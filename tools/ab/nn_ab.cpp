// A/B of the network kernels of two versions of the library in ONE process (issue 20): the
// single-sample 10-128-1 forward (float and double, throughput and latency), the batch-64
// forward + backward of the 11-128-128-1 critic and the DDPG update (critic 2x128 and 1x128,
// batch 64 and 128). This file is compiled twice, once against each version's include/ (the
// baseline's namespace renamed with -Drlmpc=rlmpc_baseline, RUN_NAME naming the entry point), and
// tools/ab/nn-ab.sh links both objects with the driver below (AB_DRIVER).
//
// Times are this thread's CPU time (CLOCK_THREAD_CPUTIME_ID), not wall time: on the shared
// machine a chunk preempted for another process's time slice would otherwise count it.
// Each round runs every case once per version, the order of the two versions swapped from one
// round to the next, so both see the same load; a version's figure in a round is the best of
// three chunks. The report per case: the median over the rounds of each version, the share of
// the FMA peak (bench/fma_peak.hpp, measured in this process) of each median, and the median of
// the per-round ratios baseline / candidate (> 1: the candidate is faster) with their range. The
// load average is printed before and after, and for the DDPG cases whether the two versions'
// learners hold bit-identical parameters after the same updates (a kernel that only reorders
// work keeps them).
//
// Latency cases: "x0" feeds the output back into x(0) only (bench_nn's ForwardLatency); "all"
// adds it to every input, so that no part of the first layer can start before the previous
// output is known (the honest chain of a control loop whose whole state changes).
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

namespace ab {
enum Case : int {
  kForwardF32Throughput,
  kForwardF32LatencyX0,
  kForwardF32LatencyAll,
  kForwardF64Throughput,
  kForwardF64LatencyAll,
  kRlPlusMpcF32Throughput,
  kBatch64Critic2F32,
  kDdpg2x128B64,
  kDdpg1x128B64,
  kDdpg2x128B128,
  kDdpg1x128B128,
  kCaseCount
};
}  // namespace ab

#ifdef AB_DRIVER
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include <rlmpc/rl/ddpg.hpp>

#include "../../bench/flop_count.hpp"
#include "../../bench/fma_peak.hpp"

extern "C" double run_baseline(int which, int calls);
extern "C" double run_candidate(int which, int calls);
extern "C" std::uint64_t hash_baseline(int which);
extern "C" std::uint64_t hash_candidate(int which);

namespace {
std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
}  // namespace

int main(int argc, char** argv) {
  using namespace ab;
  const int rounds = argc > 1 ? std::atoi(argv[1]) : 15;
  const char* only = argc > 2 ? argv[2] : "";
  using A = rlmpc::DdpgActor<float, 10>;
  using Ad = rlmpc::DdpgActor<double, 10>;
  using C2 = rlmpc::DdpgCritic<float, 10>;
  using C1 = rlmpc::DdpgCriticOneHidden<float, 10>;
  struct Spec {
    const char* name;
    int calls;         // per chunk
    double scale;      // seconds -> printed unit
    const char* unit;
    double flops;      // per call
    bool f64;
  };
  const std::array<Spec, kCaseCount> specs{{
      {"forward 10-128-1 f32, throughput", 100000, 1e9, "ns", rlmpc_bench::forward_flops<A>(), false},
      {"forward 10-128-1 f32, latency x0", 100000, 1e9, "ns", rlmpc_bench::forward_flops<A>(), false},
      {"forward 10-128-1 f32, latency all", 100000, 1e9, "ns", rlmpc_bench::forward_flops<A>(), false},
      {"forward 10-128-1 f64, throughput", 100000, 1e9, "ns", rlmpc_bench::forward_flops<Ad>(), true},
      {"forward 10-128-1 f64, latency all", 100000, 1e9, "ns", rlmpc_bench::forward_flops<Ad>(), true},
      {"two 10-128-1 forwards f32 (RL + MPC), throughput", 50000, 1e9, "ns", 2 * rlmpc_bench::forward_flops<A>(),
       false},
      {"batch-64 fwd+bwd 11-128-128-1 f32", 100, 1e6, "us",
       64 * (rlmpc_bench::forward_flops<C2>() + rlmpc_bench::backward_flops<C2>(true, C2::kInputs)), false},
      {"DDPG update 2x128, batch 64", 40, 1e6, "us", rlmpc_bench::ddpg_update_flops<A, C2>(64), false},
      {"DDPG update 1x128, batch 64", 300, 1e6, "us", rlmpc_bench::ddpg_update_flops<A, C1>(64), false},
      {"DDPG update 2x128, batch 128", 20, 1e6, "us", rlmpc_bench::ddpg_update_flops<A, C2>(128), false},
      {"DDPG update 1x128, batch 128", 150, 1e6, "us", rlmpc_bench::ddpg_update_flops<A, C1>(128), false},
  }};
  const double peak32 = rlmpc_bench::peak_gflops<float>();
  const double peak64 = rlmpc_bench::peak_gflops<double>();
  std::printf("load average before: %s; FMA peak float %.1f, double %.1f GFLOP/s; %d rounds\n",
              load_average().c_str(), peak32, peak64, rounds);
  std::array<std::vector<double>, kCaseCount> base, cand, ratio;
  std::array<int, kCaseCount> skipped_rounds{};
  for (int c = 0; c < kCaseCount; ++c) {
    if (*only && std::string(specs[c].name).find(only) == std::string::npos) continue;
    run_baseline(c, 1);  // set-up outside the timing
    run_candidate(c, 1);
  }
  for (int r = 0; r < rounds; ++r) {
    for (int c = 0; c < kCaseCount; ++c) {
      if (*only && std::string(specs[c].name).find(only) == std::string::npos) continue;
      double tb = 1e30, tc = 1e30;
      bool skipped = false;
      const auto keep_best = [&](double& best, double t) {
        skipped = skipped || std::isnan(t);
        best = std::min(best, t);
      };
      for (int k = 0; k < 3; ++k) {
        if ((r + k) % 2 == 0) {
          keep_best(tb, run_baseline(c, specs[c].calls));
          keep_best(tc, run_candidate(c, specs[c].calls));
        } else {
          keep_best(tc, run_candidate(c, specs[c].calls));
          keep_best(tb, run_baseline(c, specs[c].calls));
        }
      }
      if (skipped) {  // a learner skipped an update (NaN): not a comparable round
        ++skipped_rounds[c];
        continue;
      }
      base[c].push_back(tb);
      cand[c].push_back(tc);
      ratio[c].push_back(tb / tc);
    }
  }
  std::printf("load average after: %s\n", load_average().c_str());
  std::printf("%-50s %12s %12s %8s %8s %7s %15s\n", "case (median of rounds)", "baseline", "candidate", "share b",
              "share c", "ratio", "ratio min-max");
  for (int c = 0; c < kCaseCount; ++c) {
    if (base[c].empty()) {
      if (skipped_rounds[c] > 0) std::printf("%-50s every round skipped an update\n", specs[c].name);
      continue;
    }
    const Spec& s = specs[c];
    const double b = median(base[c]), k = median(cand[c]);
    const double peak = (s.f64 ? peak64 : peak32) * 1e9;
    const auto [low, high] = std::minmax_element(ratio[c].begin(), ratio[c].end());
    std::printf("%-50s %9.2f %s %9.2f %s %7.1f%% %7.1f%% %7.3f %7.3f-%.3f\n", s.name, b * s.scale, s.unit,
                k * s.scale, s.unit, 100 * s.flops / (b * peak), 100 * s.flops / (k * peak), median(ratio[c]), *low,
                *high);
    if (skipped_rounds[c] > 0) std::printf("  (%d rounds left out: an update was skipped)\n", skipped_rounds[c]);
    if (hash_baseline(c) != 0) {
      std::printf("  learners after the same updates: %s\n",
                  hash_baseline(c) == hash_candidate(c) ? "bit-identical parameters" : "parameters DIFFER");
    }
  }
}
#else
#include <time.h>

#include <rlmpc/rl/ddpg.hpp>

#include "../../bench/ddpg_fixture.hpp"

namespace {
using Actor = rlmpc::DdpgActor<float, 10>;
using ActorD = rlmpc::DdpgActor<double, 10>;
using Critic2 = rlmpc::DdpgCritic<float, 10>;

template <typename Net>
std::unique_ptr<Net> make_net(std::uint64_t seed) {
  auto n = std::make_unique<Net>();
  n->initialize(seed, rlmpc::Initialization::PerActivation);
  n->template weights<1>() *= typename Net::ScalarType(0.1);
  n->output_scale().setConstant(typename Net::ScalarType(12));
  return n;
}

// This thread's CPU time (the machine is shared: a preempted chunk would otherwise count the
// other processes' time slices).
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
double seconds_since(double start) { return cpu_seconds() - start; }

// Seconds per call: independent inputs (a ring of 64), outputs summed.
template <typename Net>
double forward_throughput(const Net& net, int calls) {
  std::array<typename Net::Input, 64> inputs;
  for (std::size_t i = 0; i < inputs.size(); ++i) inputs[i].setConstant(typename Net::ScalarType(0.01) * i);
  typename Net::ScalarType sum = 0;
  const double start = cpu_seconds();
  for (int i = 0; i < calls; ++i) sum += net.forward(inputs[i & 63])(0);
  const double s = seconds_since(start);
  volatile auto keep = sum;
  (void)keep;
  return s / calls;
}

// Seconds per call in a latency chain: y fed back into x(0) (All = false) or into every input.
template <bool All, typename Net>
double forward_latency(const Net& net, int calls) {
  using S = typename Net::ScalarType;
  typename Net::Input base;
  for (int i = 0; i < base.size(); ++i) base(i) = S(0.1) * S(i) - S(0.3);
  typename Net::Input x = base;
  const double start = cpu_seconds();
  for (int i = 0; i < calls; ++i) {
    const S y = net.forward(x)(0);
    if constexpr (All) {
      x = base.array() + S(1e-3) * y;
    } else {
      x(0) = base(0) + S(1e-3) * y;
    }
  }
  const double s = seconds_since(start);
  volatile S keep = x(0);
  (void)keep;
  return s / calls;
}

template <typename Net>
double two_forwards_throughput(const Net& a, const Net& b, int calls) {
  std::array<typename Net::Input, 64> inputs;
  for (std::size_t i = 0; i < inputs.size(); ++i) inputs[i].setConstant(typename Net::ScalarType(0.01) * i);
  typename Net::ScalarType sum = 0;
  const double start = cpu_seconds();
  for (int i = 0; i < calls; ++i) sum += a.forward(inputs[i & 63])(0) + b.forward(inputs[i & 63])(0);
  const double s = seconds_since(start);
  volatile auto keep = sum;
  (void)keep;
  return s / calls;
}

struct BatchCritic {
  static constexpr int kBatch = 64;
  std::unique_ptr<Critic2> net = std::make_unique<Critic2>();
  std::unique_ptr<Critic2::Tape<kBatch>> tape = std::make_unique<Critic2::Tape<kBatch>>();
  Eigen::Matrix<float, Critic2::kInputs, kBatch> x = Eigen::Matrix<float, Critic2::kInputs, kBatch>::Random();
  Eigen::Matrix<float, 1, kBatch> dy = Eigen::Matrix<float, 1, kBatch>::Random();
  Eigen::Matrix<float, Critic2::kInputs, kBatch> dx;
  std::vector<float> gradient = std::vector<float>(Critic2::kParameterCount);
  BatchCritic() { net->initialize(1); }
  double time(int calls) {
    Eigen::Map<Eigen::VectorXf> g(gradient.data(), Critic2::kParameterCount);
    const double start = cpu_seconds();
    for (int i = 0; i < calls; ++i) {
      net->forward(x, *tape);
      net->backward(*tape, dy, g, &dx);
    }
    const double s = seconds_since(start);
    volatile float keep = gradient[7];
    (void)keep;
    return s / calls;
  }
};

template <typename Critic, int Batch>
class Learner {
 public:
  using Ddpg = rlmpc::Ddpg<float, Actor, Critic, 100000, Batch>;
  Learner() {
    learner_ = rlmpc_bench::filled_learner<Ddpg>(rlmpc_bench::update_benchmark_settings(15.0f), 100000);
  }
  double time(int updates) {
    const double start = cpu_seconds();
    int skipped = 0;
    for (int i = 0; i < updates; ++i) skipped += learner_->update().status != rlmpc::DdpgStatus::Updated;
    const double s = seconds_since(start);
    // A skipped update (non-finite batch) costs a fraction of a real one: not an update time.
    return skipped == 0 ? s / updates : std::numeric_limits<double>::quiet_NaN();
  }
  // FNV-1a over the bits of the actor's and the critic's parameters.
  std::uint64_t hash() const {
    std::uint64_t h = 1469598103934665603ULL;
    const auto add = [&](const float* p, int n) {
      for (int i = 0; i < n; ++i) {
        std::uint32_t bits;
        std::memcpy(&bits, p + i, sizeof bits);
        h = (h ^ bits) * 1099511628211ULL;
      }
    };
    add(learner_->actor().parameter_data(), Actor::kParameterCount);
    add(learner_->critic().parameter_data(), Critic::kParameterCount);
    return h;
  }

 private:
  std::unique_ptr<Ddpg> learner_;
};

template <typename T>
T& lazy() {
  static T instance;
  return instance;
}
}  // namespace

// The learners' parameters after every update this process ran (both versions run the same
// number): equal hashes mean the two versions trained bit for bit the same; 0 for the other cases.
extern "C" std::uint64_t HASH_NAME(int which) {
  switch (which) {
    case ab::kDdpg2x128B64: return lazy<Learner<Critic2, 64>>().hash();
    case ab::kDdpg1x128B64: return lazy<Learner<rlmpc::DdpgCriticOneHidden<float, 10>, 64>>().hash();
    case ab::kDdpg2x128B128: return lazy<Learner<Critic2, 128>>().hash();
    case ab::kDdpg1x128B128: return lazy<Learner<rlmpc::DdpgCriticOneHidden<float, 10>, 128>>().hash();
    default: return 0;
  }
}

extern "C" double RUN_NAME(int which, int calls) {
  static const auto net = make_net<Actor>(1);
  static const auto net2 = make_net<Actor>(3);
  static const auto netd = make_net<ActorD>(1);
  switch (which) {
    case ab::kForwardF32Throughput: return forward_throughput(*net, calls);
    case ab::kForwardF32LatencyX0: return forward_latency<false>(*net, calls);
    case ab::kForwardF32LatencyAll: return forward_latency<true>(*net, calls);
    case ab::kForwardF64Throughput: return forward_throughput(*netd, calls);
    case ab::kForwardF64LatencyAll: return forward_latency<true>(*netd, calls);
    case ab::kRlPlusMpcF32Throughput: return two_forwards_throughput(*net, *net2, calls);
    case ab::kBatch64Critic2F32: return lazy<BatchCritic>().time(calls);
    case ab::kDdpg2x128B64: return lazy<Learner<Critic2, 64>>().time(calls);
    case ab::kDdpg1x128B64: return lazy<Learner<rlmpc::DdpgCriticOneHidden<float, 10>, 64>>().time(calls);
    case ab::kDdpg2x128B128: return lazy<Learner<Critic2, 128>>().time(calls);
    case ab::kDdpg1x128B128: return lazy<Learner<rlmpc::DdpgCriticOneHidden<float, 10>, 128>>().time(calls);
    default: return 0.0;
  }
}
#endif
