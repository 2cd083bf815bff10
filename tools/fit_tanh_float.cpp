// Fits the float Tanh of include/rlmpc/nn/activation.hpp and checks the header's float evaluation
// exhaustively (issue 20: a float tanh with fewer operations and a shorter dependency chain).
//   g++ -O2 -std=c++20 -march=native -Iinclude -isystem /usr/include/eigen3 tools/fit_tanh_float.cpp -o /tmp/fit_tanh_float
//   /tmp/fit_tanh_float fit <deg P> <deg Q> <clamp>   # tanh(x) ~ x P(x^2) / Q(x^2) on [0, clamp], Q(0) = 1
//   /tmp/fit_tanh_float check                         # the header's Tanh::apply<float>, every float
// (from the repository root; the float Tanh's coefficients: fit 4 4 9.) Build it twice for the
// check: as above g++ contracts a * b + c into fused multiply-adds (its default, as in the
// project's build), with -ffp-contract=off it does not; the bound must hold for both.
//
// fit: an iterated weighted least-squares fit in long double (Sanathanan-Koerner: the linear
// residual x P - tanh Q divided by the previous iterate's Q, so that it approximates the error of
// x P / Q; Lawson: the weights multiplied by the absolute error at each point, which drives the
// fit towards the minimax one) on 30000 points of [0, clamp]. It prints the coefficients (long
// double, then rounded to float), the long-double maximum error, and the maximum error of the
// float-rounded coefficients evaluated in float with fused multiply-adds over every float of
// [2^-12, clamp] (below 2^-12 tanh(x) = x to float precision).
//
// check: the header's Tanh::apply<float> on every non-negative float (0 through denormals to
// FLT_MAX and infinity) against double std::tanh: the maximum absolute error and where it is,
// odd symmetry, |y| <= 1, NaN, and monotonicity: how often and by how much y decreases from one
// float to the next (rounding: a rational evaluated in float is not monotone at the ulp level).
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include <Eigen/Dense>

#include "rlmpc/nn/activation.hpp"

namespace {
using LD = long double;
using MatrixL = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
using VectorL = Eigen::Matrix<LD, Eigen::Dynamic, 1>;

LD horner(const VectorL& c, LD t) {
  LD s = 0;
  for (int k = static_cast<int>(c.size()) - 1; k >= 0; --k) s = s * t + c(k);
  return s;
}

// x P(t) / Q(t) in float with float coefficients, Horner with fused multiply-adds.
float eval_float(const std::vector<float>& p, const std::vector<float>& q, float x) {
  const float t = x * x;
  float n = p.back();
  for (int k = static_cast<int>(p.size()) - 2; k >= 0; --k) n = std::fma(n, t, p[k]);
  float d = q.back();
  for (int k = static_cast<int>(q.size()) - 2; k >= 0; --k) d = std::fma(d, t, q[k]);
  return x * n / d;
}

// One iterated weighted least-squares fit (see the top of the file) of the unknowns
// u = (p_0..p_m, q_1..q_n) whose entry in `fixed` is NaN; the others keep their fixed values.
// Returns the best iterate's unknowns and sets `error` to its maximum error on the points.
VectorL fit_once(int m, int n, const VectorL& x, const VectorL& f, const VectorL& fixed, int iterations, LD& error) {
  const int points = static_cast<int>(x.size());
  const int unknowns = m + 1 + n;
  VectorL w = VectorL::Ones(points), qprev = VectorL::Ones(points), best = fixed;
  std::vector<int> free_index;
  for (int k = 0; k < unknowns; ++k) {
    if (std::isnan(fixed(k))) free_index.push_back(k);
  }
  error = 1e30L;
  VectorL u = fixed;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    // Rows: (x P(t) - f Q(t)) / Q_prev(t), scaled by sqrt(w); the fixed terms go to the right side.
    MatrixL a(points, static_cast<int>(free_index.size()));
    VectorL b(points);
    for (int i = 0; i < points; ++i) {
      const LD t = x(i) * x(i);
      const LD s = std::sqrt(w(i)) / qprev(i);
      VectorL row(unknowns);
      LD tk = 1;
      for (int k = 0; k <= m; ++k, tk *= t) row(k) = s * x(i) * tk;
      tk = t;
      for (int k = 1; k <= n; ++k, tk *= t) row(m + k) = -s * f(i) * tk;
      b(i) = s * f(i);
      for (int k = 0; k < unknowns; ++k) {
        if (!std::isnan(fixed(k))) b(i) -= row(k) * fixed(k);
      }
      for (std::size_t j = 0; j < free_index.size(); ++j) a(i, static_cast<int>(j)) = row(free_index[j]);
    }
    if (!free_index.empty()) {
      const VectorL sol = a.colPivHouseholderQr().solve(b);
      for (std::size_t j = 0; j < free_index.size(); ++j) u(free_index[j]) = sol(static_cast<int>(j));
    }
    VectorL q(n + 1);
    q(0) = 1;
    q.tail(n) = u.tail(n);
    const VectorL p = u.head(m + 1);
    LD worst = 0;
    VectorL e(points);
    for (int i = 0; i < points; ++i) {
      const LD t = x(i) * x(i);
      qprev(i) = horner(q, t);
      e(i) = std::abs(x(i) * horner(p, t) / qprev(i) - f(i));
      worst = std::max(worst, e(i));
    }
    if (worst < error) {
      error = worst;
      best = u;
    }
    if (iteration >= 20) {  // Sanathanan-Koerner first, then Lawson's reweighting
      for (int i = 0; i < points; ++i) w(i) *= e(i) + 1e-30L;
      w /= w.sum() / points;
    }
  }
  return best;
}

