// A simulated QUBE-Servo 2 behind the PlantIo concept, standing in for the lab hardware of the
// paper's real-world experiments ("Results", RLMPC): the nonlinear model of "Dynamic Model"
// (model/qube_servo2.hpp) integrated with RK4 at a finer step than Ts, plus the realism a
// real rig adds, each configurable (SimulatedQubeSettings; io/lab_profile.hpp has the named
// profiles): any parameter changed, arm Coulomb + viscous friction, encoder quantization,
// Gaussian measurement noise (seeded), an actuation delay of whole samples, amplifier
// saturation, and injected faults (io/fault_injection.hpp).
//
// Time is the clock's (SimulatedClock for tests and training, SteadyClock for real-time
// demos). The physics is integrated lazily up to the clock's time whenever the plant is
// touched (read, write, true_state), with the voltage as it was applied in each interval, so a
// real compute delay under SteadyClock shifts the voltage change exactly as on hardware.
//
// Friction is not part of QubeServo2 and is added here without touching the model: an arm
// torque tau_f enters the model only next to the motor torque k_m / R_m (u - k_m theta_dot), so
// it equals the voltage change -tau_f R_m / k_m. tau_f = b_extra theta_dot +
// tau_c tanh(theta_dot / v_s) (Coulomb friction smoothed over v_s so that RK4 stays accurate).
// A disabled amplifier drives no current: the motor then produces no torque at all (no
// back-emf braking), modelled as u = k_m theta_dot.
//
// Besides the concept the trainer's API: reset(x0), step(u) (one Ts), true_state(), reseed().
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/io/fault_injection.hpp"
#include "rlmpc/io/loop_clock.hpp"
#include "rlmpc/io/plant_io.hpp"
#include "rlmpc/io/software_watchdog.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/rk4.hpp"

namespace rlmpc {

// One count of the QUBE-Servo 2 encoders: 512 lines in quadrature = 2048 counts per turn.
template <typename Scalar = double>
inline constexpr Scalar kQubeEncoderResolution = Scalar(2 * std::numbers::pi / 2048);

// Everything defaults to an ideal plant: the paper's Table I model, no friction beyond b_r,
// exact angles, no delay; only the +-15 V amplifier limit is on.
template <typename Scalar = double>
struct SimulatedQubeSettings {
  QubeServo2Parameters<Scalar> parameters{};  // the "true" plant; vary any field
  double sample_time = 0.01;                  // Ts [s]: unit of the delay and of step()
  double max_integration_step = 0.001;        // RK4 step bound [s] (Ts / 10)
  Scalar arm_coulomb_friction = Scalar(0);    // tau_c [N m]
  Scalar arm_viscous_friction = Scalar(0);    // b_extra [N m s / rad], on top of b_r
  Scalar friction_smoothing_velocity = Scalar(0.05);  // v_s [rad/s]
  Scalar encoder_resolution = Scalar(0);      // [rad]; 0 = exact, kQubeEncoderResolution = QUBE
  Scalar measurement_noise = Scalar(0);       // standard deviation [rad], added before quantizing
  int actuation_delay = 0;                    // whole samples between write and effect, 0..32
  Scalar amplifier_limit = Scalar(15);        // saturation [V]
  std::uint64_t seed = 0x5eedULL;             // noise generator seed
  FaultSchedule<Scalar> faults{};
};

template <typename ScalarT = double, typename Clock = SimulatedClock>
  requires LoopClock<Clock>
class SimulatedQube {
 public:
  using Scalar = ScalarT;
  using State = Eigen::Matrix<Scalar, 4, 1>;
  using Input = Eigen::Matrix<Scalar, 1, 1>;
  using Model = QubeServo2<Scalar>;
  using Settings = SimulatedQubeSettings<Scalar>;
  static constexpr int kMaxDelay = 32;

