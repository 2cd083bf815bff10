// How the library reports an error it cannot return as a status (a constructor's or a
// validator's refusal of bad settings, a file that cannot be read): one mechanism, two builds.
//
//   Hosted build (exceptions on, the default): RLMPC_THROW(Type, message) throws Type(message),
//   e.g. RLMPC_THROW(std::invalid_argument, detail::message("Mpc: ", what)).
//
//   Freestanding build (compiled with -fno-exceptions, or with RLMPC_NO_EXCEPTIONS defined):
//   RLMPC_THROW calls rlmpc_error_handler(const rlmpc::ErrorInfo&), a function the
//   application defines (once, in one of its source files; the linker names it if it is
//   missing). The message expression is not compiled at all, so reporting an error needs no
//   heap and no std::string: the handler receives the exception type's name, the message's
//   source text, the file, the line and the function (ErrorInfo). The handler must not return (it
//   is [[noreturn]]): on a microcontroller it typically commands 0 V, logs what it got and halts
//   or resets (docs/embedded.md). Errors are only raised while constructing or configuring (the
//   control steps are noexcept and report through their status), so a handler that stops the
//   controller before the loop starts is the safe choice.
//
// Why a macro: the message must not be evaluated in the freestanding build (its pieces build a
// std::string), and a function taking it as an argument would evaluate it.
#pragma once

#if defined(RLMPC_NO_EXCEPTIONS) || !(defined(__cpp_exceptions) || defined(__EXCEPTIONS))
#ifndef RLMPC_NO_EXCEPTIONS
#define RLMPC_NO_EXCEPTIONS 1
#endif
#endif

namespace rlmpc {

// What the freestanding build's handler receives: static strings only.
struct ErrorInfo {
  const char* type;     // the exception the hosted build throws, e.g. "std::invalid_argument"
  const char* message;  // the source text of the hosted build's message expression, e.g.
                        // "\"Mpc: the condensed Hessian is not positive definite\"" or
                        // "detail::message(\"Mpc settings: \", what)"
  const char* detail;   // what a shared check names (its `what`, e.g. "input weight R must be
                        // symmetric positive definite"), or nullptr
  const char* file;     // __FILE__ of the check
  int line;             // __LINE__ of the check
  const char* function; // __func__ of the check
};

}  // namespace rlmpc

// RLMPC_THROW(Type, message): throw Type(message), or the handler.
// RLMPC_THROW_DETAIL(Type, detail, message): the same for a check shared by many call sites
// (a `require(ok, what)` helper), whose static `detail` (a const char*) the handler receives,
// since the message's source text names only the helper's parameter.
#define RLMPC_THROW(Type, ...) RLMPC_THROW_DETAIL(Type, nullptr, __VA_ARGS__)

#ifdef RLMPC_NO_EXCEPTIONS

// Defined by the application (freestanding build only).
[[noreturn]] void rlmpc_error_handler(const rlmpc::ErrorInfo& error) noexcept;

// The message appears only in an unevaluated operand (sizeof): nothing of it is compiled into
// code, but the variables it names count as used, so the freestanding build raises no
// -Wunused warnings where the hosted build reads a value only to report it.
#define RLMPC_THROW_DETAIL(Type, detail_text, ...)                            \
  (static_cast<void>(sizeof(Type)), static_cast<void>(sizeof(__VA_ARGS__)), \
   ::rlmpc_error_handler(::rlmpc::ErrorInfo{#Type, #__VA_ARGS__, detail_text, __FILE__, __LINE__, __func__}))

#else

#define RLMPC_THROW_DETAIL(Type, detail_text, ...) throw Type(__VA_ARGS__)

#endif
