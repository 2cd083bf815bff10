// A compile-only skeleton of a real QUBE-Servo 2 backend through Quanser's HIL API, which
// rlmpc does not ship (docs/io.md, "Writing a real backend"). The HIL calls are reached through
// a traits type `Hil`, so this header compiles everywhere: with the default UnavailableHil every
// call fails (the constructor throws), and a user with Quanser's SDK writes a 30-line traits
// struct forwarding to hil_open, hil_read_encoder, hil_write_analog, hil_write_digital,
// hil_set_encoder_counts and the hil_watchdog_* functions (the exact code is in docs/io.md).
//
// QUBE-Servo 2 channels (Quanser's QUBE-Servo 2 user manual): encoder 0 = motor/arm,
// encoder 1 = pendulum, 2048 counts per turn; analog output 0 = motor voltage; digital output
// 0 = amplifier enable. The device watchdog drives the outputs to 0 V / amplifier off if it is
// not reloaded within `watchdog_timeout`, which also covers a policy that never returns and a
// crashed process.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/io/loop_clock.hpp"
#include "rlmpc/io/plant_io.hpp"

namespace rlmpc {

// The HIL functions the backend needs; each returns a negative value on error, as HIL does.
// watchdog_reload returns > 0 while the watchdog is alive and 0 once it has expired.
template <typename H>
concept HilApi = requires(typename H::Card card, typename H::Card* out, const char* text,
                          const std::uint32_t* channels, std::uint32_t n, std::int32_t* counts,
                          const std::int32_t* const_counts, const double* volts, const bool* bits,
                          double seconds) {
  typename H::Card;
  { H::open(text, text, out) } -> std::convertible_to<int>;
  { H::close(card) } -> std::convertible_to<int>;
  { H::read_encoder(card, channels, n, counts) } -> std::convertible_to<int>;
  { H::set_encoder_counts(card, channels, n, const_counts) } -> std::convertible_to<int>;
  { H::write_analog(card, channels, n, volts) } -> std::convertible_to<int>;
  { H::write_digital(card, channels, n, bits) } -> std::convertible_to<int>;
  { H::watchdog_set_expiration_state(card, channels, n, volts, channels, n, bits) } -> std::convertible_to<int>;
  { H::watchdog_start(card, seconds) } -> std::convertible_to<int>;
  { H::watchdog_reload(card) } -> std::convertible_to<int>;
  { H::watchdog_stop(card) } -> std::convertible_to<int>;
};

// Stand-in when the Quanser SDK is absent: every call fails.
struct UnavailableHil {
  using Card = void*;
  static int open(const char*, const char*, Card*) { return -1; }
  static int close(Card) { return -1; }
  static int read_encoder(Card, const std::uint32_t*, std::uint32_t, std::int32_t*) { return -1; }
  static int set_encoder_counts(Card, const std::uint32_t*, std::uint32_t, const std::int32_t*) { return -1; }
  static int write_analog(Card, const std::uint32_t*, std::uint32_t, const double*) { return -1; }
  static int write_digital(Card, const std::uint32_t*, std::uint32_t, const bool*) { return -1; }
  static int watchdog_set_expiration_state(Card, const std::uint32_t*, std::uint32_t, const double*,
                                           const std::uint32_t*, std::uint32_t, const bool*) {
    return -1;
  }
  static int watchdog_start(Card, double) { return -1; }
  static int watchdog_reload(Card) { return -1; }
  static int watchdog_stop(Card) { return -1; }
};

struct QuanserQubeSettings {
  std::string card_type = "qube_servo2_usb";  // "qube_servo2_usb" or the QFLEX 2 variants
  std::string card_identifier = "0";
  double watchdog_timeout = 0.05;  // [s], 5 samples at Ts = 0.01 s
  double arm_sign = 1.0;           // flip if the rig's positive direction disagrees with the model
  double pendulum_sign = 1.0;
};

// Backend for a real QUBE-Servo 2. The constructor must run with the pendulum hanging still:
// it zeroes both encoders there, so alpha = pendulum_sign * counts * 2 pi / 2048 - pi, wrapped
// to (-pi, pi], is 0 upright as in the model.
template <typename ScalarT = double, typename Hil = UnavailableHil>
  requires HilApi<Hil>
class QuanserQubeBackend {
 public:
  using Scalar = ScalarT;