  // Throws std::invalid_argument on a non-positive or non-finite sample time or integration
  // step, a fault count outside [0, FaultSchedule::kCapacity], a delay outside 0..kMaxDelay, a
  // non-positive or infinite amplifier limit, a non-positive k_m, or negative friction/noise.
  // Starts at rest upright (x = 0) with the amplifier enabled.
  explicit SimulatedQube(const Settings& settings = {}, Clock clock = Clock{})
      : settings_(settings), model_(settings.parameters), clock_(clock), rng_(settings.seed) {
    const auto& s = settings_;
    if (!(s.sample_time > 0) || !(s.max_integration_step > 0) ||
        !std::isfinite(static_cast<double>(s.sample_time)) ||
        !std::isfinite(static_cast<double>(s.max_integration_step))) {
      RLMPC_THROW(std::invalid_argument, "SimulatedQube: sample_time and max_integration_step must be finite and > 0");
    }
    if (s.faults.count < 0 || s.faults.count > FaultSchedule<Scalar>::kCapacity) {
      RLMPC_THROW(std::invalid_argument, "SimulatedQube: faults.count must lie in [0, FaultSchedule::kCapacity]");
    }
    if (!std::isfinite(static_cast<double>(s.amplifier_limit)) ||
        !std::isfinite(static_cast<double>(s.measurement_noise)) ||
        !std::isfinite(static_cast<double>(s.encoder_resolution))) {
      RLMPC_THROW(std::invalid_argument, "SimulatedQube: amplifier_limit, noise and resolution must be finite");
    }
    if (s.actuation_delay < 0 || s.actuation_delay > kMaxDelay) {
      RLMPC_THROW(std::invalid_argument, "SimulatedQube: actuation_delay must be within 0..32 samples");
    }
    if (!(s.amplifier_limit > 0) || !(s.parameters.back_emf_constant > 0) ||
        !(s.parameters.motor_resistance > 0)) {
      RLMPC_THROW(std::invalid_argument, "SimulatedQube: amplifier_limit, k_m and R_m must be > 0");
    }
    if (s.arm_coulomb_friction < 0 || s.arm_viscous_friction < 0 || s.measurement_noise < 0 ||
        s.encoder_resolution < 0 || !(s.friction_smoothing_velocity > 0)) {
      RLMPC_THROW(std::invalid_argument,
          "SimulatedQube: friction, noise and resolution must be >= 0, smoothing velocity > 0");
    }
    reset(State::Zero());
  }

  // ---- PlantIo -------------------------------------------------------------------------------

  [[nodiscard]] Measurement<Scalar> read() noexcept {
    double t = clock_.now();
    for (int i = 0; i < settings_.faults.count; ++i) {
      const auto& f = fault(i);
      if (f.kind == FaultKind::ClockOverrun && f.active(t)) clock_.advance(static_cast<double>(f.magnitude));
    }
    t = clock_.now();
    sync(t);
    if (watchdog_expired()) return {last_.theta, last_.alpha, t, MeasurementStatus::WatchdogExpired};
    if (fault_active(FaultKind::MissedRead, t)) return {last_.theta, last_.alpha, t, MeasurementStatus::Missed};
    if (fault_active(FaultKind::StaleRead, t)) return last_;
    for (int i = 0; i < settings_.faults.count; ++i) {
      const auto& f = fault(i);
      if (f.kind == FaultKind::EncoderGlitch && f.active(t) && !fired_[static_cast<std::size_t>(i)]) {
        fired_[static_cast<std::size_t>(i)] = true;
        (f.channel == EncoderChannel::Arm ? theta_offset_ : alpha_offset_) += f.magnitude;
      }
    }
    Measurement<Scalar> m{encoder(x_(0) + theta_offset_), encoder(x_(1) + alpha_offset_), t,
                          MeasurementStatus::Ok};
    for (int i = 0; i < settings_.faults.count; ++i) {
      const auto& f = fault(i);
      if (f.kind == FaultKind::NanReading && f.active(t)) {
        (f.channel == EncoderChannel::Arm ? m.theta : m.alpha) = std::numeric_limits<Scalar>::quiet_NaN();
      }
    }
    last_ = m;
    return m;
  }

  // Saturates u to +-amplifier_limit; it acts after actuation_delay samples. A non-finite u is
  // refused (0 V is written instead, DeviceError returned).
  IoStatus write_voltage(Scalar u) noexcept {
    const double t = clock_.now();
    sync(t);
    if (watchdog_expired()) return IoStatus::WatchdogExpired;
    if (watchdog_) watchdog_->dog.kick();
    const bool finite = std::isfinite(static_cast<double>(u));
    const Scalar v = finite ? std::clamp(u, -settings_.amplifier_limit, settings_.amplifier_limit) : Scalar(0);
    last_command_ = u;
    last_command_time_ = t;
    if (!stuck_ && fault_active(FaultKind::StuckActuator, t)) {
      stuck_ = true;
      pending_count_ = 0;
    }
    if (stuck_) return IoStatus::ActuatorFault;
    if (settings_.actuation_delay == 0) {
      applied_ = v;
    } else {
      if (pending_count_ == kQueueCapacity) pop_pending(true);  // writes faster than Ts: collapse
      pending_[(pending_head_ + pending_count_) % kQueueCapacity] = {
          t + settings_.actuation_delay * settings_.sample_time, v};
      ++pending_count_;
    }
    return finite ? IoStatus::Ok : IoStatus::DeviceError;
  }

