// The PlantIo concept: the small hardware interface every plant backend provides so that the
// fixed-rate loop (io/fixed_rate_loop.hpp) runs any policy on it. Shaped after the QUBE-Servo 2
// (paper: "Dynamic Model", real-world experiments of "Results"): two encoder angles are
// measured (velocities are not), one motor voltage is commanded, an amplifier is enabled or
// disabled, and the backend owns the clock that paces the loop. Static dispatch only.
//
// Implementations: SimulatedQube (io/simulated_qube.hpp) and the compile-only Quanser HIL
// skeleton QuanserQubeBackend (io/quanser_qube_backend.hpp). docs/io.md says how to write one.
#pragma once

#include <concepts>
#include <cstdint>

namespace rlmpc {

// What a backend knows about one encoder read. The loop adds its own checks (finite values,
// timestamp advancing, plausible jump) because a backend may not notice a bad reading.
enum class MeasurementStatus : std::uint8_t {
  Ok,
  Missed,           // the read failed or timed out; the angles are not new
  AmplifierFault,   // the amplifier reports a fault (stall, over-current, stuck output)
  WatchdogExpired,  // the backend's watchdog fired and put the outputs in the safe state
};

[[nodiscard]] constexpr const char* to_string(MeasurementStatus status) {
  switch (status) {
    case MeasurementStatus::Ok: return "ok";
    case MeasurementStatus::Missed: return "missed";
    case MeasurementStatus::AmplifierFault: return "amplifier fault";
    case MeasurementStatus::WatchdogExpired: return "watchdog expired";
  }
  return "unknown";
}

// Result of a write or of an amplifier command.
enum class IoStatus : std::uint8_t {
  Ok,
  DeviceError,      // the driver call failed
  ActuatorFault,    // the output read back differs from the command (e.g. a stuck DAC)
  WatchdogExpired,  // outputs are held in the safe state until the backend is reset
};

[[nodiscard]] constexpr const char* to_string(IoStatus status) {
  switch (status) {
    case IoStatus::Ok: return "ok";
    case IoStatus::DeviceError: return "device error";
    case IoStatus::ActuatorFault: return "actuator fault";
    case IoStatus::WatchdogExpired: return "watchdog expired";
  }
  return "unknown";
}

// One sample of the two encoders [rad] (theta = arm, alpha = pendulum with alpha = 0 upright,
// the model's convention; a backend converts raw counts) and the backend's clock at the read
// [s]. Time is always double: a float controller still needs microsecond timestamps.
template <typename Scalar>
struct Measurement {
  Scalar theta = Scalar(0);
  Scalar alpha = Scalar(0);
  double timestamp = 0.0;
  MeasurementStatus status = MeasurementStatus::Ok;
};

// A plant backend P provides
//   P::Scalar
//   read()                -> Measurement<Scalar>   sample both encoders now
//   write_voltage(u)      -> IoStatus              command the motor voltage [V]
//   enable_amplifier()    -> IoStatus
//   disable_amplifier()   -> IoStatus              after this the motor produces no torque
//   now()                 -> double                the backend's clock [s], monotonic
//   sleep_until(t)                                 block until now() >= t (a simulated backend
//                                                  advances its simulated time instead)
// All of them are called on the hot path: they must not allocate or throw.
//
// PlantIoWith<P, M, C> is the same interface for another plant's shape: read() returns M and
// write_voltage takes C (io/loop_plant_shape.hpp: e.g. OutputMeasurement<Scalar, NY> and the
// NU inputs); PlantIo<P> is the QUBE's, M = Measurement<Scalar> and C = Scalar.
template <typename P, typename M, typename C>
concept PlantIoWith = requires(P& plant, C command, double t) {
  typename P::Scalar;
  { plant.read() } -> std::same_as<M>;
  { plant.write_voltage(command) } -> std::same_as<IoStatus>;
  { plant.enable_amplifier() } -> std::same_as<IoStatus>;
  { plant.disable_amplifier() } -> std::same_as<IoStatus>;
  { plant.now() } -> std::same_as<double>;
  plant.sleep_until(t);
};

template <typename P>
concept PlantIo = requires { typename P::Scalar; } &&
                  PlantIoWith<P, Measurement<typename P::Scalar>, typename P::Scalar>;

}  // namespace rlmpc
