// A small, seeded, platform-independent random number generator for the RL module: replay
// sampling, exploration noise and TD3's target policy smoothing (paper: "RLMPC Design",
// Algorithm 1, a_t = mu(s_t) + N). The standard library's distributions are implementation
// defined, so a run would not reproduce across compilers; these are fully specified here.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace rlmpc {

// xoshiro256++ (Blackman and Vigna, 2018), seeded through SplitMix64 so that any 64-bit seed,
// including 0, gives a well-mixed state. Satisfies std::uniform_random_bit_generator.
// Allocation-free, noexcept, 32 bytes of state.
class RandomEngine {
 public:
  using result_type = std::uint64_t;

  explicit RandomEngine(std::uint64_t seed = 0) noexcept { this->seed(seed); }

  void seed(std::uint64_t seed) noexcept {
    std::uint64_t s = seed;
    for (auto& word : state_) word = split_mix64(s);
    has_spare_normal_ = false;
  }

  [[nodiscard]] static constexpr result_type min() noexcept { return 0; }
  [[nodiscard]] static constexpr result_type max() noexcept {
    return std::numeric_limits<result_type>::max();
  }

  result_type operator()() noexcept {
    const std::uint64_t result = rotl(state_[0] + state_[3], 23) + state_[0];
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  // Uniform integer in [0, bound) without modulo bias: draws falling into the incomplete last
  // block of 2^64 mod bound values are rejected (probability < bound / 2^64). Returns 0 for
  // bound == 0. Many draws with one bound: UniformBelow below, the same values faster.
  std::uint64_t below(std::uint64_t bound) noexcept;

  // Uniform in [0, 1) with 53 (double) random bits.
  double uniform() noexcept { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }

  // Standard normal N(0, 1) by the Box-Muller transform; the second value of each pair is kept
  // for the next call.
  double normal() noexcept {
    if (has_spare_normal_) {
      has_spare_normal_ = false;
      return spare_normal_;
    }
    const double u1 = 1.0 - uniform();  // in (0, 1]: log is finite
    const double u2 = uniform();
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 2.0 * std::numbers::pi * u2;
    spare_normal_ = radius * std::sin(angle);
    has_spare_normal_ = true;
    return radius * std::cos(angle);
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
    return (x << k) | (x >> (64 - k));
  }
  static constexpr std::uint64_t split_mix64(std::uint64_t& s) noexcept {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

  std::uint64_t state_[4] = {};
  double spare_normal_ = 0.0;
  bool has_spare_normal_ = false;
};

// RandomEngine::below(bound) for one bound drawn from many times (the replay buffer's batch
// indices): the same values from the same engine state. The divisions by the bound (a 64-bit
// division costs 40-90 cycles on x86, 1.6 us for the 64 draws of a batch on the Xeon of
// docs/benchmarks.md) are done once here; each draw's x % bound is then a Barrett reduction:
// with m = floor((2^64 - 1) / bound) >= 2^64 / bound - 1, q = floor(x m / 2^64) is floor(x / bound)
// or one less, so r = x - q bound is x % bound or x % bound + bound (exact; one comparison).
class UniformBelow {
 public:
  explicit UniformBelow(std::uint64_t bound) noexcept
      : bound_(bound),
        // (2^64 - bound) % bound == 2^64 % bound values of the last, incomplete block are rejected.
        limit_(bound == 0 ? 0 : RandomEngine::max() - (0 - bound) % bound),
        reciprocal_(bound == 0 ? 0 : RandomEngine::max() / bound) {}

  std::uint64_t operator()(RandomEngine& rng) const noexcept {
    if (bound_ == 0) return 0;
    std::uint64_t x = rng();
    while (x > limit_) x = rng();
    const std::uint64_t r = x - high_product(x, reciprocal_) * bound_;
    return r >= bound_ ? r - bound_ : r;
  }

 private:
  // floor(a b / 2^64): one 64 x 64 -> 128-bit multiplication where the compiler has the type
  // (0.3 instead of 0.5 us per 64 draws measured), else from 32-bit halves.
  static constexpr std::uint64_t high_product(std::uint64_t a, std::uint64_t b) noexcept {
#if defined(__SIZEOF_INT128__)
    __extension__ using Wide = unsigned __int128;
    return static_cast<std::uint64_t>((static_cast<Wide>(a) * b) >> 64);
#else
    const std::uint64_t a_lo = a & 0xFFFFFFFFu, a_hi = a >> 32;
    const std::uint64_t b_lo = b & 0xFFFFFFFFu, b_hi = b >> 32;
    const std::uint64_t lo_lo = a_lo * b_lo, hi_lo = a_hi * b_lo, lo_hi = a_lo * b_hi, hi_hi = a_hi * b_hi;
    const std::uint64_t middle = (lo_lo >> 32) + (hi_lo & 0xFFFFFFFFu) + lo_hi;  // < 2^64
    return hi_hi + (hi_lo >> 32) + (middle >> 32);
#endif
  }

  std::uint64_t bound_;
  std::uint64_t limit_;
  std::uint64_t reciprocal_;
};

inline std::uint64_t RandomEngine::below(std::uint64_t bound) noexcept { return UniformBelow(bound)(*this); }

}  // namespace rlmpc
