// Weight files: exact round trip; every kind of bad file throws a clear error and leaves the
// network unchanged; CRC-32 against its published check value. Hostile*: a write that fails
// part-way (file-size limit in a child process) keeps the old file, non-finite values are
// refused on save and on load with the layer named, oversized / endless / non-regular inputs
// are refused without being read.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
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


// ---- hostile inputs (issue 15) ----

std::vector<unsigned char> read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// A fresh empty folder for one test (removed by the caller).
std::filesystem::path fresh_folder(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("rlmpc_nn_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::size_t entries_in(const std::filesystem::path& dir) {
  return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()));
}

// Byte offset of parameter `index` in a serialized Net, and the CRC rewritten after a patch.
constexpr std::size_t parameter_offset(int index) {
  return 8 + 16 + 12 * Net::kLayerCount + 8 + sizeof(float) * (2 * Net::kInputs + Net::kOutputs + index);
}
void put_float(std::vector<unsigned char>& b, std::size_t at, float v) {
  const auto u = std::bit_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<unsigned char>(u >> (8 * i));
}
void rewrite_checksum(std::vector<unsigned char>& b) {
  const std::uint32_t crc = detail::crc32(b.data(), b.size() - 4);
  for (int i = 0; i < 4; ++i) b[b.size() - 4 + i] = static_cast<unsigned char>(crc >> (8 * i));
}

TEST(HostileWeightFile, GoodRoundTripIsBitForBitAndOverwritesAtomically) {
  const auto dir = fresh_folder("roundtrip");
  const std::string path = (dir / "net.rlw").string();
  auto a = std::make_unique<Net>();
  seeded(*a, 21);
  a->parameters()(3) = std::numeric_limits<float>::denorm_min();
  save_weights(*a, path);
  auto b = std::make_unique<Net>();
  seeded(*b, 22);
  save_weights(*b, path);  // over an existing file
  EXPECT_EQ(read_all(path), serialize_weights(*b));
  EXPECT_EQ(entries_in(dir), 1u) << "no temporary left";
  auto loaded = std::make_unique<Net>();
  load_weights(*loaded, path);
  EXPECT_EQ(std::memcmp(loaded->parameter_data(), b->parameter_data(), sizeof(float) * Net::kParameterCount), 0);
  EXPECT_EQ(std::memcmp(loaded->input_offset().data(), b->input_offset().data(), sizeof(float) * Net::kInputs), 0);
  EXPECT_EQ(std::memcmp(loaded->input_scale().data(), b->input_scale().data(), sizeof(float) * Net::kInputs), 0);
  EXPECT_EQ(std::memcmp(loaded->output_scale().data(), b->output_scale().data(), sizeof(float) * Net::kOutputs), 0);
  std::filesystem::remove_all(dir);
}

TEST(HostileWeightFile, WriteFailingPartWayKeepsTheOldFileAndLeavesNoTemporary) {
  const auto dir = fresh_folder("fsize");
  const std::string path = (dir / "net.rlw").string();
  auto good_net = std::make_unique<Net>();
  seeded(*good_net, 31);
  save_weights(*good_net, path);
  const std::vector<unsigned char> good = read_all(path);
  ASSERT_GT(good.size(), 2048u);
  auto other = std::make_unique<Net>();
  seeded(*other, 32);
  std::fflush(nullptr);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Exit codes: 0 threw naming the file, 1 did not throw, 2 threw without naming it, 3 setup failed.
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{2048, 2048};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(3);
    int code = 1;
    try {
      save_weights(*other, path);
    } catch (const std::runtime_error& e) {
      code = std::string(e.what()).find(path) != std::string::npos ? 0 : 2;
    }
    ::_exit(code);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died (signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0) << ")";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "0: threw naming the file, 1: no exception, 2: message without the path";
  EXPECT_EQ(read_all(path), good) << "the old file must be byte-identical";
  EXPECT_EQ(entries_in(dir), 1u) << "the temporary file must be removed";
  auto loaded = std::make_unique<Net>();
  load_weights(*loaded, path);
  EXPECT_TRUE(*loaded == *good_net);
  std::filesystem::remove_all(dir);
}

