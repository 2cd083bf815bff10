// Activation functions of the fixed-size MLP (paper, "Neural Network Approximated MPC": ReLU
// hidden layer, tanh output). Each activation is a tag type with static functions, so a layer
// names it as a template argument and the compiler inlines and vectorizes it:
//   template <class S> static S apply(S x);                  y = f(x)
//   template <class S> static S derivative_from_output(S y); f'(x) written in terms of y = f(x)
// plus kCode (stored in weight files) and kName (used in exported headers and messages).
//
// Tanh is a rational minimax-style approximation, not std::tanh: glibc's tanhf costs about 44 ns
// while this costs a few ns and vectorizes. Measured maximum absolute error against std::tanh
// over the whole real line (tests/nn/test_activation.cpp checks these bounds):
//   float  <= 4e-7   (a few ulp of 1; float rounding dominates; measured on every float: 2.98e-7
//                     contracted to fused multiply-adds, 3.39e-7 with -ffp-contract=off)
//   double <= 1e-8   (the approximation error itself)
// NaN propagates. TanhExact calls std::tanh, for users who need the last bits in double.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

namespace rlmpc {

struct Identity {
  static constexpr std::uint32_t kCode = 0;
  static constexpr const char* kName = "Identity";
  template <class S>
  static S apply(S x) noexcept {
    return x;
  }
  template <class S>
  static S derivative_from_output(S /*y*/) noexcept {
    return S(1);
  }
};

struct ReLU {
  static constexpr std::uint32_t kCode = 1;
  static constexpr const char* kName = "ReLU";
  // max(x, 0) with NaN propagated (a NaN pre-activation must reach the output, where the
  // policies detect it), the semantics of std::max(x, 0) and of Eigen's vectorized cwiseMax.
  template <class S>
  static S apply(S x) noexcept {
    return x < S(0) ? S(0) : x;
  }
  // The subgradient at 0 is taken as 0 (y = 0 for every x <= 0).
  template <class S>
  static S derivative_from_output(S y) noexcept {
    return y > S(0) ? S(1) : S(0);
  }
};

// tanh(x) ~ x P(x^2) / Q(x^2).
// double: on |x| <= 10, deg P = 5, deg Q = 4, fitted to tanh by an iterated weighted
// least-squares (Sanathanan-Koerner + Lawson) fit in long double; beyond |x| = 10 the argument
// is clamped (1 - tanh(10) = 4e-9, inside the bound), the result clamped to [-1, 1].
// float: its own fit (tools/fit_tanh_float.cpp, which also checks this evaluation on every
// float): deg P = deg Q = 4 on |x| <= 9 (1 - tanh(9) = 3e-8, half an ulp below 1), float
// coefficients with P(0) = Q(0) = 1 (exact slope at 0). As many operations as the double form
// (17), but a shorter dependency chain: x^2, x^4, two multiply-adds, the division (x is folded
// into the numerator's terms while x^2 is computed; the double form's chain has one more
// multiply-add and a multiplication by x before its division). The result is clamped to
// [-1, 1]: rounding takes the rational one ulp above 1 on parts of [8.1, 9].
// The derivative uses the exact identity 1 - y^2; it differs from the derivative of the
// approximation (in exact arithmetic) by at most 3.2e-7 (float form) / 1.9e-8 (double form).
struct Tanh {
  static constexpr std::uint32_t kCode = 2;
  static constexpr const char* kName = "Tanh";
  template <class S>
  static S apply(S x) noexcept {
    if constexpr (std::is_same_v<S, float>) {
      return apply_float(x);
    } else {
      constexpr S kClamp = S(10);
      // Written with comparisons (not std::fmin) so that NaN stays NaN and the loop vectorizes.
      const S xc = x > kClamp ? kClamp : (x < -kClamp ? -kClamp : x);
      const S t = xc * xc;
      const S t2 = t * t;
      // Estrin-style grouping: shorter dependency chains than Horner for the latency path.
      const S p01 = S(0.999999981371904648705L) + S(0.13626925892861532495L) * t;
      const S p23 = S(0.00380238747747466710984L) + S(2.67067118038678554576e-05L) * t;
      const S p45 = S(2.75875327187103013597e-08L) + S(-1.01104841344371600196e-11L) * t;
      const S p = p01 + t2 * (p23 + t2 * p45);
      const S q01 = S(1) + S(0.469602516391999162183L) * t;
      const S q23 = S(0.0270033164562360970717L) + S(0.000382340348628826427599L) * t;
      const S q = q01 + t2 * (q23 + t2 * S(1.19817850333015256009e-06L));
      const S y = xc * p / q;
      return y > S(1) ? S(1) : (y < S(-1) ? S(-1) : y);
    }
  }
  template <class S>
  static S derivative_from_output(S y) noexcept {
    return S(1) - y * y;
  }

 private:
  static float apply_float(float x) noexcept {
    constexpr float kClamp = 9.0f;
    // Comparisons (not std::fmin): NaN stays NaN (scalar code: predicted branches; vectorized:
    // min and max).
    const float xc = x > kClamp ? kClamp : (x < -kClamp ? -kClamp : x);
    const float t = xc * xc;
    const float t2 = t * t;
    // N = x P(t) = (x + x p1 t) + x t^2 (p2 + p3 t + p4 t^2), Estrin-grouped: x p1 and x t^2
    // start as soon as their operands exist, so N is ready with Q. Each a * b + c is one fused
    // multiply-add where the compiler contracts (g++'s default on targets with FMA); the bound
    // holds either way (tools/fit_tanh_float.cpp checks both), and -ffp-contract=off builds
    // stay bit-identical across machines (embedded/cortex-m's strict builds).
    const float xp01 = xc * 0.133803144f * t + xc;
    const float p23 = 2.05960114e-05f * t + 0.00349475443f;
    const float n = xc * t2 * (1.33379423e-08f * t2 + p23) + xp01;
    const float q01 = 0.467136323f * t + 1.0f;
    const float q23 = 0.0003284298f * t + 0.0258737765f;
    const float q = t2 * (7.76941363e-07f * t2 + q23) + q01;
    const float y = n / q;
    return y > 1.0f ? 1.0f : (y < -1.0f ? -1.0f : y);
  }
};

struct TanhExact {
  static constexpr std::uint32_t kCode = 3;
  static constexpr const char* kName = "TanhExact";
  template <class S>
  static S apply(S x) noexcept {
    return std::tanh(x);
  }
  template <class S>
  static S derivative_from_output(S y) noexcept {
    return S(1) - y * y;
  }
};

// What a layer needs from an activation tag.
template <class A>
concept Activation = requires(float f, double d) {
  { A::template apply<float>(f) };
  { A::template derivative_from_output<double>(d) };
  { A::kCode };
  { A::kName };
};

}  // namespace rlmpc
