// The examples' numeric flag values, parsed strictly: the whole text must be a number of the
// flag's type, so `--tau 0,005` or `--episodes 3x` stops with a message that names the flag
// instead of running with what std::atof / std::atoi make of it (0 and 3). Shared by the
// examples only; the library itself takes no command lines.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <system_error>
#include <type_traits>

namespace rlmpc_examples {

enum class Infinity { Rejected, Allowed };

// The value of `text` given after `flag`; prints "<flag>: '<text>' is not ..." and exits with 2
// on anything else. Floating point: NaN always rejected, +-inf only with Infinity::Allowed.
template <typename T>
T flag_value(const char* flag, const char* text, Infinity infinity = Infinity::Rejected) {
  static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>, "flag_value reads numbers");
  T value{};
  const char* end = text + std::strlen(text);
  const auto [stop, error] = std::from_chars(text, end, value);
  bool ok = error == std::errc() && stop == end;  // empty text is an error of from_chars
  if constexpr (std::is_floating_point_v<T>) {
    ok = ok && !std::isnan(value) && (infinity == Infinity::Allowed || std::isfinite(value));
  }
  if (!ok) {
    std::fprintf(stderr, "%s: '%s' is not %s\n", flag, text,
                 std::is_floating_point_v<T> ? (infinity == Infinity::Allowed ? "a number" : "a finite number")
                 : std::is_signed_v<T>       ? "an integer in range"
                                             : "a non-negative integer in range");
    std::exit(2);
  }
  return value;
}

}  // namespace rlmpc_examples
