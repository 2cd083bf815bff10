// The shipped NNMPC weights (examples/weights/nnmpc_qube_float.{rlw,hpp}, trained by
// `train_nnmpc --full --ship`): they load, the compiled-in header holds the same network, files
// of another shape or precision are refused without touching the policy, and the trained
// network tracks sin(t) from x = 0 with J_ac within 2 % of the DRMPC it imitates (3 s closed
// loop on the linear and the nonlinear plant). Hostile*: a file with a NaN weight and a valid
// checksum, and a truncated file, are refused by Nnmpc::load naming the file and the layer, and
// the policy keeps its network.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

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


TEST(HostileNnmpcWeights, NaNWeightWithAValidChecksumIsRefusedAndThePolicyIsUnchanged) {
  QubeNnmpc policy;
  policy.load(kShipped);
  const NnmpcNetwork before = policy.network();
  std::vector<unsigned char> bytes = serialize_weights(before);
  // Layer 0 bias 5: after the header (24 + 12 L + 8), the affine stages (2 I + O) and W0.
  const std::size_t at = 24 + 12 * 2 + 8 + 4 * (2 * 10 + 1 + NnmpcNetwork::Layer<0>::kWeightCount + 5);
  const auto nan = std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN());
  for (int i = 0; i < 4; ++i) bytes[at + i] = static_cast<unsigned char>(nan >> (8 * i));
  const std::uint32_t crc = detail::crc32(bytes.data(), bytes.size() - 4);
  for (int i = 0; i < 4; ++i) bytes[bytes.size() - 4 + i] = static_cast<unsigned char>(crc >> (8 * i));
  const std::string path = temp_path("rlmpc_nnmpc_nan_weight.rlw");
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  try {
    policy.load(path);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": layer 0 bias 5 is NaN"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(policy.ready());
  EXPECT_TRUE(policy.network() == before);
  // Truncated: refused the same way.
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(bytes.data()), 3000);
  }
  QubeNnmpc fresh;
  try {
    fresh.load(path);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated: 3000 bytes, expected 6292"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fresh.ready());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace rlmpc
