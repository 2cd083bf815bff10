// How close is the library's single-sample forward pass of the 10-128-1 actor/NNMPC network to
// what this CPU can do? This program times, in one process and alternating, the library's
// Mlp::forward and a hand-written AVX-512 kernel of the same network (first layer as 8
// accumulators of 16 floats, ReLU, dot product with the output row, the library's tanh), each
// in a latency chain (the next input depends on the output, as in a control loop), and the
// hand kernel's first layer alone (no activation, no output layer).
//   g++ -O3 -march=native -DNDEBUG -std=c++20 -Wno-uninitialized -Iinclude -isystem /usr/include/eigen3 tools/ab/forward_floor.cpp -o /tmp/forward_floor && /tmp/forward_floor
// (run from the repository root; -Wno-uninitialized: GCC 12 warns inside its own AVX-512
// headers, as in the project's flags). x86 with AVX-512F only (the kernel uses its intrinsics).
#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include <rlmpc/rl/ddpg.hpp>

#ifndef __AVX512F__
#error "forward_floor needs AVX-512F (-march=native on an AVX-512 machine)"
#endif

namespace {

using Net = rlmpc::DdpgActor<float, 10>;  // 10-128-1, ReLU, tanh output

__attribute__((noinline)) float library_forward(const Net& net, const Net::Input& x) { return net.forward(x)(0); }

// The same arithmetic as Mlp::forward with the weights in the library's layout: W1 (128 x 10,
// column-major), b1, W2 (1 x 128), b2. `first_layer_only` stops after the 128 pre-activations
// (summed, so that the compiler keeps them).
template <bool kFirstLayerOnly>
__attribute__((noinline)) float hand_forward(const Net& net, const Net::Input& x) {
  const float* p = net.parameter_data();
  float a[10];
  for (int j = 0; j < 10; ++j) a[j] = (x(j) - net.input_offset()(j)) * net.input_scale()(j);
  const float* bias = p + 1280;
  __m512 h0 = _mm512_loadu_ps(bias), h1 = _mm512_loadu_ps(bias + 16), h2 = _mm512_loadu_ps(bias + 32),
         h3 = _mm512_loadu_ps(bias + 48), h4 = _mm512_loadu_ps(bias + 64), h5 = _mm512_loadu_ps(bias + 80),
         h6 = _mm512_loadu_ps(bias + 96), h7 = _mm512_loadu_ps(bias + 112);
  for (int j = 0; j < 10; ++j) {
    const __m512 s = _mm512_set1_ps(a[j]);
    const float* w = p + 128 * j;
    h0 = _mm512_fmadd_ps(_mm512_loadu_ps(w), s, h0);
    h1 = _mm512_fmadd_ps(_mm512_loadu_ps(w + 16), s, h1);
    h2 = _mm512_fmadd_ps(_mm512_loadu_ps(w + 32), s, h2);
    h3 = _mm512_fmadd_ps(_mm512_loadu_ps(w + 48), s, h3);
    h4 = _mm512_fmadd_ps(_mm512_loadu_ps(w + 64), s, h4);
    h5 = _mm512_fmadd_ps(_mm512_loadu_ps(w + 80), s, h5);
    h6 = _mm512_fmadd_ps(_mm512_loadu_ps(w + 96), s, h6);
    h7 = _mm512_fmadd_ps(_mm512_loadu_ps(w + 112), s, h7);
  }
  if constexpr (kFirstLayerOnly) {
    const __m512 sum = _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(h0, h1), _mm512_add_ps(h2, h3)),
                                     _mm512_add_ps(_mm512_add_ps(h4, h5), _mm512_add_ps(h6, h7)));
    return _mm512_reduce_add_ps(sum);
  } else {
    const float* v = p + 1408;
    const __m512 zero = _mm512_setzero_ps();
    __m512 d0 = _mm512_mul_ps(_mm512_max_ps(h0, zero), _mm512_loadu_ps(v));
    __m512 d1 = _mm512_mul_ps(_mm512_max_ps(h1, zero), _mm512_loadu_ps(v + 16));
    d0 = _mm512_fmadd_ps(_mm512_max_ps(h2, zero), _mm512_loadu_ps(v + 32), d0);
    d1 = _mm512_fmadd_ps(_mm512_max_ps(h3, zero), _mm512_loadu_ps(v + 48), d1);
    d0 = _mm512_fmadd_ps(_mm512_max_ps(h4, zero), _mm512_loadu_ps(v + 64), d0);
    d1 = _mm512_fmadd_ps(_mm512_max_ps(h5, zero), _mm512_loadu_ps(v + 80), d1);
    d0 = _mm512_fmadd_ps(_mm512_max_ps(h6, zero), _mm512_loadu_ps(v + 96), d0);
    d1 = _mm512_fmadd_ps(_mm512_max_ps(h7, zero), _mm512_loadu_ps(v + 112), d1);
    const float z = _mm512_reduce_add_ps(_mm512_add_ps(d0, d1)) + v[128];
    return net.output_scale()(0) * rlmpc::Tanh::apply(z);
  }
}

// Mean ns per call of `f` in a latency chain over `calls` calls.
template <typename F>
double latency_ns(F&& f, Net::Input& x, int calls) {
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < calls; ++i) x(0) += 1e-6f * f(x);
  return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count() / calls;
}

}  // namespace

int main() {
  Net net;
  net.initialize(2, rlmpc::Initialization::PerActivation);
  net.weights<1>() *= 0.1f;  // outputs in the working range of tanh, as a trained network
  net.output_scale().setConstant(15.0f);
  Net::Input x;
  x << 0.1f, 0.02f, -0.1f, 0.05f, 0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f;
  const float library = library_forward(net, x), hand = hand_forward<false>(net, x);
  std::printf("same output: library %.7g, hand kernel %.7g\n", library, hand);
  constexpr int kCalls = 1000000, kRounds = 7;
  double best_library = 1e30, best_hand = 1e30, best_first = 1e30;
  for (int round = 0; round < kRounds; ++round) {  // alternating, best of the rounds
    best_library = std::min(best_library, latency_ns([&](const Net::Input& s) { return library_forward(net, s); }, x, kCalls));
    best_hand = std::min(best_hand, latency_ns([&](const Net::Input& s) { return hand_forward<false>(net, s); }, x, kCalls));
    best_first = std::min(best_first, latency_ns([&](const Net::Input& s) { return hand_forward<true>(net, s); }, x, kCalls));
  }
  std::printf("latency per forward pass (best of %d rounds of %d calls):\n", kRounds, kCalls);
  std::printf("  library Mlp::forward        %6.1f ns\n", best_library);
  std::printf("  hand AVX-512 kernel         %6.1f ns\n", best_hand);
  std::printf("  hand kernel, layer 1 only   %6.1f ns\n", best_first);
  return 0;
}
