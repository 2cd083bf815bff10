// Proves that Nnmpc::act and act_from_points allocate nothing (every call of the C allocator
// counted: tests/support/allocation_counter.hpp).

#include "support/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "nnmpc_fixture.hpp"
#include "rlmpc/control/nnmpc.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

TEST(NnmpcAllocation, ActAllocatesNothing) {
  QubeNnmpc policy(test::random_nnmpc_network());
  QubeNnmpc unready;
  const SineReference<double> sine{1.0, 2.0, 0.0, 0.0};
  QubeNnmpc::ReferenceWindow w;
  QubeNnmpc::State x(0.1, 0.02, -0.3, 0.4);
  QubeNnmpc::Points points = QubeNnmpc::Points::Constant(0.3);
  double sum = 0;
  test::ScopedNoAllocation guard;
  for (int k = 0; k < 200; ++k) {
    fill_horizon_window(sine, 0.01 * k, 0.01, w);
    sum += policy.act(x, w).u(0);
    sum += policy.act_from_points(x, points).u(0);
    x(0) = 0.5 * std::sin(0.1 * k);
  }
  x(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(policy.act(x, w).status, PolicyStatus::InvalidInput);
  EXPECT_EQ(unready.act(x, w).status, PolicyStatus::NotReady);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace rlmpc