  IoStatus enable_amplifier() noexcept {
    sync(clock_.now());
    if (watchdog_expired()) return IoStatus::WatchdogExpired;
    amplifier_enabled_ = true;
    return IoStatus::Ok;
  }
  IoStatus disable_amplifier() noexcept {
    sync(clock_.now());
    amplifier_enabled_ = false;
    return IoStatus::Ok;
  }

  [[nodiscard]] double now() const noexcept { return clock_.now(); }
  void sleep_until(double t) noexcept { clock_.sleep_until(t); }

  // ---- Programmatic API (training, evaluation) -----------------------------------------------

  // Puts the plant at x0 now, 0 V applied, amplifier enabled, delay line empty, glitch offsets
  // and stuck output and watchdog cleared. The fault windows (absolute plant times) remain.
  void reset(const State& x0) noexcept {
    x_ = x0;
    time_ = clock_.now();
    applied_ = Scalar(0);
    pending_head_ = pending_count_ = 0;
    stuck_ = false;
    theta_offset_ = alpha_offset_ = Scalar(0);
    fired_.fill(false);
    amplifier_enabled_ = true;
    last_command_ = Scalar(0);
    last_command_time_ = time_;
    last_ = {x0(0), x0(1), -std::numeric_limits<double>::infinity(), MeasurementStatus::Ok};
    if (watchdog_) {
      watchdog_->expired.store(false, std::memory_order_release);
      watchdog_->dog.rearm();
    }
  }

  // write_voltage(u), then one sample period passes. Returns the write's status.
  IoStatus step(Scalar u) noexcept {
    const IoStatus status = write_voltage(u);
    clock_.sleep_until(clock_.now() + settings_.sample_time);
    sync(clock_.now());
    return status;
  }

  // The true state now (what the controllers never see), for evaluation and rewards.
  [[nodiscard]] const State& true_state() noexcept {
    sync(clock_.now());
    return x_;
  }

  void reseed(std::uint64_t seed) noexcept {
    rng_.seed(seed);
    noise_.reset();
  }

  // Starts a software watchdog (real-time clocks only): if write_voltage is not called for
  // `timeout`, the drive is cut from that moment and every later read/write reports
  // WatchdogExpired until reset(). Set-up code (allocates, starts a thread).
  void start_watchdog(std::chrono::nanoseconds timeout)
    requires(Clock::kRealTime)
  {
    auto state = std::make_unique<WatchdogState>(timeout, clock_);
    watchdog_ = std::move(state);
  }

  [[nodiscard]] Scalar applied_voltage() const noexcept { return applied_; }  // DAC output [V]
  [[nodiscard]] bool amplifier_enabled() const noexcept { return amplifier_enabled_; }
  // True when the motor is driven: amplifier enabled and no watchdog expiry.
  [[nodiscard]] bool drive_active() const noexcept { return amplifier_enabled_ && !watchdog_expired(); }
  [[nodiscard]] Scalar last_command() const noexcept { return last_command_; }
  [[nodiscard]] double last_command_time() const noexcept { return last_command_time_; }
  [[nodiscard]] bool watchdog_expired() const noexcept {
    return watchdog_ && watchdog_->expired.load(std::memory_order_acquire);
  }
  // Plant time at which the watchdog fired (meaningful once watchdog_expired()).
  [[nodiscard]] double watchdog_expiry_time() const noexcept {
    return watchdog_ ? watchdog_->expiry_time.load(std::memory_order_relaxed) : 0.0;
  }
  [[nodiscard]] const Model& model() const noexcept { return model_; }
  [[nodiscard]] const Settings& settings() const noexcept { return settings_; }
  [[nodiscard]] Clock& clock() noexcept { return clock_; }

 private:
  static constexpr int kQueueCapacity = 2 * kMaxDelay + 2;
  static constexpr double kEventSlack = 1e-9;  // [s] k Ts computed two ways may differ by ulps

