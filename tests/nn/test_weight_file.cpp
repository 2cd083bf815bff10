// Weight files: exact round trip; every kind of bad file throws a clear error and leaves the
// network unchanged; CRC-32 against its published check value.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <unistd.h>

#include "rlmpc/detail/message.hpp"
#include "rlmpc/nn/weight_file.hpp"

namespace rlmpc {
namespace {

using Net = Mlp<float, Dense<10, 128, ReLU>, Dense<128, 1, Tanh>>;

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rlmpc_nn_" + std::to_string(::getpid()) + "_" + name)).string();
}

void write_bytes(const std::string& path, const std::vector<unsigned char>& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

template <typename N>
void seeded(N& net, std::uint64_t seed) {
  net.initialize(seed);
  net.input_offset().setConstant(0.25f);
  net.input_scale().setLinSpaced(0.5f, 2.0f);
  net.output_scale().setConstant(12.0f);
  net.parameters()(7) = -0.0f;
}

// Expects loading `bytes` into a network to throw a message containing `what`, and the network
// to stay bit-identical.
template <typename N = Net>
void expect_rejected(const std::vector<unsigned char>& bytes, const std::string& what) {
  const std::string path = temp_path("bad.bin");
  write_bytes(path, bytes);
  auto net = std::make_unique<N>();
  seeded(*net, 99);
  auto before = std::make_unique<N>(*net);
  try {
    load_weights(*net, path);
    ADD_FAILURE() << "no exception for " << what;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << "message names the file: " << e.what();
  }
  EXPECT_TRUE(*net == *before);
  std::filesystem::remove(path);
}

TEST(ErrorMessage, AppendsTextAndIntegersInOrder) {
  const std::string file = "w.rlw";
  EXPECT_EQ(detail::message(file, ": layer ", 2, " of ", std::size_t{3}, ", code ", -7L, std::string_view(" (x)")),
            "w.rlw: layer 2 of 3, code -7 (x)");
  EXPECT_EQ(detail::message(), "");
}

TEST(Crc32, PublishedCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(detail::crc32(reinterpret_cast<const unsigned char*>(s.data()), s.size()), 0xCBF43926u);
}

TEST(WeightFile, RoundTripIsExact) {
  auto net = std::make_unique<Net>();
  seeded(*net, 3);
  const std::string path = temp_path("roundtrip.bin");
  save_weights(*net, path);
  EXPECT_EQ(std::filesystem::file_size(path), detail::weight_file_size<Net>());
  auto loaded = std::make_unique<Net>();
  load_weights(*loaded, path);
  EXPECT_TRUE(*loaded == *net);
  EXPECT_TRUE(std::signbit(loaded->parameters()(7)));
  const Net::Input x = Net::Input::Constant(0.3f);
  EXPECT_EQ(loaded->forward(x)(0), net->forward(x)(0));
  std::filesystem::remove(path);

  Mlp<double, Dense<3, 4, TanhExact>, Dense<4, 2, Identity>> d;
  d.initialize(5, Initialization::Xavier);
  const auto bytes = serialize_weights(d);
  decltype(d) e;
  deserialize_weights(e, bytes);
  EXPECT_TRUE(e == d);
}

TEST(WeightFile, LayoutOfTheHeader) {
  Net net;
  seeded(net, 1);
  const auto b = serialize_weights(net);
  // docs/file-format.md: magic, version 1, scalar 1 (float32), 2 layers, reserved 0, then 10 128 1, 128 1 2.
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data()), 7), "RLMPCNN");
  auto u32 = [&](std::size_t at) { return b[at] | b[at + 1] << 8 | b[at + 2] << 16 | static_cast<std::uint32_t>(b[at + 3]) << 24; };
  EXPECT_EQ(u32(8), 1u);
  EXPECT_EQ(u32(12), 1u);
  EXPECT_EQ(u32(16), 2u);
  EXPECT_EQ(u32(20), 0u);
  EXPECT_EQ(u32(24), 10u);
  EXPECT_EQ(u32(28), 128u);
  EXPECT_EQ(u32(32), ReLU::kCode);
  EXPECT_EQ(u32(36), 128u);
  EXPECT_EQ(u32(40), 1u);
  EXPECT_EQ(u32(44), Tanh::kCode);
  EXPECT_EQ(u32(48), static_cast<std::uint32_t>(Net::kParameterCount));
  EXPECT_EQ(u32(52), 0u);
  EXPECT_EQ(u32(56), std::bit_cast<std::uint32_t>(0.25f));  // first input offset
}

class BadFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    auto net = std::make_unique<Net>();
    seeded(*net, 11);
    good = serialize_weights(*net);
  }
  std::vector<unsigned char> good;
};

TEST_F(BadFiles, MissingFile) {
  Net net;
  EXPECT_THROW(load_weights(net, temp_path("does_not_exist.bin")), std::runtime_error);
}

TEST_F(BadFiles, BadMagic) {
  auto b = good;
  b[0] = 'X';
  expect_rejected(b, "bad magic");
  expect_rejected(std::vector<unsigned char>{'h', 'i'}, "too short");
}

TEST_F(BadFiles, OtherVersion) {
  auto b = good;
  b[8] = 2;
  expect_rejected(b, "version 2");
}

TEST_F(BadFiles, OtherScalarType) {
  Mlp<double, Dense<10, 128, ReLU>, Dense<128, 1, Tanh>> d;
  d.initialize(1);
  expect_rejected(serialize_weights(d), "float64");
}

TEST_F(BadFiles, OtherShapes) {
  Mlp<float, Dense<10, 64, ReLU>, Dense<64, 1, Tanh>> narrower;
  narrower.initialize(1);
  expect_rejected(serialize_weights(narrower), "10-64-1 differs from 10-128-1");
  Mlp<float, Dense<10, 128, ReLU>, Dense<128, 128, ReLU>, Dense<128, 1, Tanh>> deeper;
  expect_rejected(serialize_weights(deeper), "3 layers");
  Mlp<float, Dense<10, 128, Tanh>, Dense<128, 1, Tanh>> other_activation;
  expect_rejected(serialize_weights(other_activation), "activation");
}

TEST_F(BadFiles, Truncated) {
  for (std::size_t size : {good.size() - 1, good.size() / 2, std::size_t{30}}) {
    expect_rejected(std::vector<unsigned char>(good.begin(), good.begin() + static_cast<long>(size)), "truncated");
  }
  auto longer = good;
  longer.push_back(0);
  expect_rejected(longer, "trailing data");
}

TEST_F(BadFiles, CorruptedPayloadOrChecksum) {
  for (std::size_t at : {std::size_t{60}, good.size() / 2, good.size() - 5, good.size() - 1}) {
    auto b = good;
    b[at] ^= 0x10;
    expect_rejected(b, "checksum");
  }
}

}  // namespace
}  // namespace rlmpc
