// The PlantIo concept accepts the simulator and the Quanser skeleton and rejects types that
// lack a member; the skeleton converts counts and drives the HIL watchdog as documented.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>

#include "rlmpc/io/loop_clock.hpp"
#include "rlmpc/io/plant_io.hpp"
#include "rlmpc/io/quanser_qube_backend.hpp"
#include "rlmpc/io/simulated_qube.hpp"

namespace rlmpc {
namespace {

struct Complete {
  using Scalar = double;
  Measurement<double> read() { return {}; }
  IoStatus write_voltage(double) { return IoStatus::Ok; }
  IoStatus enable_amplifier() { return IoStatus::Ok; }
  IoStatus disable_amplifier() { return IoStatus::Ok; }
  double now() { return 0; }
  void sleep_until(double) {}
};
struct NoWrite {
  using Scalar = double;
  Measurement<double> read() { return {}; }
  IoStatus enable_amplifier() { return IoStatus::Ok; }
  IoStatus disable_amplifier() { return IoStatus::Ok; }
  double now() { return 0; }
  void sleep_until(double) {}
};
struct NoClock {
  using Scalar = double;
  Measurement<double> read() { return {}; }
  IoStatus write_voltage(double) { return IoStatus::Ok; }
  IoStatus enable_amplifier() { return IoStatus::Ok; }
  IoStatus disable_amplifier() { return IoStatus::Ok; }
};
struct NoAmplifier {
  using Scalar = double;
  Measurement<double> read() { return {}; }
  IoStatus write_voltage(double) { return IoStatus::Ok; }
  double now() { return 0; }
  void sleep_until(double) {}
};
struct WrongMeasurement {  // returns angles without timestamp and status
  using Scalar = double;
  double read() { return 0; }
  IoStatus write_voltage(double) { return IoStatus::Ok; }
  IoStatus enable_amplifier() { return IoStatus::Ok; }
  IoStatus disable_amplifier() { return IoStatus::Ok; }
  double now() { return 0; }
  void sleep_until(double) {}
};
struct NoScalar {
  Measurement<double> read() { return {}; }
  IoStatus write_voltage(double) { return IoStatus::Ok; }
  IoStatus enable_amplifier() { return IoStatus::Ok; }
  IoStatus disable_amplifier() { return IoStatus::Ok; }
  double now() { return 0; }
  void sleep_until(double) {}
};

static_assert(PlantIo<Complete>);
static_assert(PlantIo<SimulatedQube<double>>);
static_assert(PlantIo<SimulatedQube<float>>);
static_assert(PlantIo<SimulatedQube<double, SteadyClock>>);
static_assert(PlantIo<QuanserQubeBackend<double>>);
static_assert(PlantIo<QuanserQubeBackend<float>>);
static_assert(!PlantIo<NoWrite>);
static_assert(!PlantIo<NoClock>);
static_assert(!PlantIo<NoAmplifier>);
static_assert(!PlantIo<WrongMeasurement>);
static_assert(!PlantIo<NoScalar>);
static_assert(LoopClock<SimulatedClock> && LoopClock<SteadyClock>);
static_assert(!LoopClock<Complete>);
static_assert(HilApi<UnavailableHil>);

TEST(QuanserQubeBackend, WithoutTheSdkConstructionFailsLoudly) {
  try {
    QuanserQubeBackend<double> backend;
    FAIL() << "construction should throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("hil_open"), std::string::npos);
  }
}

// A HIL stand-in with the semantics of the real calls, to check the skeleton's logic.
struct FakeHil {
  using Card = int;
  static inline std::int32_t counts[2] = {0, 0};
  static inline double analog = -99;
  static inline bool enable = false;
  static inline bool watchdog_alive = true;
  static inline bool watchdog_started = false;
  static inline double expire_volts = -99;
  static inline bool expire_enable = true;
  static int open(const char*, const char*, Card* card) { *card = 7; return 0; }
  static int close(Card) { return 0; }
  static int read_encoder(Card, const std::uint32_t* ch, std::uint32_t n, std::int32_t* out) {
    for (std::uint32_t i = 0; i < n; ++i) out[i] = counts[ch[i]];
    return 0;
  }
  static int set_encoder_counts(Card, const std::uint32_t* ch, std::uint32_t n, const std::int32_t* in) {
    for (std::uint32_t i = 0; i < n; ++i) counts[ch[i]] = in[i];
    return 0;
  }
  static int write_analog(Card, const std::uint32_t*, std::uint32_t, const double* v) { analog = v[0]; return 0; }
  static int write_digital(Card, const std::uint32_t*, std::uint32_t, const bool* b) { enable = b[0]; return 0; }
  static int watchdog_set_expiration_state(Card, const std::uint32_t*, std::uint32_t, const double* v,
                                           const std::uint32_t*, std::uint32_t, const bool* b) {
    expire_volts = v[0];
    expire_enable = b[0];
    return 0;
  }
  static int watchdog_start(Card, double) { watchdog_started = true; return 0; }
  static int watchdog_reload(Card) { return watchdog_alive ? 1 : 0; }
  static int watchdog_stop(Card) { watchdog_started = false; return 0; }
};

TEST(QuanserQubeBackend, ConvertsCountsAndUsesTheDeviceWatchdog) {
  FakeHil::counts[0] = 123;
  FakeHil::counts[1] = 456;
  {
    QuanserQubeBackend<double, FakeHil> backend;
    EXPECT_EQ(FakeHil::counts[0], 0);  // zeroed hanging down
    EXPECT_EQ(FakeHil::counts[1], 0);
    EXPECT_TRUE(FakeHil::watchdog_started);
    EXPECT_EQ(FakeHil::expire_volts, 0.0);
    EXPECT_FALSE(FakeHil::expire_enable);

    const double count = 2 * std::numbers::pi / 2048;
    FakeHil::counts[0] = -100;
    FakeHil::counts[1] = 1024 + 3;  // half a turn from hanging: upright, plus 3 counts
    const auto m = backend.read();
    EXPECT_EQ(m.status, MeasurementStatus::Ok);
    EXPECT_NEAR(m.theta, -100 * count, 1e-12);
    EXPECT_NEAR(m.alpha, 3 * count, 1e-12);
    FakeHil::counts[1] = 1024 - 5;
    EXPECT_NEAR(backend.read().alpha, -5 * count, 1e-12);

    EXPECT_EQ(backend.enable_amplifier(), IoStatus::Ok);
    EXPECT_TRUE(FakeHil::enable);
    EXPECT_EQ(backend.write_voltage(2.5), IoStatus::Ok);
    EXPECT_EQ(FakeHil::analog, 2.5);
    FakeHil::watchdog_alive = false;
    EXPECT_EQ(backend.write_voltage(3.0), IoStatus::WatchdogExpired);
    EXPECT_EQ(FakeHil::analog, 2.5);  // not written after expiry
    FakeHil::watchdog_alive = true;
  }
  EXPECT_EQ(FakeHil::analog, 0.0);  // destructor: 0 V, amplifier off, watchdog stopped
  EXPECT_FALSE(FakeHil::enable);
  EXPECT_FALSE(FakeHil::watchdog_started);
}

}  // namespace
}  // namespace rlmpc
