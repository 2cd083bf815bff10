// The allocation proofs are only as good as their counter: every way the library or a test could
// reach the heap must move the count (tests/support/allocation_counter.hpp), in every build
// (g++ -O2 and -O3, clang with the sanitizers).
#include "support/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdlib>
#include <memory>
#include <vector>

namespace rlmpc {
namespace {

TEST(AllocationCounter, SeesEveryWayToTheHeap) {
  const auto counted = [](auto&& allocate_and_release) {
    const test::ScopedNoAllocation guard;
    allocate_and_release();
    return guard.allocations();
  };
  // Eigen's own allocator, inlined here (a Dynamic vector, a resize that keeps the values).
  EXPECT_GE(counted([] {
              Eigen::VectorXd v = Eigen::VectorXd::Ones(100);
              v.conservativeResize(300);
              EXPECT_EQ(v(0), 1.0);
            }),
            2u);
  EXPECT_GE(counted([] { EXPECT_EQ(*std::make_unique<int>(3), 3); }), 1u);
  EXPECT_GE(counted([] {
              std::vector<double> v(64, 2.0);
              EXPECT_EQ(v[63], 2.0);
            }),
            1u);
  EXPECT_GE(counted([] {
              auto* p = static_cast<volatile char*>(std::malloc(7));
              p[0] = 1;
              std::free(const_cast<char*>(p));
            }),
            1u);
  EXPECT_GE(counted([] {
              auto* p = static_cast<volatile char*>(std::calloc(3, 8));
              p = static_cast<volatile char*>(std::realloc(const_cast<char*>(p), 64));
              p[0] = 1;
              std::free(const_cast<char*>(p));
            }),
            2u);
  EXPECT_GE(counted([] {
              auto* p = static_cast<volatile char*>(std::aligned_alloc(64, 128));
              p[0] = 1;
              std::free(const_cast<char*>(p));
              void* q = nullptr;
              ASSERT_EQ(posix_memalign(&q, 64, 128), 0);
              static_cast<volatile char*>(q)[0] = 1;
              std::free(q);
            }),
            2u);
  // And a scope without heap use counts nothing.
  EXPECT_EQ(counted([] {
              Eigen::Matrix<double, 8, 8> m = Eigen::Matrix<double, 8, 8>::Identity();
              EXPECT_EQ(m.trace(), 8.0);
            }),
            0u);
}

}  // namespace
}  // namespace rlmpc
