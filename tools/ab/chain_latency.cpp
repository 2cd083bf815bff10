// The latency floor of the single-sample 10-128-1 forward (issue 20's >= 50 % latency target):
// the latencies of the operations on its dependency chain, measured as long chains of dependent
// operations (ns per operation, best of 3000 windows of 4096), and the float Tanh's latency and
// throughput against the session-13 form (the double coefficients evaluated in float), one
// process, alternating.
//   g++ -O3 -march=native -DNDEBUG -std=c++20 -fno-tree-vectorize -w -Iinclude -isystem /usr/include/eigen3 tools/ab/chain_latency.cpp -o /tmp/chain_latency && /tmp/chain_latency
// (from the repository root; x86 with AVX-512F: the vector chains use its intrinsics;
// -fno-tree-vectorize: the tanh calls stay scalar, as in the single-sample forward; g++
// contracts a * b + c to fused multiply-adds in both forms, as in the project's build.)
// The chain of one forward whose output feeds every input (nn-ab.sh's "latency all"):
//   feedback x = base + 1e-3 y (1 FMA), normalisation (x - offset) .* scale (sub, mul),
//   broadcast of each input, 10 dependent FMAs per 16-float accumulator (layer 1), ReLU (max),
//   the output row's dot product: 8 products, a 3-level tree of vector adds, a 16-lane horizontal
//   sum (4 levels of shuffle + add), the bias (add), the tanh, the output scale (mul).
#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <rlmpc/nn/activation.hpp>

#ifndef __AVX512F__
#error "chain_latency needs AVX-512F (-march=native on an AVX-512 machine)"
#endif