// The full fit, then the coefficients rounded to float one at a time (p_0 first, to 1 exactly:
// tanh'(0) = 1 and the relative accuracy of small arguments), the free ones refitted after each
// rounding (a float coefficient set is not the rounding of the long-double optimum: these fits
// are ill-conditioned, and rounding all at once costs several times the fitted error).
int fit(int m, int n, LD clamp) {
  constexpr int kPoints = 12000;
  VectorL x(kPoints), f(kPoints);
  for (int i = 0; i < kPoints; ++i) {
    // Denser near the clamp, where tanh bends last and the error of a rational grows.
    const LD u = (i + 0.5L) / kPoints;
    x(i) = clamp * std::sin(u * 1.57079632679489661923L);
    f(i) = std::tanh(x(i));
  }
  const int unknowns = m + 1 + n;
  VectorL fixed = VectorL::Constant(unknowns, std::numeric_limits<LD>::quiet_NaN());
  LD error = 0;
  const VectorL full = fit_once(m, n, x, f, fixed, 300, error);
  std::printf("deg P %d, deg Q %d, clamp %.9Lg: long-double maximum error %.3Le\n", m, n, clamp, error);
  fixed(0) = 1;
  VectorL u = full;
  for (int k = 1; k <= unknowns; ++k) {
    u = fit_once(m, n, x, f, fixed, k == unknowns ? 1 : 150, error);
    if (k < unknowns) fixed(k) = static_cast<float>(u(k));
  }
  std::printf("float coefficients (rounded one by one, refitted): long-double maximum error %.3Le\n", error);
  std::vector<float> pf, qf{1.0f};
  for (int k = 0; k <= m; ++k) pf.push_back(static_cast<float>(u(k)));
  for (int k = 1; k <= n; ++k) qf.push_back(static_cast<float>(u(m + k)));
  for (int k = 0; k <= m; ++k) std::printf("  p%d = %.9gf\n", k, pf[k]);
  for (int k = 0; k <= n; ++k) std::printf("  q%d = %.9gf\n", k, qf[k]);
  double worst = 0, at = 0, top = 0;
  const float cf = static_cast<float>(clamp);
  for (float v = 0x1p-12f; v <= cf; v = std::nextafter(v, 2 * cf)) {
    const double e = std::abs(static_cast<double>(eval_float(pf, qf, v)) - std::tanh(static_cast<double>(v)));
    if (e > worst) {
      worst = e;
      at = v;
    }
  }
  top = eval_float(pf, qf, cf);
  std::printf("float evaluation (Horner, fma), every float of [2^-12, %.9g]: maximum error %.3e at %.9g; "
              "value at the clamp %.9g (1 - it = %.3e); 1 - tanh(clamp) = %.3e\n",
              cf, worst, at, top, 1.0 - top, 1.0 - std::tanh(static_cast<double>(cf)));
  return 0;
}

int check() {
  double worst = 0, at = 0, worst_small_relative = 0;
  float previous = -1;
  long long decreases = 0, over_one = 0, asymmetric = 0;
  double largest_drop = 0, first_over_one = 0;
  for (std::uint64_t bits = 0; bits <= 0x7f800000u; ++bits) {
    const float x = std::bit_cast<float>(static_cast<std::uint32_t>(bits));
    const float y = rlmpc::Tanh::apply(x);
    const double e = std::abs(static_cast<double>(y) - std::tanh(static_cast<double>(x)));
    if (e > worst) {
      worst = e;
      at = x;
    }
    if (x > 0 && x < 1e-3f) {
      worst_small_relative = std::max(worst_small_relative, std::abs(y / std::tanh(static_cast<double>(x)) - 1));
    }
    decreases += y < previous;
    largest_drop = std::max(largest_drop, static_cast<double>(previous) - y);
    if (std::abs(y) > 1.0f && over_one++ == 0) first_over_one = x;
    asymmetric += rlmpc::Tanh::apply(-x) != -y;
    previous = y;
  }
  const bool nan = std::isnan(rlmpc::Tanh::apply(std::numeric_limits<float>::quiet_NaN())) &&
                   std::isnan(rlmpc::Tanh::apply(-std::numeric_limits<float>::quiet_NaN()));
  std::printf("Tanh::apply<float>, every float of [0, inf]: maximum absolute error %.3e at %.9g; maximum relative "
              "error below 1e-3 %.3e; decreases %lld (largest %.3e), |y| > 1: %lld (first at %.9g), odd-symmetry failures %lld, NaN propagates: %s; "
              "apply(inf) = %.9g\n",
              worst, at, worst_small_relative, decreases, largest_drop, over_one, first_over_one, asymmetric, nan ? "yes" : "NO",
              rlmpc::Tanh::apply(std::numeric_limits<float>::infinity()));
  // Not monotone at the ulp level (neither was the session-13 form): reported, not required.
  return worst < 4e-7 && over_one == 0 && asymmetric == 0 && nan ? 0 : 1;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc == 5 && std::strcmp(argv[1], "fit") == 0) {
    return fit(std::atoi(argv[2]), std::atoi(argv[3]), std::strtold(argv[4], nullptr));
  }
  if (argc == 2 && std::strcmp(argv[1], "check") == 0) return check();
  std::fprintf(stderr, "usage: %s fit <deg P> <deg Q> <clamp> | check\n", argv[0]);
  return 2;
}
