// Versioned binary weight files for Mlp (issue 4, "Weight files"; layout byte by byte in
// docs/file-format.md): a header (magic, version, scalar type, layer shapes and activations),
// the affine stages, the parameters, and a CRC-32 of everything before it. All integers and
// IEEE-754 values are little-endian on every host.
//
// save_weights / load_weights are set-up code: they throw std::runtime_error with a message
// naming the file and the problem (with the system's error text where there is one).
//   save_weights is atomic: it refuses a network with a non-finite value or a non-positive input
//   scale (nn/parameter_check.hpp), then write_file_atomically (nn/atomic_file.hpp) writes a
//   temporary file next to the target, flushes it (and fsyncs it on POSIX), closes it and
//   renames it over the target. On any failure the old file is untouched and the temporary
//   removed.
//   load_weights refuses anything but a regular file (directory, FIFO, device) before opening
//   it, then reads and checks the fixed header (magic, version, scalar type, layer count) and
//   the layer table (shapes, activations) before the payload, and never reads more than the
//   size the network's shape implies + 1 byte (an oversized, sparse or endless input is refused
//   at once). Then: size, parameter count, checksum, and last the values (finite, input
//   scales > 0). The network is only written once everything passed, so on any failure it is
//   unchanged. The order of the checks is in docs/file-format.md.
#pragma once

#include <array>
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/nn/atomic_file.hpp"
#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/nn/parameter_check.hpp"

namespace rlmpc {

inline constexpr std::array<char, 8> kWeightFileMagic{'R', 'L', 'M', 'P', 'C', 'N', 'N', '\0'};
inline constexpr std::uint32_t kWeightFileVersion = 1;

namespace detail {

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF), the
// checksum of zlib/PNG: crc32("123456789") = 0xCBF43926.
inline std::uint32_t crc32(const unsigned char* data, std::size_t size) noexcept {
  static constexpr auto kTable = [] {
    std::array<std::uint32_t, 256> table{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      table[i] = c;
    }
    return table;
  }();
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) crc = kTable[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

class ByteWriter {
 public:
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    data_.insert(data_.end(), c, c + n);
  }
  template <typename UInt>
  void uint(UInt v) {
    for (std::size_t i = 0; i < sizeof(UInt); ++i) data_.push_back(static_cast<unsigned char>(v >> (8 * i)));
  }
  template <typename Scalar>
  void scalar(Scalar v) {
    if constexpr (sizeof(Scalar) == 4) {
      uint(std::bit_cast<std::uint32_t>(v));
    } else {
      uint(std::bit_cast<std::uint64_t>(v));
    }
  }
  std::vector<unsigned char>& data() { return data_; }

 private:
  std::vector<unsigned char> data_;
};

// Reads little-endian values from `data` on, from byte `position` on. No bounds checks: used
// only after the size check.
class ByteReader {
 public:
  ByteReader(const unsigned char* data, std::size_t position) noexcept : data_(data), pos_(position) {}
  template <typename UInt>
  UInt uint() {
    UInt v = 0;
    for (std::size_t i = 0; i < sizeof(UInt); ++i) v |= static_cast<UInt>(static_cast<UInt>(data_[pos_ + i]) << (8 * i));
    pos_ += sizeof(UInt);
    return v;
  }
  template <typename Scalar>
  Scalar scalar() {
    if constexpr (sizeof(Scalar) == 4) {
      return std::bit_cast<Scalar>(uint<std::uint32_t>());
    } else {
      return std::bit_cast<Scalar>(uint<std::uint64_t>());
    }
  }
  [[nodiscard]] std::size_t position() const { return pos_; }

