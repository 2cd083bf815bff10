// One line of output built without printf: newlib's printf of floating-point numbers goes
// through its dtoa, which allocates from the heap, and pulls in several kB of code. Integers,
// the exact bit pattern of a float (hex, what the host comparison reads) and a fixed-point
// decimal for people reading the log.
#pragma once

#include <bit>
#include <cstdint>

#include "board.hpp"

namespace rlmpc_mcu {

class Line {
 public:
  Line& text(const char* s) {
    while (*s != '\0' && size_ + 2 < sizeof buffer_) buffer_[size_++] = *s++;
    return *this;
  }
  Line& integer(std::int64_t v) {
    char digits[24];
    int n = 0;
    const bool negative = v < 0;
    std::uint64_t magnitude = negative ? 0 - static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v);
    do {
      digits[n++] = static_cast<char>('0' + magnitude % 10);
      magnitude /= 10;
    } while (magnitude != 0);
    if (negative) digits[n++] = '-';
    while (n > 0 && size_ + 2 < sizeof buffer_) buffer_[size_++] = digits[--n];
    return *this;
  }
  Line& hex(std::uint32_t v) {
    for (int shift = 28; shift >= 0 && size_ + 2 < sizeof buffer_; shift -= 4) {
      buffer_[size_++] = "0123456789abcdef"[(v >> shift) & 0xFu];
    }
    return *this;
  }
  Line& bits(float v) { return hex(std::bit_cast<std::uint32_t>(v)); }
  // v with `decimals` digits after the point (|v| < 9e12), rounded half away from zero.
  Line& fixed(double v, int decimals) {
    if (!(v == v)) return text("nan");
    std::int64_t scale = 1;
    for (int i = 0; i < decimals; ++i) scale *= 10;
    const double scaled = v * static_cast<double>(scale);
    const auto q = static_cast<std::int64_t>(scaled < 0 ? scaled - 0.5 : scaled + 0.5);
    const std::int64_t magnitude = q < 0 ? -q : q;
    if (q < 0) text("-");
    integer(magnitude / scale);
    if (decimals > 0) {
      text(".");
      std::int64_t fraction = magnitude % scale;
      for (std::int64_t d = scale / 10; d > 0; d /= 10) {
        const char digit[2] = {static_cast<char>('0' + fraction / d), '\0'};
        text(digit);
        fraction %= d;
      }
    }
    return *this;
  }
  Line& space() { return text(" "); }
  // Writes the line with its newline and starts an empty one.
  void end() {
    buffer_[size_++] = '\n';
    buffer_[size_] = '\0';
    write(buffer_);
    size_ = 0;
  }

 private:
  char buffer_[200] = {};
  unsigned size_ = 0;
};

}  // namespace rlmpc_mcu
