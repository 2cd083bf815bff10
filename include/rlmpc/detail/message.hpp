#pragma once
// detail::message(pieces...): an error message built by appending its pieces in order.
//
// Why not `"layer " + std::to_string(l) + ...`: prepending a literal to a temporary std::string
// goes through basic_string::insert, where g++ 12 at -O2/-O3 reports a false -Wrestrict (GCC PR
// 105329). The library is header-only, so that warning would land in its users' builds, and many
// build with -Werror. Appending never takes that path.

#include <cstdio>
#include <string>
#include <string_view>
#include <type_traits>

namespace rlmpc::detail {

template <typename Piece>
void append_message_piece(std::string& text, const Piece& piece) {
  if constexpr (std::is_integral_v<Piece>) {
    static_assert(!std::is_same_v<Piece, bool> && !std::is_same_v<Piece, char>,
                  "message pieces are text or integers");
    text += std::to_string(piece);
  } else if constexpr (std::is_floating_point_v<Piece>) {
    char number[32];  // %.6g: std::to_string's fixed 6 decimals would print 1e-9 as 0.000000
    std::snprintf(number, sizeof number, "%.6g", static_cast<double>(piece));
    text += number;
  } else {
    text += std::string_view(piece);
  }
}

// Text pieces (string literals, std::string, std::string_view), integers (as std::to_string) and
// floating-point numbers (%.6g).
template <typename... Pieces>
std::string message(const Pieces&... pieces) {
  std::string text;
  (append_message_piece(text, pieces), ...);
  return text;
}

}  // namespace rlmpc::detail