  struct Pending {
    double time = 0.0;
    Scalar voltage = Scalar(0);
  };

  struct WatchdogState {
    WatchdogState(std::chrono::nanoseconds timeout, Clock clock)
        : dog(timeout, [this, clock] {
            expiry_time.store(clock.now(), std::memory_order_relaxed);
            expired.store(true, std::memory_order_release);
          }) {}
    std::atomic<bool> expired{false};
    std::atomic<double> expiry_time{0.0};
    SoftwareWatchdog dog;  // last: its thread may call back as soon as it exists
  };

  // The model plus friction and the amplifier's state, for rk4_integrate.
  struct Dynamics {
    const Model* model;
    const Settings* settings;
    bool driven;
    [[nodiscard]] State derivative(const State& x, const Input& u) const {
      const auto& p = settings->parameters;
      const Scalar td = x(2);
      const Scalar friction = settings->arm_viscous_friction * td +
                              settings->arm_coulomb_friction *
                                  std::tanh(td / settings->friction_smoothing_velocity);
      const Scalar drive = driven ? u(0) : p.back_emf_constant * td;
      const Input effective(drive - friction * p.motor_resistance / p.back_emf_constant);
      return model->derivative(x, effective);
    }
  };

  [[nodiscard]] const FaultEvent<Scalar>& fault(int i) const noexcept {
    return settings_.faults.events[static_cast<std::size_t>(i)];
  }
  [[nodiscard]] bool fault_active(FaultKind kind, double t) const noexcept {
    for (int i = 0; i < settings_.faults.count; ++i) {
      if (fault(i).kind == kind && fault(i).active(t)) return true;
    }
    return false;
  }

  [[nodiscard]] Scalar encoder(Scalar angle) noexcept {
    if (settings_.measurement_noise > 0) angle += settings_.measurement_noise * noise_(rng_);
    const Scalar q = settings_.encoder_resolution;
    return q > 0 ? std::round(angle / q) * q : angle;
  }

  void pop_pending(bool apply) noexcept {
    if (apply && !stuck_) applied_ = pending_[pending_head_].voltage;
    pending_head_ = (pending_head_ + 1) % kQueueCapacity;
    --pending_count_;
  }
  void apply_due_commands() noexcept {
    while (pending_count_ > 0 && pending_[pending_head_].time <= time_ + kEventSlack) pop_pending(true);
  }

  [[nodiscard]] bool driven_at(double t) const noexcept {
    if (!amplifier_enabled_) return false;
    if (!watchdog_expired()) return true;
    return t + kEventSlack < watchdog_->expiry_time.load(std::memory_order_relaxed);
  }

  // Integrates from time_ to t, splitting at delayed-command and watchdog-expiry times.
  void sync(double t) noexcept {
    apply_due_commands();
    while (time_ < t) {
      double end = t;
      if (pending_count_ > 0) end = std::min(end, pending_[pending_head_].time);
      if (watchdog_expired()) {
        const double expiry = watchdog_->expiry_time.load(std::memory_order_relaxed);
        if (expiry > time_ && expiry < end) end = expiry;
      }
      const double duration = end - time_;
      const int substeps =
          std::max(1, static_cast<int>(std::ceil(duration / settings_.max_integration_step - 1e-9)));
      const Dynamics dynamics{&model_, &settings_, driven_at(time_)};
      x_ = rk4_integrate(dynamics, x_, Input(applied_), static_cast<Scalar>(duration), substeps);
      time_ = end;
      apply_due_commands();
    }
  }

  Settings settings_;
  Model model_;
  Clock clock_;
  std::mt19937_64 rng_;
  std::normal_distribution<Scalar> noise_{Scalar(0), Scalar(1)};
  State x_ = State::Zero();
  double time_ = 0.0;  // time up to which x_ is integrated
  Scalar applied_ = Scalar(0);
  std::array<Pending, kQueueCapacity> pending_{};
  int pending_head_ = 0;
  int pending_count_ = 0;
  bool stuck_ = false;
  bool amplifier_enabled_ = true;
  Scalar theta_offset_ = Scalar(0);
  Scalar alpha_offset_ = Scalar(0);
  std::array<bool, FaultSchedule<Scalar>::kCapacity> fired_{};
  Scalar last_command_ = Scalar(0);
  double last_command_time_ = 0.0;
  Measurement<Scalar> last_{};
  std::unique_ptr<WatchdogState> watchdog_;
};

}  // namespace rlmpc
