// What the Cortex-M programs measure besides their own figures, shared by them: the instructions
// per SysTick tick (calibrated), the stack high-water mark and the heap, and a place in .bss for
// an object constructed in main (board.hpp has the counters these read).
#pragma once

#include <cstdint>
#include <new>
#include <utility>

#include "board.hpp"
#include "line.hpp"

namespace rlmpc_mcu {
// Internal linkage (each program is one translation unit besides startup.cpp): GCC then inlines
// the helpers called once into main as it did when each program had its own copy; as inline
// functions with external linkage they took 1,040 B more flash in closed_loops_none.
namespace {

// An object's place in .bss, constructed in main (no heap, no static-initialisation order: the
// constructor runs where its stack use is measured).
template <typename T>
class Slot {
 public:
  template <typename... Args>
  T& emplace(Args&&... args) {
    return *new (bytes_) T(std::forward<Args>(args)...);
  }

 private:
  alignas(T) unsigned char bytes_[sizeof(T)];
};

// "stack WHAT high_water of size heap bytes malloc_calls n" (target only): the painted stack's
// high-water mark since the last paint, the bytes _sbrk handed out, the calls of malloc so far.
void report_stack(const char* what) {
#if RLMPC_MCU_TARGET
  Line line;
  line.text("stack ").text(what).space().integer(static_cast<std::int64_t>(stack_high_water()));
  line.text(" of ").integer(static_cast<std::int64_t>(stack_size()));
  line.text(" heap ").integer(static_cast<std::int64_t>(heap_used()));
  line.text(" malloc_calls ").integer(static_cast<std::int64_t>(malloc_calls())).end();
#else
  (void)what;
#endif
}

// "calibration ticks ... instructions_per_tick x mvfr0 .. mvfr1 .." (target only): two loops of
// known length, so that the counter reads' own cost cancels; and the FPU's feature registers
// (memory-mapped on M-profile: MVFR0 0x10110221 = single and double precision, divide and
// square root, FPv5-D16).
void calibrate() {
#if RLMPC_MCU_TARGET
  std::uint32_t start = counter_now();
  instruction_loop(100000);
  const std::uint32_t short_ticks = ticks_since(start);
  start = counter_now();
  instruction_loop(1100000);
  const std::uint32_t long_ticks = ticks_since(start);
  Line line;
  // 2,000,000 instructions more in the long loop.
  line.text("calibration ticks ").integer(short_ticks).space().integer(long_ticks);
  line.text(" instructions_per_tick ").fixed(2000000.0 / static_cast<double>(long_ticks - short_ticks), 3);
  line.text(" mvfr0 ").hex(*reinterpret_cast<volatile std::uint32_t*>(0xE000EF40));
  line.text(" mvfr1 ").hex(*reinterpret_cast<volatile std::uint32_t*>(0xE000EF44)).end();
#endif
}

}  // namespace
}  // namespace rlmpc_mcu
