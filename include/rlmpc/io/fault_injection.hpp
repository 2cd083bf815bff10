// Faults a simulated plant can inject, to test the loop's safety rules (docs/io.md, "Fault
// model"): a missed read, a stale read (the previous sample returned again), a NaN reading, an
// encoder glitch (a jump of counts that persists, as when a quadrature signal loses edges), a
// stuck actuator (the output freezes at its current value and the read-back disagrees), and a
// clock overrun (the read blocks for a while, so the step misses its deadline).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "rlmpc/core/error.hpp"

namespace rlmpc {

enum class FaultKind : std::uint8_t {
  MissedRead,     // read() reports MeasurementStatus::Missed
  StaleRead,      // read() returns the previous measurement unchanged (same timestamp)
  NanReading,     // read() returns NaN on `channel`, with status Ok (the driver did not notice)
  EncoderGlitch,  // at the first read in the window, `magnitude` rad is added to `channel` for good
  StuckActuator,  // from the first write in the window the output stays at its value then
  ClockOverrun,   // every read in the window takes `magnitude` extra seconds
};

[[nodiscard]] constexpr const char* to_string(FaultKind kind) {
  switch (kind) {
    case FaultKind::MissedRead: return "missed read";
    case FaultKind::StaleRead: return "stale read";
    case FaultKind::NanReading: return "NaN reading";
    case FaultKind::EncoderGlitch: return "encoder glitch";
    case FaultKind::StuckActuator: return "stuck actuator";
    case FaultKind::ClockOverrun: return "clock overrun";
  }
  return "unknown";
}

enum class EncoderChannel : std::uint8_t { Arm, Pendulum };

// One fault, active for plant times t in [start, end) [s].
template <typename Scalar = double>
struct FaultEvent {
  FaultKind kind = FaultKind::MissedRead;
  double start = 0.0;
  double end = std::numeric_limits<double>::infinity();
  Scalar magnitude = Scalar(0);  // glitch [rad] or overrun [s]; unused otherwise
  EncoderChannel channel = EncoderChannel::Arm;

  [[nodiscard]] bool active(double t) const noexcept { return t >= start && t < end; }
};

// Up to kCapacity faults, stored inline (no allocation).
template <typename Scalar = double>
struct FaultSchedule {
  static constexpr int kCapacity = 8;
  std::array<FaultEvent<Scalar>, kCapacity> events{};
  int count = 0;

  // Set-up only: throws std::length_error when full.
  FaultSchedule& add(const FaultEvent<Scalar>& event) {
    if (count >= kCapacity) RLMPC_THROW(std::length_error, "FaultSchedule: at most 8 faults");
    events[static_cast<std::size_t>(count++)] = event;
    return *this;
  }
  void clear() noexcept { count = 0; }
};

}  // namespace rlmpc