TEST(HostileWeightFile, SaveIntoAMissingFolderOrOverAFolderThrowsNamingThePath) {
  const auto dir = fresh_folder("missing");
  auto net = std::make_unique<Net>();
  seeded(*net, 1);
  const std::string missing = (dir / "no_such_folder" / "net.rlw").string();
  try {
    save_weights(*net, missing);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file or directory"), std::string::npos) << e.what();
  }
  try {
    save_weights(*net, dir.string());
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
  EXPECT_EQ(entries_in(dir), 0u);
  std::filesystem::remove_all(dir);
}

TEST(HostileWeightFile, NonFiniteValueWithAValidChecksumIsRefusedNamingTheLayer) {
  auto net = std::make_unique<Net>();
  seeded(*net, 41);
  const std::vector<unsigned char> good = serialize_weights(*net);
  struct Case {
    std::size_t at;
    float value;
    std::string what;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const int bias1 = Net::kLayerOffsets[1] + Net::Layer<1>::kWeightCount;
  const std::vector<Case> cases{
      {parameter_offset(Net::kLayerOffsets[1] + 5), nan, "layer 1 weight 5 (row 0, column 5) is NaN"},
      {parameter_offset(bias1), -inf, "layer 1 bias 0 is -Inf"},
      {parameter_offset(Net::kLayerOffsets[0] + 128 * 3 + 7), inf, "layer 0 weight 391 (row 7, column 3) is +Inf"},
      {parameter_offset(Net::Layer<0>::kWeightCount + 3), nan, "layer 0 bias 3 is NaN"},
      {parameter_offset(0) - 4 * (2 * Net::kInputs + 1) + 4 * 2, nan, "input offset 2 is NaN"},
      {parameter_offset(0) - 4 * (Net::kInputs + 1) + 4 * 4, 0.0f, "input scale 4 is 0"},
      {parameter_offset(0) - 4 * (Net::kInputs + 1), -1.0f, "input scale 0 is negative"},
      {parameter_offset(0) - 4, inf, "output scale 0 is +Inf"},
  };
  for (const Case& c : cases) {
    auto b = good;
    put_float(b, c.at, c.value);
    rewrite_checksum(b);
    expect_rejected(b, c.what);
  }
}

TEST(HostileWeightFile, NonFiniteNetworkIsNotSavedAndTheOldFileIsKept) {
  const auto dir = fresh_folder("nan_save");
  const std::string path = (dir / "net.rlw").string();
  auto net = std::make_unique<Net>();
  seeded(*net, 51);
  save_weights(*net, path);
  const auto good = read_all(path);
  net->bias<1>()(0) = std::numeric_limits<float>::quiet_NaN();
  try {
    save_weights(*net, path);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("layer 1 bias 0 is NaN"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)serialize_weights(*net), std::runtime_error);
  EXPECT_EQ(read_all(path), good);
  EXPECT_EQ(entries_in(dir), 1u);
  std::filesystem::remove_all(dir);
}

TEST(HostileWeightFile, SparseThreeGiBFileIsRefusedWithoutReadingIt) {
  const auto dir = fresh_folder("sparse");
  const std::string path = (dir / "huge.rlw").string();
  auto net = std::make_unique<Net>();
  seeded(*net, 61);
  save_weights(*net, path);
  const std::uintmax_t huge = std::uintmax_t{3} << 30;
  std::filesystem::resize_file(path, huge);
  auto target = std::make_unique<Net>();
  seeded(*target, 62);
  const auto before = std::make_unique<Net>(*target);
  try {
    load_weights(*target, path);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(detail::message("trailing data: ", huge, " bytes, expected ",
                                                         detail::weight_file_size<Net>())),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(*target == *before);
  // The header is checked before the size: the same file with another version says so.
  {
    std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(8);
    f.put(2);
  }
  try {
    load_weights(*target, path);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("version 2"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(HostileWeightFile, DevZeroFifoDirectoryMissingAndEmptyPathsAreRefusedClearly) {
  const auto dir = fresh_folder("special");
  auto net = std::make_unique<Net>();
  seeded(*net, 71);
  const auto before = std::make_unique<Net>(*net);
  const auto expect_message = [&](const std::string& path, const std::string& what) {
    try {
      load_weights(*net, path);
      ADD_FAILURE() << "no exception for " << path;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    EXPECT_TRUE(*net == *before);
  };
  if (std::filesystem::exists("/dev/zero")) expect_message("/dev/zero", "is a character device");
  const std::string fifo = (dir / "pipe.rlw").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_message(fifo, "is a FIFO");  // refused before opening: opening a FIFO blocks
  expect_message(dir.string(), "is a directory");
  expect_message((dir / "missing.rlw").string(), "no such file");
  const std::string empty = (dir / "empty.rlw").string();
  write_bytes(empty, {});
  expect_message(empty, "empty file (0 bytes)");
  std::filesystem::remove_all(dir);
}

TEST(HostileWeightFile, EveryTruncationIsRefused) {
  auto net = std::make_unique<Net>();
  seeded(*net, 81);
  const auto good = serialize_weights(*net);
  auto target = std::make_unique<Net>();
  const auto before = std::make_unique<Net>(*target);
  for (std::size_t size = 0; size < good.size(); ++size) {
    const std::vector<unsigned char> cut(good.begin(), good.begin() + static_cast<long>(size));
    EXPECT_THROW(deserialize_weights(*target, cut), std::runtime_error) << size << " bytes";
  }
  EXPECT_TRUE(*target == *before);
  // On disk: inside the fixed header, inside the layer table, inside the payload.
  expect_rejected(std::vector<unsigned char>(good.begin(), good.begin() + 10), "too short");
  expect_rejected(std::vector<unsigned char>(good.begin(), good.begin() + 40), "truncated in the layer table");
  expect_rejected(std::vector<unsigned char>(good.begin(), good.begin() + 100), "truncated: 100 bytes, expected");
}

}  // namespace
}  // namespace rlmpc
