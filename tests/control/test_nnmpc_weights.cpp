// The shipped NNMPC weights (examples/weights/nnmpc_qube_float.{rlw,hpp}, trained by
// `train_nnmpc --full --ship`): they load, the compiled-in header holds the same network, files
// of another shape or precision are refused without touching the policy, and the trained
// network tracks sin(t) from x = 0 with J_ac within 2 % of the DRMPC it imitates (3 s closed
// loop on the linear and the nonlinear plant).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "../../examples/weights/nnmpc_qube_float.hpp"
#include "nnmpc_fixture.hpp"
#include "rlmpc/control/nnmpc.hpp"
#include "rlmpc/eval/closed_loop.hpp"
#include "rlmpc/eval/plant.hpp"
#include "rlmpc/nn/weight_file.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {
namespace {

const std::string kShipped =
    (std::filesystem::path(RLMPC_TEST_DATA_DIR) / ".." / ".." / "examples" / "weights" / "nnmpc_qube_float.rlw").string();

std::string temp_path(const char* name) { return (std::filesystem::temp_directory_path() / name).string(); }

TEST(NnmpcWeights, ShippedFileLoadsAndMatchesTheExportedHeader) {
  QubeNnmpc policy;
  ASSERT_NO_THROW(policy.load(kShipped));
  ASSERT_TRUE(policy.ready());
  NnmpcNetwork compiled;
  static_assert(std::is_same_v<nnmpc_qube_float_weights::Network, NnmpcNetwork>);
  nnmpc_qube_float_weights::load(compiled);
  EXPECT_TRUE(compiled == policy.network());
  EXPECT_EQ(policy.network().output_scale()(0), 12.0f);  // the paper's 12 V bound
}

TEST(NnmpcWeights, MismatchedFilesAreRefusedAndThePolicyIsUnchanged) {
  using Narrow = Mlp<float, Dense<10, 64, ReLU>, Dense<64, 1, Tanh>>;
  using DoubleNet = NnmpcNetwork::Rebind<double>;
  Narrow narrow;
  narrow.initialize(1);
  DoubleNet wide_double;
  wide_double.initialize(1);
  const std::string narrow_path = temp_path("rlmpc_nnmpc_narrow.rlw");
  const std::string double_path = temp_path("rlmpc_nnmpc_double.rlw");
  save_weights(narrow, narrow_path);
  save_weights(wide_double, double_path);

  QubeNnmpc fresh;
  EXPECT_THROW(fresh.load(narrow_path), std::runtime_error);
  EXPECT_THROW(fresh.load(double_path), std::runtime_error);
  EXPECT_THROW(fresh.load(temp_path("rlmpc_nnmpc_does_not_exist.rlw")), std::runtime_error);
  EXPECT_FALSE(fresh.ready());

  QubeNnmpc loaded;
  loaded.load(kShipped);
  const NnmpcNetwork before = loaded.network();
  EXPECT_THROW(loaded.load(narrow_path), std::runtime_error);
  EXPECT_TRUE(loaded.ready());
  EXPECT_TRUE(loaded.network() == before);
  std::remove(narrow_path.c_str());
  std::remove(double_path.c_str());
}

TEST(NnmpcWeights, TrainedNetworkTracksSinLikeTheDrmpc) {
  QubeNnmpc nnmpc;
  nnmpc.load(kShipped);
  auto drmpc = test::paper_drmpc();
  ClosedLoopSettings<double> loop;
  loop.steps = 300;
  loop.cost_window_end = 3.0;
  ClosedLoopSimulator<4, 1> simulator(loop);
  const auto model = test::nnmpc_plant_model();
  const RungeKuttaPlant<QubeServo2<double>> nonlinear(QubeServo2<double>{}, 0.01, 10);
  const SineReference<double> sine{1.0, 1.0, 0.0, 0.0};
  const Eigen::Vector4d x0 = Eigen::Vector4d::Zero();
  for (int plant = 0; plant < 2; ++plant) {
    const auto expert = plant == 0 ? simulator.run(model, *drmpc, sine, x0) : simulator.run(nonlinear, *drmpc, sine, x0);
    const auto learned = plant == 0 ? simulator.run(model, nnmpc, sine, x0) : simulator.run(nonlinear, nnmpc, sine, x0);
    ASSERT_EQ(learned.failed_steps, 0);
    ASSERT_GT(expert.average_cost, 0.0);
    EXPECT_LE(std::abs(learned.average_cost - expert.average_cost), 0.02 * expert.average_cost)
        << (plant == 0 ? "linear" : "nonlinear") << ": NNMPC " << learned.average_cost << " DRMPC "
        << expert.average_cost;
    EXPECT_LE(learned.max_abs_input, 12.0);
  }
}

}  // namespace
}  // namespace rlmpc
