// RandomEngine: reproducibility, unbiased bounded integers (chi-square) and normal moments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "rlmpc/rl/random.hpp"

namespace rlmpc {
namespace {

TEST(RandomEngine, SameSeedSameSequenceOtherSeedOtherSequence) {
  RandomEngine a(42), b(42), c(43);
  int differing = 0;
  for (int i = 0; i < 100; ++i) {
    const auto x = a();
    EXPECT_EQ(x, b());
    if (x != c()) ++differing;
  }
  EXPECT_GT(differing, 95);
}

TEST(RandomEngine, ReseedRestartsTheSequence) {
  RandomEngine a(7);
  const auto first = a();
  const double n = a.normal();  // leaves a spare normal behind
  (void)n;
  a.seed(7);
  EXPECT_EQ(a(), first);
}

TEST(RandomEngine, BelowIsUniformByChiSquare) {
  // 7 bins: 2^64 is not a multiple of 7, so a plain modulo would be biased (negligibly here,
  // but the rejection path is exercised). chi-square with 6 degrees of freedom: the 0.999
  // quantile is 22.46.
  RandomEngine rng(2024);
  constexpr int kBins = 7;
  constexpr int kDraws = 70000;
  std::vector<int> counts(kBins, 0);
  for (int i = 0; i < kDraws; ++i) {
    const auto k = rng.below(kBins);
    ASSERT_LT(k, static_cast<std::uint64_t>(kBins));
    ++counts[static_cast<std::size_t>(k)];
  }
  const double expected = static_cast<double>(kDraws) / kBins;
  double chi2 = 0;
  for (const int c : counts) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 22.46);
  EXPECT_EQ(rng.below(1), 0u);
  EXPECT_EQ(rng.below(0), 0u);
}

TEST(RandomEngine, BelowHandlesBoundsNearTwoToThe64) {
  // bound = 2^63 + 1: almost half of all draws are rejected; the result must stay below it.
  RandomEngine rng(5);
  const std::uint64_t bound = (std::uint64_t{1} << 63) + 1;
  for (int i = 0; i < 1000; ++i) EXPECT_LT(rng.below(bound), bound);
}

// The specification of below(): rejection of the incomplete last block, then x % bound.
std::uint64_t reference_below(RandomEngine& rng, std::uint64_t bound) {
  if (bound == 0) return 0;
  const std::uint64_t rejected = (0 - bound) % bound;
  std::uint64_t x = rng();
  while (x > RandomEngine::max() - rejected) x = rng();
  return x % bound;
}

TEST(RandomEngine, BelowAndUniformBelowMatchTheDivisionBasedDefinition) {
  // below() and UniformBelow reduce with a precomputed reciprocal instead of x % bound.
  const std::uint64_t max = RandomEngine::max();
  std::vector<std::uint64_t> bounds = {0, 1, 2, 3, 7, 10, 100000, std::uint64_t{1} << 32, (std::uint64_t{1} << 32) + 1,
                                       std::uint64_t{1} << 63, (std::uint64_t{1} << 63) + 1, max - 1, max};
  RandomEngine pick(77);
  for (int i = 0; i < 200; ++i) bounds.push_back(pick() >> (pick() % 64));
  for (const std::uint64_t bound : bounds) {
    RandomEngine reference(bound + 1), single(bound + 1), many(bound + 1);
    const UniformBelow draw(bound);
    for (int i = 0; i < 500; ++i) {
      const std::uint64_t expected = reference_below(reference, bound);
      ASSERT_EQ(single.below(bound), expected) << "bound " << bound << " draw " << i;
      ASSERT_EQ(draw(many), expected) << "bound " << bound << " draw " << i;
    }
  }
}

TEST(RandomEngine, UniformAndNormalMoments) {
  RandomEngine rng(99);
  constexpr int kDraws = 200000;
  double su = 0, sn = 0, sn2 = 0, sn4 = 0;
  double umin = 1, umax = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double u = rng.uniform();
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    su += u;
    const double z = rng.normal();
    sn += z;
    sn2 += z * z;
    sn4 += z * z * z * z;
  }
  EXPECT_GE(umin, 0.0);
  EXPECT_LT(umax, 1.0);
  // Five standard errors of each estimator: sd(U) = 1/sqrt(12), sd(Z^2) = sqrt(2), sd(Z^4) = sqrt(96).
  const double n = kDraws;
  EXPECT_NEAR(su / n, 0.5, 5.0 / std::sqrt(12.0 * n));
  EXPECT_NEAR(sn / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(sn2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sn4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));  // normal kurtosis, not just variance
}

}  // namespace
}  // namespace rlmpc