  // Opens the card, arms the watchdog (0 V, amplifier off on expiry), zeroes the encoders.
  // Throws std::runtime_error with the failing call's name.
  explicit QuanserQubeBackend(const QuanserQubeSettings& settings = {}) : settings_(settings) {
    if (Hil::open(settings.card_type.c_str(), settings.card_identifier.c_str(), &card_) < 0) {
      RLMPC_THROW(std::runtime_error, detail::message("QuanserQubeBackend: hil_open(", settings.card_type, ", ",
                                               settings.card_identifier, ") failed (is the QUBE connected?)"));
    }
    const std::int32_t zero_counts[2] = {0, 0};
    const double safe_volts[1] = {0.0};
    const bool safe_enable[1] = {false};
    if (Hil::set_encoder_counts(card_, kEncoders, 2, zero_counts) < 0 ||
        Hil::watchdog_set_expiration_state(card_, kAnalog, 1, safe_volts, kDigital, 1, safe_enable) < 0 ||
        Hil::watchdog_start(card_, settings.watchdog_timeout) < 0) {
      Hil::close(card_);
      RLMPC_THROW(std::runtime_error, "QuanserQubeBackend: encoder reset or watchdog set-up failed");
    }
  }
  QuanserQubeBackend(const QuanserQubeBackend&) = delete;
  QuanserQubeBackend& operator=(const QuanserQubeBackend&) = delete;
  ~QuanserQubeBackend() {
    (void)write_voltage(Scalar(0));
    (void)disable_amplifier();
    Hil::watchdog_stop(card_);
    Hil::close(card_);
  }

  [[nodiscard]] Measurement<Scalar> read() noexcept {
    std::int32_t counts[2] = {0, 0};
    const double t = clock_.now();
    if (Hil::read_encoder(card_, kEncoders, 2, counts) < 0) {
      return {Scalar(0), Scalar(0), t, MeasurementStatus::Missed};
    }
    constexpr double kCount = 2 * std::numbers::pi / 2048;
    const double theta = settings_.arm_sign * counts[0] * kCount;
    const double alpha = std::remainder(settings_.pendulum_sign * counts[1] * kCount - std::numbers::pi,
                                        2 * std::numbers::pi);
    return {static_cast<Scalar>(theta), static_cast<Scalar>(alpha), t, MeasurementStatus::Ok};
  }

  // Reloads the device watchdog, then writes the voltage.
  IoStatus write_voltage(Scalar u) noexcept {
    const int alive = Hil::watchdog_reload(card_);
    if (alive == 0) return IoStatus::WatchdogExpired;
    if (alive < 0) return IoStatus::DeviceError;
    const double volts[1] = {static_cast<double>(u)};
    return Hil::write_analog(card_, kAnalog, 1, volts) < 0 ? IoStatus::DeviceError : IoStatus::Ok;
  }
  IoStatus enable_amplifier() noexcept { return set_amplifier(true); }
  IoStatus disable_amplifier() noexcept { return set_amplifier(false); }

  [[nodiscard]] double now() const noexcept { return clock_.now(); }
  void sleep_until(double t) noexcept { clock_.sleep_until(t); }

 private:
  static constexpr std::uint32_t kEncoders[2] = {0, 1};
  static constexpr std::uint32_t kAnalog[1] = {0};
  static constexpr std::uint32_t kDigital[1] = {0};

  IoStatus set_amplifier(bool on) noexcept {
    const bool bits[1] = {on};
    return Hil::write_digital(card_, kDigital, 1, bits) < 0 ? IoStatus::DeviceError : IoStatus::Ok;
  }

  QuanserQubeSettings settings_;
  typename Hil::Card card_{};
  SteadyClock clock_{};
};

}  // namespace rlmpc
