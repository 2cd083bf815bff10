// Scoped flush-to-zero (FTZ) and denormals-are-zero (DAZ) for the floating-point unit of the
// calling thread: while a ScopedFlushDenormals lives, subnormal results are written as 0 and
// subnormal operands read as 0; the destructor restores the previous mode bits exactly.
//
// Why the learner needs it: in a training run, Adam's moments of weights whose gradient is
// exactly zero (dead ReLU units) decay geometrically (m *= 0.9, v *= 0.999 per step) and reach
// the subnormal range after a few hundred to a few thousand updates. Intel and AMD cores handle
// subnormal operands in microcode at many times the cost of a normal operation: measured on the
// Xeon of docs/benchmarks.md, one Adam step over 18177 float parameters with zero gradients took
// 555 us with subnormals kept and 44 us flushed, and a DDPG update (critic 2x128, batch 64)
// slowed from 302 us to 779 us over its first 8000 updates. Values this small carry no
// information for training (they are below 1e-38 in float), so the learner flushes them.
//
// The library never changes the mode behind the caller's back: only code that opts in (the
// DDPG update with DdpgSettings::flush_denormals, the default) holds a scope, for the duration
// of one call. Supported on x86 with SSE (MXCSR bits FTZ and DAZ) and on AArch64 (FPCR.FZ,
// which covers both); elsewhere the scope does nothing and kSupported is false.
#pragma once

#include <cstdint>

#if defined(__SSE__) || defined(_M_X64)
#include <xmmintrin.h>
#define RLMPC_FLUSH_DENORMALS_X86 1
#elif defined(__aarch64__)
#define RLMPC_FLUSH_DENORMALS_AARCH64 1
#endif

namespace rlmpc {

class ScopedFlushDenormals {
 public:
#if defined(RLMPC_FLUSH_DENORMALS_X86) || defined(RLMPC_FLUSH_DENORMALS_AARCH64)
  static constexpr bool kSupported = true;
#else
  static constexpr bool kSupported = false;
#endif

  // enable = false: a no-op scope, so that callers can make flushing a run-time setting.
  explicit ScopedFlushDenormals(bool enable = true) noexcept : enabled_(enable && kSupported) {
    if (!enabled_) return;
    saved_ = read_mode();
    write_mode(saved_ | kFlushBits);
  }
  ~ScopedFlushDenormals() {
    if (enabled_) write_mode(saved_);
  }
  ScopedFlushDenormals(const ScopedFlushDenormals&) = delete;
  ScopedFlushDenormals& operator=(const ScopedFlushDenormals&) = delete;

  // True if the calling thread currently flushes subnormal results to zero.
  [[nodiscard]] static bool active() noexcept { return kSupported && (read_mode() & kFlushBits) == kFlushBits; }

 private:
#if defined(RLMPC_FLUSH_DENORMALS_X86)
  static constexpr std::uint64_t kFlushBits = 0x8040;  // MXCSR: FTZ (bit 15) | DAZ (bit 6)
  static std::uint64_t read_mode() noexcept { return _mm_getcsr(); }
  static void write_mode(std::uint64_t mode) noexcept { _mm_setcsr(static_cast<unsigned int>(mode)); }
#elif defined(RLMPC_FLUSH_DENORMALS_AARCH64)
  static constexpr std::uint64_t kFlushBits = std::uint64_t(1) << 24;  // FPCR.FZ
  static std::uint64_t read_mode() noexcept {
    std::uint64_t fpcr;
    __asm__ __volatile__("mrs %0, fpcr" : "=r"(fpcr));
    return fpcr;
  }
  static void write_mode(std::uint64_t mode) noexcept { __asm__ __volatile__("msr fpcr, %0" : : "r"(mode)); }
#else
  static constexpr std::uint64_t kFlushBits = 0;
  static std::uint64_t read_mode() noexcept { return 0; }
  static void write_mode(std::uint64_t) noexcept {}
#endif

  bool enabled_;
  std::uint64_t saved_ = 0;
};

}  // namespace rlmpc
