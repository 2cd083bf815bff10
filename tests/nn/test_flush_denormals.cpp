// ScopedFlushDenormals: subnormal results become 0 inside the scope, the caller's mode comes back
// exactly on exit (nested scopes included), and a disabled scope changes nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rlmpc/nn/flush_denormals.hpp"

namespace rlmpc {
namespace {

// Half the smallest normal float: subnormal unless the unit flushes it. volatile keeps the
// compiler from folding the product at compile time (which ignores the run-time mode).
float half_of_smallest_normal() {
  volatile float smallest = std::numeric_limits<float>::min();
  volatile float half = 0.5f;
  return smallest * half;
}

TEST(ScopedFlushDenormals, FlushesSubnormalResultsOnlyInsideTheScope) {
  ASSERT_FALSE(ScopedFlushDenormals::active()) << "the test process must start with IEEE subnormals";
  EXPECT_EQ(std::fpclassify(half_of_smallest_normal()), FP_SUBNORMAL);
  {
    const ScopedFlushDenormals flush;
    if (!ScopedFlushDenormals::kSupported) GTEST_SKIP() << "no flush-to-zero control on this target";
    EXPECT_TRUE(ScopedFlushDenormals::active());
    EXPECT_EQ(half_of_smallest_normal(), 0.0f);
  }
  EXPECT_FALSE(ScopedFlushDenormals::active());
  EXPECT_EQ(std::fpclassify(half_of_smallest_normal()), FP_SUBNORMAL);
}

TEST(ScopedFlushDenormals, NestedScopesRestoreTheEnclosingMode) {
  if (!ScopedFlushDenormals::kSupported) GTEST_SKIP() << "no flush-to-zero control on this target";
  {
    const ScopedFlushDenormals outer;
    {
      const ScopedFlushDenormals inner;
      EXPECT_TRUE(ScopedFlushDenormals::active());
    }
    // The inner scope restores "flushing", not the process default.
    EXPECT_TRUE(ScopedFlushDenormals::active());
    EXPECT_EQ(half_of_smallest_normal(), 0.0f);
  }
  EXPECT_FALSE(ScopedFlushDenormals::active());
}

TEST(ScopedFlushDenormals, DisabledScopeChangesNothing) {
  {
    const ScopedFlushDenormals off(false);
    EXPECT_FALSE(ScopedFlushDenormals::active());
    EXPECT_EQ(std::fpclassify(half_of_smallest_normal()), FP_SUBNORMAL);
  }
  if (!ScopedFlushDenormals::kSupported) return;
  const ScopedFlushDenormals on;
  {
    // Disabled inside an active scope: leaves the active mode alone on exit too.
    const ScopedFlushDenormals off(false);
    EXPECT_TRUE(ScopedFlushDenormals::active());
  }
  EXPECT_TRUE(ScopedFlushDenormals::active());
}

}  // namespace
}  // namespace rlmpc