 private:
  const unsigned char* data_;
  std::size_t pos_;
};

template <typename Scalar>
constexpr std::uint32_t scalar_code() {
  static_assert(std::is_same_v<Scalar, float> || std::is_same_v<Scalar, double>,
                "weight files store float or double");
  return std::is_same_v<Scalar, float> ? 1u : 2u;
}
inline const char* scalar_code_name(std::uint32_t code) {
  return code == 1 ? "float32" : code == 2 ? "float64" : "unknown";
}

template <typename Net>
constexpr std::size_t weight_file_size() {
  using S = typename Net::ScalarType;
  const std::size_t header = 8 + 4 * 4 + 12 * static_cast<std::size_t>(Net::kLayerCount) + 8;
  const std::size_t payload = sizeof(S) * (2 * Net::kInputs + Net::kOutputs + Net::kParameterCount);
  return header + payload + 4;
}

template <typename Net>
std::string shape_string_of() {
  std::string s = std::to_string(Net::kInputs);
  for (int l = 0; l < Net::kLayerCount; ++l) s += message("-", Net::kLayerOutputs[l]);
  return s;
}

inline constexpr std::size_t kWeightFileFixedHeader = 8 + 4 * 4;  // magic, version, scalar, layers, reserved
inline constexpr std::size_t kWeightFileLayerEntry = 3 * 4;         // In, Out, activation code

[[noreturn]] inline void weight_file_error(const std::string& source, const std::string& why) {
  RLMPC_THROW(std::runtime_error, message(source, ": ", why));
}

inline std::uint32_t read_u32(const unsigned char* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

// Checks the fixed header (size >= 24, magic, version, scalar type, layer count) of the first
// `size` bytes at `data` against Net.
template <typename Net>
void check_weight_file_fixed_header(const unsigned char* data, std::size_t size, const std::string& source) {
  using S = typename Net::ScalarType;
  if (size == 0) weight_file_error(source, "empty file (0 bytes), not an rlmpc weight file");
  if (size < kWeightFileFixedHeader) {
    weight_file_error(source, message("too short to be an rlmpc weight file (", size, " bytes)"));
  }
  if (std::memcmp(data, kWeightFileMagic.data(), kWeightFileMagic.size()) != 0) {
    weight_file_error(source, "not an rlmpc weight file (bad magic)");
  }
  const std::uint32_t version = read_u32(data + 8);
  if (version != kWeightFileVersion) {
    weight_file_error(source, message("unsupported weight file version ", version, " (this build reads version ",
                                      kWeightFileVersion, ")"));
  }
  const std::uint32_t scalar = read_u32(data + 12);
  if (scalar != scalar_code<S>()) {
    weight_file_error(source, message("scalar type is ", scalar_code_name(scalar), ", the network is ",
                                      scalar_code_name(scalar_code<S>())));
  }
  const std::uint32_t layers = read_u32(data + 16);
  if (layers != static_cast<std::uint32_t>(Net::kLayerCount)) {
    weight_file_error(source, message("file has ", layers, " layers, the network ", shape_string_of<Net>(), " has ",
                                      Net::kLayerCount));
  }
}

// Checks the layer table (shapes, activations) after a valid fixed header.
template <typename Net>
void check_weight_file_layer_table(const unsigned char* data, std::size_t size, const std::string& source) {
  constexpr std::size_t kTableEnd = kWeightFileFixedHeader + kWeightFileLayerEntry * Net::kLayerCount;
  if (size < kTableEnd) weight_file_error(source, message("truncated in the layer table (", size, " bytes)"));
  std::string file_shape;
  bool shape_ok = true;
  for (int l = 0; l < Net::kLayerCount; ++l) {
    const unsigned char* entry = data + kWeightFileFixedHeader + kWeightFileLayerEntry * static_cast<std::size_t>(l);
    const std::uint32_t in = read_u32(entry);
    const std::uint32_t out = read_u32(entry + 4);
    const std::uint32_t act = read_u32(entry + 8);
    const auto ul = static_cast<std::size_t>(l);
    if (l == 0) file_shape = std::to_string(in);
    file_shape += message("-", out);
    if (in != static_cast<std::uint32_t>(Net::kLayerInputs[ul]) || out != static_cast<std::uint32_t>(Net::kLayerOutputs[ul])) {
      shape_ok = false;
    }
    if (shape_ok && act != Net::kLayerActivationCodes[ul]) {
      weight_file_error(source, message("layer ", l, " activation code ", act, " differs from the network's ",
                                        Net::kLayerActivationCodes[ul]));
    }
  }
  if (!shape_ok) {
    weight_file_error(source, message("file network shape ", file_shape, " differs from ", shape_string_of<Net>()));
  }
}

// Every check, in the order of docs/file-format.md, then the commit into net. `data` holds the
// first `size` bytes of the input; `total_size` is the input's whole size where it is known
// (a file read only up to the expected size + 1), for the message.
template <typename Scalar, typename... Layers>
void parse_weights(Mlp<Scalar, Layers...>& net, const unsigned char* data, std::size_t size, std::uintmax_t total_size,
                   const std::string& source) {
  using Net = Mlp<Scalar, Layers...>;
  check_weight_file_fixed_header<Net>(data, size, source);
  check_weight_file_layer_table<Net>(data, size, source);
  const std::size_t expected = weight_file_size<Net>();
  if (size != expected) {
    weight_file_error(source, message(size < expected ? "truncated" : "trailing data", ": ",
                                      std::to_string(size < expected ? size : total_size), " bytes, expected ",
                                      expected));
  }
  ByteReader r(data, kWeightFileFixedHeader + kWeightFileLayerEntry * Net::kLayerCount);
  const auto count = r.uint<std::uint64_t>();
  if (count != static_cast<std::uint64_t>(Net::kParameterCount)) {
    weight_file_error(source, "parameter count does not match the layers");
  }
  const std::size_t body = size - 4;
  if (read_u32(data + body) != crc32(data, body)) weight_file_error(source, "checksum mismatch (the file is corrupted)");

  // Parse into temporaries, check the values, then commit (no throw after this point).
  typename Net::Input offset;
  typename Net::Input scale;
  typename Net::Output out_scale;
  std::vector<Scalar> params(Net::kParameterCount);
  for (int i = 0; i < Net::kInputs; ++i) offset(i) = r.scalar<Scalar>();
  for (int i = 0; i < Net::kInputs; ++i) scale(i) = r.scalar<Scalar>();
  for (int i = 0; i < Net::kOutputs; ++i) out_scale(i) = r.scalar<Scalar>();
  for (int i = 0; i < Net::kParameterCount; ++i) params[static_cast<std::size_t>(i)] = r.scalar<Scalar>();
  const std::string problem = parameter_problem<Net>(offset.data(), scale.data(), out_scale.data(), params.data());
  if (!problem.empty()) weight_file_error(source, problem);
  net.input_offset() = offset;
  net.input_scale() = scale;
  net.output_scale() = out_scale;
  std::copy(params.begin(), params.end(), net.parameter_data());
}

inline const char* file_type_name(std::filesystem::file_type type) {
  using std::filesystem::file_type;
  switch (type) {
    case file_type::directory: return "a directory";
    case file_type::fifo: return "a FIFO (named pipe)";
    case file_type::character: return "a character device";
    case file_type::block: return "a block device";
    case file_type::socket: return "a socket";
    default: return "not a regular file";
  }
}

}  // namespace detail

// Serialises net (header, affine stages, parameters, CRC-32) into bytes. Throws
// std::runtime_error if net has a non-finite value or a non-positive input scale.
template <typename Scalar, typename... Layers>
std::vector<unsigned char> serialize_weights(const Mlp<Scalar, Layers...>& net) {
  using Net = Mlp<Scalar, Layers...>;
  const std::string problem = parameter_problem(net);
  if (!problem.empty()) detail::weight_file_error("serialize_weights", detail::message("refusing a network whose ", problem));
  detail::ByteWriter w;
  w.bytes(kWeightFileMagic.data(), kWeightFileMagic.size());
  w.uint(kWeightFileVersion);
  w.uint(detail::scalar_code<Scalar>());
  w.uint(static_cast<std::uint32_t>(Net::kLayerCount));
  w.uint(std::uint32_t{0});  // reserved, 0
  for (int l = 0; l < Net::kLayerCount; ++l) {
    w.uint(static_cast<std::uint32_t>(Net::kLayerInputs[l]));
    w.uint(static_cast<std::uint32_t>(Net::kLayerOutputs[l]));
    w.uint(Net::kLayerActivationCodes[l]);
  }
  w.uint(static_cast<std::uint64_t>(Net::kParameterCount));
  for (int i = 0; i < Net::kInputs; ++i) w.scalar(net.input_offset()(i));
  for (int i = 0; i < Net::kInputs; ++i) w.scalar(net.input_scale()(i));
  for (int i = 0; i < Net::kOutputs; ++i) w.scalar(net.output_scale()(i));
  for (int i = 0; i < Net::kParameterCount; ++i) w.scalar(net.parameter_data()[i]);
  w.uint(detail::crc32(w.data().data(), w.data().size()));
  return std::move(w.data());
}

// Parses bytes written by serialize_weights into net (the checks of load_weights). `source`
// names the origin in messages. Throws std::runtime_error; net is unchanged on failure.
template <typename Scalar, typename... Layers>
void deserialize_weights(Mlp<Scalar, Layers...>& net, const std::vector<unsigned char>& bytes,
                         const std::string& source = "weight data") {
  detail::parse_weights(net, bytes.data(), bytes.size(), bytes.size(), source);
}

// Writes net to path atomically (header comment, nn/atomic_file.hpp): the old file, if any, is
// replaced only by a complete new one. Throws std::runtime_error (naming path, the step that
// failed and the system's reason) if net has a non-finite value or a non-positive input scale,
// or if the file cannot be written; then the old file is untouched and no temporary is left.
template <typename Scalar, typename... Layers>
void save_weights(const Mlp<Scalar, Layers...>& net, const std::string& path) {
  const std::string problem = parameter_problem(net);
  if (!problem.empty()) detail::weight_file_error(path, detail::message("refusing to save a network whose ", problem));
  const std::vector<unsigned char> bytes = serialize_weights(net);
  write_file_atomically(path, bytes.data(), bytes.size());
}

// Reads path into net. Throws std::runtime_error (missing path, directory, FIFO or device,
// unreadable, wrong magic/version/scalar type/shape, truncation, trailing data, checksum,
// non-finite values, non-positive input scale); net is unchanged on failure. Reads at most the
// size implied by the network's shape + 1 byte.
template <typename Scalar, typename... Layers>
void load_weights(Mlp<Scalar, Layers...>& net, const std::string& path) {
  namespace fs = std::filesystem;
  using Net = Mlp<Scalar, Layers...>;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (status.type() == fs::file_type::not_found) detail::weight_file_error(path, "no such file");
  if (ec) detail::weight_file_error(path, detail::message("cannot access: ", ec.message()));
  if (status.type() != fs::file_type::regular) {
    detail::weight_file_error(path, detail::message("is ", detail::file_type_name(status.type()), ", not a weight file"));
  }
  errno = 0;
  std::ifstream file(path, std::ios::binary);
  if (!file) detail::weight_file_error(path, detail::message("cannot open for reading: ", detail::errno_text(errno)));

  std::vector<unsigned char> bytes;
  const auto read_up_to = [&](std::size_t total) {
    const std::size_t have = bytes.size();
    if (total <= have || !file) return;
    bytes.resize(total);
    errno = 0;
    file.read(reinterpret_cast<char*>(bytes.data() + have), static_cast<std::streamsize>(total - have));
    const int error = errno;
    bytes.resize(have + static_cast<std::size_t>(file.gcount()));
    if (file.bad()) detail::weight_file_error(path, detail::message("read error: ", detail::errno_text(error)));
  };
  read_up_to(detail::kWeightFileFixedHeader);
  detail::check_weight_file_fixed_header<Net>(bytes.data(), bytes.size(), path);
  read_up_to(detail::kWeightFileFixedHeader + detail::kWeightFileLayerEntry * Net::kLayerCount);
  detail::check_weight_file_layer_table<Net>(bytes.data(), bytes.size(), path);
  const std::size_t expected = detail::weight_file_size<Net>();
  read_up_to(expected + 1);
  std::uintmax_t total = bytes.size();
  if (bytes.size() > expected) {
    // The real size for the message (a regular file: seeking to its end reads nothing).
    file.clear();
    file.seekg(0, std::ios::end);
    const std::streamoff end = file.tellg();
    if (end > 0) total = static_cast<std::uintmax_t>(end);
  }
  detail::parse_weights(net, bytes.data(), bytes.size(), total, path);
}

}  // namespace rlmpc
