// What the closed loops need from the machine they run on, for the Cortex-M7 under QEMU and
// for the host build of the same source (its reference output):
//   write(text)            console output (semihosting / stdout)
//   counter_start/elapsed  a free-running counter around a control step and its reading in
//                          guest instructions (target: SysTick under QEMU's -icount shift=0,
//                          where the virtual clock advances 1 ns per instruction; host: 0)
//   stack/heap figures     the stack painted at reset and re-painted before the loops, its
//                          high-water mark; the bytes the heap handed out (target only)
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__arm__) && !defined(__linux__)
#define RLMPC_MCU_TARGET 1
#include "semihosting.hpp"
#else
#define RLMPC_MCU_TARGET 0
#include <cstdio>
#endif

namespace rlmpc_mcu {

inline constexpr std::uint32_t kStackPaint = 0xDEADBEEFu;

#if RLMPC_MCU_TARGET

// startup.cpp
void paint_stack_below(const void* sp);
std::size_t stack_high_water();
std::size_t stack_size();
std::size_t heap_used();
std::size_t malloc_calls();  // calls of malloc so far (the link wraps it)

inline void write(const char* text) { semihost_write(text); }

// SysTick (ARMv7-M's 24-bit down-counter) clocked by the processor clock (CLKSOURCE = 1),
// free-running from 0xFFFFFF, interrupt off. QEMU clocks it at the board's 25 MHz SYSCLK, so
// with -icount shift=0 one tick is 40 instructions (calibrated at start-up, not assumed).
struct SysTick {
  static volatile std::uint32_t& csr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E010); }
  static volatile std::uint32_t& rvr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E014); }
  static volatile std::uint32_t& cvr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E018); }
};

inline void counter_init() {
  SysTick::rvr() = 0xFFFFFFu;
  SysTick::cvr() = 0;
  SysTick::csr() = 0x5u;  // ENABLE | CLKSOURCE (processor clock)
}
inline std::uint32_t counter_now() { return SysTick::cvr(); }
// Ticks from `start` to now (the counter counts down and wraps at 2^24: intervals up to 2^24
// ticks, 0.67 s of guest time, are exact).
inline std::uint32_t ticks_since(std::uint32_t start) { return (start - counter_now()) & 0xFFFFFFu; }

// Runs exactly 2 n instructions (subs, bne per iteration).
inline void instruction_loop(std::uint32_t n) {
  asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n) : : "cc");
}

inline const void* stack_pointer() {
  const void* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  return sp;
}

[[noreturn]] inline void finish(int code) { semihost_exit(code); }

#else

inline void write(const char* text) { std::fputs(text, stdout); }
inline void counter_init() {}
inline std::uint32_t counter_now() { return 0; }
inline std::uint32_t ticks_since(std::uint32_t) { return 0; }

#endif

}  // namespace rlmpc_mcu
