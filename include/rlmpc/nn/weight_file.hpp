// Versioned binary weight files for Mlp (issue 4, "Weight files"; layout byte by byte in
// docs/file-format.md): a header (magic, version, scalar type, layer shapes and activations),
// the affine stages, the parameters, and a CRC-32 of everything before it. All integers and
// IEEE-754 values are little-endian on every host.
//
// save_weights / load_weights are set-up code: they throw std::runtime_error with a message
// naming the file and the problem. load_weights checks everything (size, magic, version, scalar
// type, shapes, activations, checksum) before it touches the network, so on any failure the
// network is unchanged.
#pragma once

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "rlmpc/detail/message.hpp"
#include "rlmpc/nn/mlp.hpp"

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

class ByteReader {
 public:
  ByteReader(const std::vector<unsigned char>& data, std::size_t end) : data_(data), end_(end) {}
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
  const std::vector<unsigned char>& data_;
  std::size_t end_;
  std::size_t pos_ = 0;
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

}  // namespace detail

// Serialises net (header, affine stages, parameters, CRC-32) into bytes.
template <typename Scalar, typename... Layers>
std::vector<unsigned char> serialize_weights(const Mlp<Scalar, Layers...>& net) {
  using Net = Mlp<Scalar, Layers...>;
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

// Parses bytes written by serialize_weights into net. `source` names the origin in messages.
// Throws std::runtime_error; net is unchanged on failure.
template <typename Scalar, typename... Layers>
void deserialize_weights(Mlp<Scalar, Layers...>& net, const std::vector<unsigned char>& bytes,
                         const std::string& source = "weight data") {
  using Net = Mlp<Scalar, Layers...>;
  const auto fail = [&](const std::string& why) { throw std::runtime_error(detail::message(source, ": ", why)); };
  const std::size_t expected = detail::weight_file_size<Net>();
  constexpr std::size_t kFixedHeader = 8 + 16;
  if (bytes.size() < kFixedHeader) fail(detail::message("too short to be an rlmpc weight file (", bytes.size(), " bytes)"));
  if (std::memcmp(bytes.data(), kWeightFileMagic.data(), kWeightFileMagic.size()) != 0) {
    fail("not an rlmpc weight file (bad magic)");
  }
  detail::ByteReader r(bytes, bytes.size());
  for (int i = 0; i < 8; ++i) (void)r.uint<std::uint8_t>();
  const auto version = r.uint<std::uint32_t>();
  if (version != kWeightFileVersion) {
    fail(detail::message("unsupported weight file version ", version, " (this build reads version ",
                         kWeightFileVersion, ")"));
  }
  const auto scalar = r.uint<std::uint32_t>();
  if (scalar != detail::scalar_code<Scalar>()) {
    fail(detail::message("scalar type is ", detail::scalar_code_name(scalar), ", the network is ",
                         detail::scalar_code_name(detail::scalar_code<Scalar>())));
  }
  const auto layers = r.uint<std::uint32_t>();
  (void)r.uint<std::uint32_t>();  // reserved
  if (layers != static_cast<std::uint32_t>(Net::kLayerCount)) {
    fail(detail::message("file has ", layers, " layers, the network ", detail::shape_string_of<Net>(), " has ",
                         Net::kLayerCount));
  }
  if (bytes.size() < kFixedHeader + 12 * static_cast<std::size_t>(layers)) fail("truncated in the layer table");
  std::string file_shape;
  bool shape_ok = true;
  for (int l = 0; l < Net::kLayerCount; ++l) {
    const auto in = r.uint<std::uint32_t>();
    const auto out = r.uint<std::uint32_t>();
    const auto act = r.uint<std::uint32_t>();
    if (l == 0) file_shape = std::to_string(in);
    file_shape += detail::message("-", out);
    if (in != static_cast<std::uint32_t>(Net::kLayerInputs[l]) || out != static_cast<std::uint32_t>(Net::kLayerOutputs[l])) {
      shape_ok = false;
    }
    if (shape_ok && act != Net::kLayerActivationCodes[l]) {
      fail(detail::message("layer ", l, " activation code ", act, " differs from the network's ",
                           Net::kLayerActivationCodes[l]));
    }
  }
  if (!shape_ok) fail(detail::message("file network shape ", file_shape, " differs from ", detail::shape_string_of<Net>()));
  if (bytes.size() != expected) {
    fail(detail::message(bytes.size() < expected ? "truncated" : "trailing data", ": ", bytes.size(),
                         " bytes, expected ", expected));
  }
  const auto count = r.uint<std::uint64_t>();
  if (count != static_cast<std::uint64_t>(Net::kParameterCount)) fail("parameter count does not match the layers");
  const std::size_t body = bytes.size() - 4;
  std::uint32_t stored = 0;
  for (int i = 0; i < 4; ++i) stored |= static_cast<std::uint32_t>(bytes[body + i]) << (8 * i);
  if (stored != detail::crc32(bytes.data(), body)) fail("checksum mismatch (the file is corrupted)");

  // Everything checked: parse into temporaries, then commit (no throw after this point).
  typename Net::Input offset;
  typename Net::Input scale;
  typename Net::Output out_scale;
  std::vector<Scalar> params(Net::kParameterCount);
  for (int i = 0; i < Net::kInputs; ++i) offset(i) = r.scalar<Scalar>();
  for (int i = 0; i < Net::kInputs; ++i) scale(i) = r.scalar<Scalar>();
  for (int i = 0; i < Net::kOutputs; ++i) out_scale(i) = r.scalar<Scalar>();
  for (int i = 0; i < Net::kParameterCount; ++i) params[i] = r.scalar<Scalar>();
  net.input_offset() = offset;
  net.input_scale() = scale;
  net.output_scale() = out_scale;
  std::copy(params.begin(), params.end(), net.parameter_data());
}

// Writes net to path (overwrites). Throws std::runtime_error if the file cannot be written.
template <typename Scalar, typename... Layers>
void save_weights(const Mlp<Scalar, Layers...>& net, const std::string& path) {
  const std::vector<unsigned char> bytes = serialize_weights(net);
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw std::runtime_error(detail::message(path, ": cannot open for writing"));
  file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!file) throw std::runtime_error(detail::message(path, ": write failed"));
}

// Reads path into net. Throws std::runtime_error (missing file, wrong magic/version/scalar type/
// shape, truncation, checksum); net is unchanged on failure.
template <typename Scalar, typename... Layers>
void load_weights(Mlp<Scalar, Layers...>& net, const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw std::runtime_error(detail::message(path, ": cannot open for reading"));
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  deserialize_weights(net, bytes, path);
}

}  // namespace rlmpc
