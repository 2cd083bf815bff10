#pragma once
// detail::message(pieces...): an error message built by appending its pieces in order.
//
// Why not `"layer " + std::to_string(l) + ...`: prepending a literal to a temporary std::string
// goes through basic_string::insert, where g++ 12 at -O2/-O3 reports a false -Wrestrict (GCC PR
// 105329). The library is header-only, so that warning would land in its users' builds, and many
// build with -Werror. Appending never takes that path.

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
  } else {
    text += std::string_view(piece);
  }
}

// Text pieces (string literals, std::string, std::string_view) and integers (as std::to_string).
template <typename... Pieces>
std::string message(const Pieces&... pieces) {
  std::string text;
  (append_message_piece(text, pieces), ...);
  return text;
}

}  // namespace rlmpc::detail
