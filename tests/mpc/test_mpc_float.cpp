// The float instantiation of the MPC: same first move as the double one to float accuracy.
// A separate executable so that the float instantiation compiles in parallel.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "qube_fixture.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

using test::kN;
using test::PaperMpc;
static_assert(Policy<Mpc<4, 1, kN, float, 1>>);

TEST(Mpc, FloatControllerTracksTheDoubleOne) {
  const auto model = test::qube_discrete_model();
  auto d = std::make_unique<PaperMpc>(model, qube_paper_mpc_settings<double>());
  auto f = std::make_unique<Mpc<4, 1, kN, float, 1>>(model.cast<float>(),
                                                      qube_paper_mpc_settings<float>());
  Eigen::Vector4d x(0.3, 0.02, -0.5, 0.1);
  PaperMpc::ReferenceWindow w;
  fill_horizon_window(SineReference<double>{}, 0.5, 0.01, w);
  const auto a = d->step(x, w);
  const auto b = f->step(x.cast<float>(), w.cast<float>());
  ASSERT_EQ(b.status, MpcStatus::Optimal);
  EXPECT_NEAR(a.u(0), b.u(0), 1e-3 * (1 + std::abs(a.u(0))));
}

}  // namespace
}  // namespace rlmpc
