// Minimal start-up for a Cortex-M7 (QEMU's mps2-an500; any ARMv7E-M part with the same core):
// the vector table, the reset handler (copy .data, zero .bss, enable the FPU, paint the stack,
// run the static constructors, call main, exit through semihosting), fault handlers that say
// which fault happened, and the one system call newlib's malloc needs (_sbrk, over the
// linker script's heap region, empty by default: nothing here allocates). The symbols come from
// mps2-an500.ld.
#include <cstddef>
#include <cstdint>
#include <exception>

#include <rlmpc/core/error.hpp>

#include "board.hpp"
#include "semihosting.hpp"

extern "C" {
extern std::uint32_t __data_start[], __data_end[], __data_load[];
extern std::uint32_t __bss_start[], __bss_end[];
extern std::uint32_t __stack_bottom[], __stack_top[];
extern char __heap_start[], __heap_end[];
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
[[noreturn]] void Reset_Handler();
}
// The program's main, called once (ISO C++ forbids calling main by its name; this is the same
// symbol under another one).
int application_main() asm("main");

// The handle static destructors are registered under (__cxa_atexit); crtbegin.o defines it in
// a hosted link, which -nostartfiles leaves out. They never run: main's return ends the program.
extern "C" {
__attribute__((visibility("hidden"))) void* __dso_handle = &__dso_handle;
}

namespace {

char* heap_break = __heap_start;

[[noreturn]] void fault(const char* name) {
  rlmpc_mcu::semihost_write(name);
  rlmpc_mcu::semihost_exit(3);
}

void hard_fault() { fault("HardFault\n"); }
void mem_manage() { fault("MemManage fault\n"); }
void bus_fault() { fault("BusFault\n"); }
void usage_fault() { fault("UsageFault\n"); }
void unexpected() { fault("unexpected exception\n"); }

// terminate(): only the C++ runtime can still get here (the program is built with
// -fno-exceptions, but newlib's prebuilt operator new throws std::bad_alloc when the heap is
// exhausted, and nothing can catch it): say so, then end with status 4.
[[noreturn]] void uncaught() {
  rlmpc_mcu::semihost_write("terminate: an exception from the C++ runtime (std::bad_alloc?)\n");
  rlmpc_mcu::semihost_exit(4);
}

}  // namespace

// The library's error handler (include/rlmpc/core/error.hpp): a constructor's or validator's
// refusal of bad settings, which the hosted build throws. Reported over semihosting, status 6;
// on a board this is where the amplifier is disabled before anything else.
void rlmpc_error_handler(const rlmpc::ErrorInfo& error) noexcept {
  rlmpc_mcu::semihost_write("rlmpc error: ");
  rlmpc_mcu::semihost_write(error.type);
  rlmpc_mcu::semihost_write(" at ");
  rlmpc_mcu::semihost_write(error.file);
  rlmpc_mcu::semihost_write(" in ");
  rlmpc_mcu::semihost_write(error.function);
  rlmpc_mcu::semihost_write(": ");
  rlmpc_mcu::semihost_write(error.detail != nullptr ? error.detail : error.message);
  rlmpc_mcu::semihost_write("\n");
  rlmpc_mcu::semihost_exit(6);
}

// A failed assert() (Eigen's eigen_assert without NDEBUG): file, line and expression, status 5.
// newlib's own prints to stderr, which has no device here, and spins in _exit.
extern "C" [[noreturn]] void __assert_func(const char* file, int line, const char*, const char* expression) {
  rlmpc_mcu::semihost_write("assertion failed: ");
  rlmpc_mcu::semihost_write(expression);
  rlmpc_mcu::semihost_write(" at ");
  rlmpc_mcu::semihost_write(file);
  char number[12];
  int n = 0;
  char digits[12];
  do {
    digits[n++] = static_cast<char>('0' + line % 10);
    line /= 10;
  } while (line > 0);
  int i = 0;
  number[i++] = ':';
  while (n > 0) number[i++] = digits[--n];
  number[i++] = '\n';
  number[i] = '\0';
  rlmpc_mcu::semihost_write(number);
  rlmpc_mcu::semihost_exit(5);
}

