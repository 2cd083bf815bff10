// Arm semihosting (the debugger's, here QEMU's, console and exit): the two calls the Cortex-M
// closed loops need. On M-profile the call is `bkpt 0xab` with the operation in r0 and its
// argument in r1 (Arm's "Semihosting for AArch32 and AArch64", version 2.0). QEMU answers them
// with -semihosting-config enable=on,target=native; without a debugger or QEMU attached, bkpt
// raises a HardFault, so a board build must not call these.
#pragma once

#include <cstdint>

namespace rlmpc_mcu {

inline std::uint32_t semihost_call(std::uint32_t operation, const void* argument) {
  register std::uint32_t r0 asm("r0") = operation;
  register const void* r1 asm("r1") = argument;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

// SYS_WRITE0: a NUL-terminated string to the host's console.
inline void semihost_write(const char* text) { semihost_call(0x04, text); }

// SYS_EXIT_EXTENDED: ends the emulation with `code` as QEMU's exit status
// (ADP_Stopped_ApplicationExit with a subcode).
[[noreturn]] inline void semihost_exit(int code) {
  const std::uint32_t block[2] = {0x20026u, static_cast<std::uint32_t>(code)};
  semihost_call(0x20, block);
  for (;;) {
  }
}

}  // namespace rlmpc_mcu
