// Where the single-sample 10-128-1 forward spends its time (issue 20: the floor of the forward
// targets). Times, best of 300 windows of 2000 calls (wall clock; the best window is the one no
// other process interrupted), the library's Mlp::forward of networks that differ in one part:
//   10-128-1 ReLU/Tanh (the NNMPC and the actor), the same with an Identity output (no tanh),
//   with no ReLU either, and a 10-16-1 network (1/8 of the multiply-adds, the same chain of 10
//   dependent FMAs, the same reduction and output) with Identity and Tanh outputs;
// each as throughput (independent inputs) and as latency (the output fed back into x(0) only,
// as bench_nn's ForwardLatency, and into every input).
//   g++ -O3 -march=native -DNDEBUG -std=c++20 -w -Iinclude -isystem /usr/include/eigen3 tools/ab/forward_parts.cpp -o /tmp/forward_parts && /tmp/forward_parts
// (from the repository root; -w: GCC 12 warns inside its own AVX-512 headers and Eigen).
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>

#include <rlmpc/nn/mlp.hpp>

namespace {
using namespace rlmpc;

template <class Net, bool All>
double latency(const Net& net) {
  using S = typename Net::ScalarType;
  typename Net::Input base;
  for (int i = 0; i < base.size(); ++i) base(i) = S(0.1) * S(i) - S(0.3);
  typename Net::Input x = base;
  double best = 1e9;
  for (int rep = 0; rep < 300; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 2000; ++i) {
      const S y = net.forward(x)(0);
      if constexpr (All) {
        x = base.array() + S(1e-3) * y;
      } else {
        x(0) = base(0) + S(1e-3) * y;
      }
    }
    best = std::min(best, std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / 2000);
  }
  volatile S keep = x(0);
  (void)keep;
  return best;
}

template <class Net>
double throughput(const Net& net) {
  using S = typename Net::ScalarType;
  std::array<typename Net::Input, 64> in;
  for (int i = 0; i < 64; ++i) in[i].setConstant(S(0.01) * S(i));
  double best = 1e9;
  S sum = 0;
  for (int rep = 0; rep < 300; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 2000; ++i) sum += net.forward(in[i & 63])(0);
    best = std::min(best, std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / 2000);
  }
  volatile S keep = sum;
  (void)keep;
  return best;
}

template <class Net>
Net make() {
  Net n;
  n.initialize(1, Initialization::PerActivation);
  n.template weights<1>() *= 0.1f;
  return n;
}

template <class Net>
void report(const char* name) {
  const Net net = make<Net>();
  std::printf("%-34s throughput %6.2f ns, latency x(0) %6.2f ns, latency all inputs %6.2f ns\n", name,
              throughput(net), latency<Net, false>(net), latency<Net, true>(net));
}
}  // namespace

int main() {
  for (int round = 0; round < 3; ++round) {
    report<Mlp<float, Dense<10, 128, ReLU>, Dense<128, 1, Tanh>>>("10-128-1 ReLU, Tanh (library)");
    report<Mlp<float, Dense<10, 128, ReLU>, Dense<128, 1, Identity>>>("10-128-1 ReLU, Identity out");
    report<Mlp<float, Dense<10, 128, Identity>, Dense<128, 1, Identity>>>("10-128-1 Identity, Identity out");
    report<Mlp<float, Dense<10, 16, ReLU>, Dense<16, 1, Identity>>>("10-16-1 ReLU, Identity out");
    report<Mlp<float, Dense<10, 16, ReLU>, Dense<16, 1, Tanh>>>("10-16-1 ReLU, Tanh");
  }
}
