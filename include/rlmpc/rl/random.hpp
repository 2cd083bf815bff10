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
  // bound == 0.
  std::uint64_t below(std::uint64_t bound) noexcept {
    if (bound == 0) return 0;
    // (2^64 - bound) % bound == 2^64 % bound, computed without overflow.
    const std::uint64_t rejected = (0 - bound) % bound;
    std::uint64_t x = (*this)();
    while (x > max() - rejected) x = (*this)();
    return x % bound;
  }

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

}  // namespace rlmpc