// abort() and exit() (libgloss's nosys _exit spins forever): end the emulation instead.
extern "C" [[noreturn]] void _exit(int code) {
  rlmpc_mcu::semihost_write("_exit\n");
  rlmpc_mcu::semihost_exit(code == 0 ? 6 : code);
}

namespace rlmpc_mcu {

void paint_stack_below(const void* sp) {
  // Every word from the bottom of the stack to 64 bytes below sp (this function's own frame and
  // its caller's stay untouched).
  auto* end = reinterpret_cast<std::uint32_t*>(reinterpret_cast<std::uintptr_t>(sp) - 64);
  for (std::uint32_t* p = __stack_bottom; p < end; ++p) *p = kStackPaint;
}

std::size_t stack_high_water() {
  const std::uint32_t* p = __stack_bottom;
  while (p < __stack_top && *p == kStackPaint) ++p;
  return static_cast<std::size_t>(reinterpret_cast<const char*>(__stack_top) - reinterpret_cast<const char*>(p));
}

std::size_t stack_size() {
  return static_cast<std::size_t>(reinterpret_cast<const char*>(__stack_top) -
                                  reinterpret_cast<const char*>(__stack_bottom));
}

std::size_t heap_used() { return static_cast<std::size_t>(heap_break - __heap_start); }

std::size_t g_malloc_calls = 0;
std::size_t malloc_calls() { return g_malloc_calls; }

}  // namespace rlmpc_mcu

// newlib's malloc grows its arena here; a request beyond the heap region (any request, with
// the default HEAP_SIZE of 0) fails (malloc returns null, operator new throws std::bad_alloc)
// instead of running into the stack.
extern "C" void* _sbrk(std::ptrdiff_t increment) {
  if (increment > __heap_end - heap_break || increment < __heap_start - heap_break) {
    return reinterpret_cast<void*>(-1);
  }
  char* previous = heap_break;
  heap_break += increment;
  return previous;
}

// The link wraps malloc (-Wl,--wrap=malloc): every allocation of the program, operator new's
// included, is counted, so the closed loops can show that no control step allocates.
extern "C" void* __real_malloc(std::size_t size);
extern "C" void* __wrap_malloc(std::size_t size) {
  ++rlmpc_mcu::g_malloc_calls;
  return __real_malloc(size);
}

#if defined(RLMPC_MCU_FIXED_CACHE_SIZES)
#include <cmath>
// The strict builds' hypotf is glibc's (the square root of a^2 + b^2 formed in double, rounded
// once to float), not newlib's fdlibm one, which can differ in the last bit: the active-set
// solver's Givens rotations call std::hypot, and the strict comparison is meant to see the
// arithmetic of rlmpc, not of two libms (docs/embedded.md). The other libm functions the
// loops use (the plant's double sin and cos) stay newlib's.
extern "C" float hypotf(float a, float b) {
  const double x = a;
  const double y = b;
  return static_cast<float>(std::sqrt(x * x + y * y));
}
#endif

extern "C" [[noreturn]] void Reset_Handler() {
  for (std::uint32_t *src = __data_load, *dst = __data_start; dst < __data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = __bss_start; dst < __bss_end;) *dst++ = 0;
  // CPACR: full access to CP10 and CP11 (the FPU) before the first floating-point instruction.
  auto* cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88);
  *cpacr = *cpacr | (0xFu << 20);
  asm volatile("dsb\n isb" ::: "memory");
  std::uint32_t sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  rlmpc_mcu::paint_stack_below(reinterpret_cast<const void*>(sp));
  std::set_terminate(uncaught);
  for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
  rlmpc_mcu::semihost_exit(application_main());
}

// Cortex-M7 vector table: initial stack pointer, reset, the nine system exceptions. No device
// interrupts are used (the loop polls SysTick's counter), so the table ends there.
using Handler = void (*)();
extern "C" __attribute__((section(".isr_vector"), used)) const Handler vector_table[16] = {
    reinterpret_cast<Handler>(__stack_top),
    Reset_Handler,
    unexpected,  // NMI
    hard_fault,
    mem_manage,
    bus_fault,
    usage_fault,
    nullptr, nullptr, nullptr, nullptr,
    unexpected,  // SVCall
    unexpected,  // DebugMonitor
    nullptr,
    unexpected,  // PendSV
    unexpected,  // SysTick (its interrupt stays disabled)
};