namespace {
// Short windows, best of many: on the shared machine a window that another process's time slice
// interrupted is discarded (a long run is always interrupted).
constexpr int kOps = 1 << 12;
constexpr int kWindows = 3000;

template <typename F>
double best_ns_per_op(F&& chain, int ops_per_step = 1) {
  double best = 1e30;
  for (int run = 0; run < kWindows; ++run) {
    const auto t0 = std::chrono::steady_clock::now();
    chain();
    best = std::min(best, std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
  }
  return best / (static_cast<double>(kOps) * ops_per_step);
}

volatile float sink;
volatile float seed_a = 0.999f, seed_b = 1e-7f;

// The session-13 float Tanh: the double form's coefficients evaluated in float (its code then
// and now for double).
float old_tanh(float x) {
  constexpr float kClamp = 10.0f;
  const float xc = x > kClamp ? kClamp : (x < -kClamp ? -kClamp : x);
  const float t = xc * xc;
  const float t2 = t * t;
  const float p01 = float(0.999999981371904648705L) + float(0.13626925892861532495L) * t;
  const float p23 = float(0.00380238747747466710984L) + float(2.67067118038678554576e-05L) * t;
  const float p45 = float(2.75875327187103013597e-08L) + float(-1.01104841344371600196e-11L) * t;
  const float p = p01 + t2 * (p23 + t2 * p45);
  const float q01 = 1.0f + float(0.469602516391999162183L) * t;
  const float q23 = float(0.0270033164562360970717L) + float(0.000382340348628826427599L) * t;
  const float q = q01 + t2 * (q23 + t2 * float(1.19817850333015256009e-06L));
  const float y = xc * p / q;
  return y > 1.0f ? 1.0f : (y < -1.0f ? -1.0f : y);
}

template <typename Tanh>
double tanh_latency(Tanh tanh) {
  return best_ns_per_op([&] {
    float y = seed_a;
    const float b = seed_b;
    for (int i = 0; i < kOps; ++i) y = tanh(std::fma(y, 0.5f, b) + 0.3f);  // + one FMA and one add
    sink = y;
  });
}

template <typename Tanh>
double tanh_throughput(Tanh tanh) {
  return best_ns_per_op([&] {
    static float out[1024];
    const float b = seed_b;
    for (int i = 0; i < kOps; ++i) out[i & 1023] = tanh(b * static_cast<float>(i));
    sink = out[5];
  });
}
}  // namespace

int main() {
  const float a0 = seed_a, b0 = seed_b;
  const double fma_s = best_ns_per_op([&] {
    float a = a0;
    for (int i = 0; i < kOps; ++i) a = std::fma(a, a0, b0);
    sink = a;
  });
  const double add_s = best_ns_per_op([&] {
    float a = a0;
    for (int i = 0; i < kOps; ++i) a = a + b0;
    sink = a;
  });
  const double div_s = best_ns_per_op([&] {
    float a = a0;
    for (int i = 0; i < kOps; ++i) a = a0 / a;
    sink = a;
  });
  const __m512 va = _mm512_set1_ps(a0), vb = _mm512_set1_ps(b0);
  const double fma_v = best_ns_per_op([&] {
    __m512 a = va;
    for (int i = 0; i < kOps; ++i) a = _mm512_fmadd_ps(a, va, vb);
    sink = _mm512_reduce_add_ps(a);
  });
  const double add_v = best_ns_per_op([&] {
    __m512 a = va;
    for (int i = 0; i < kOps; ++i) a = _mm512_add_ps(a, vb);
    sink = _mm512_reduce_add_ps(a);
  });
  const double mul_v = best_ns_per_op([&] {
    __m512 a = va;
    for (int i = 0; i < kOps; ++i) a = _mm512_mul_ps(a, va);
    sink = _mm512_reduce_add_ps(a);
  });
  const double max_v = best_ns_per_op([&] {
    __m512 a = va;
    for (int i = 0; i < kOps; ++i) a = _mm512_max_ps(_mm512_min_ps(a, va), vb);
    sink = _mm512_reduce_add_ps(a);
  }, 2);
  // Horizontal sum of 16 lanes, then broadcast and added back in (the output's feedback into
  // the next forward's inputs): one step = reduce + broadcast + add; the add's latency subtracted.
  const double hsum_step = best_ns_per_op([&] {
    __m512 a = va;
    for (int i = 0; i < kOps; ++i) a = _mm512_add_ps(_mm512_set1_ps(_mm512_reduce_add_ps(a) * 1e-9f), va);
    sink = _mm512_reduce_add_ps(a);
  });
  std::printf("dependent chains, ns per operation (best of %d windows of %d):\n", kWindows, kOps);
  std::printf("  float FMA %.3f, add %.3f, division %.3f\n", fma_s, add_s, div_s);
  std::printf("  16-float FMA %.3f, add %.3f, mul %.3f, min/max %.3f\n", fma_v, add_v, mul_v, max_v);
  std::printf("  16-lane horizontal sum + broadcast + scalar mul + vector add: %.3f\n", hsum_step);
  double old_l = 1e30, new_l = 1e30, old_t = 1e30, new_t = 1e30;
  for (int round = 0; round < 3; ++round) {
    old_l = std::min(old_l, tanh_latency(old_tanh));
    new_l = std::min(new_l, tanh_latency([](float x) { return rlmpc::Tanh::apply(x); }));
    old_t = std::min(old_t, tanh_throughput(old_tanh));
    new_t = std::min(new_t, tanh_throughput([](float x) { return rlmpc::Tanh::apply(x); }));
  }
  std::printf("float tanh, ns (latency: the chain y = tanh(fma(y, 0.5, b) + 0.3) minus one FMA and one add):\n");
  std::printf("  session-13 form: latency %.2f, throughput %.2f per call\n", old_l - fma_s - add_s, old_t);
  std::printf("  Tanh::apply<float>: latency %.2f, throughput %.2f per call\n", new_l - fma_s - add_s, new_t);
  // The chain of one 10-128-1 forward from these latencies (see the top of the file).
  const double layer1 = 10 * fma_v;
  const double output = mul_v + 3 * add_v + (hsum_step - add_v);
  const double rest = fma_s + add_s + mul_v + max_v + add_s + fma_s;  // feedback, normalise, ReLU, bias, scale
  std::printf("10-128-1 chain floor: layer 1 (10 FMAs) %.2f + output dot product (mul, 3 adds, horizontal sum) %.2f + "
              "feedback, normalisation, ReLU, bias, scale %.2f + tanh %.2f = %.2f ns\n",
              layer1, output, rest, new_l - fma_s - add_s, layer1 + output + rest + new_l - fma_s - add_s);
  // The same with layer 1 as a full tree (every product independent: one FMA, then 4 levels of
  // adds over the 10 inputs and the bias), the shortest that layer can be.
  const double layer1_tree = fma_v + 4 * add_v;
  std::printf("  with layer 1 as a full tree (1 FMA + 4 adds, %.2f ns): %.2f ns; without the tanh as well: %.2f ns\n",
              layer1_tree, layer1_tree + output + rest + new_l - fma_s - add_s, layer1_tree + output + rest);
  return 0;
}
