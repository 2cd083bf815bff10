// Clocks that pace the fixed-rate loop: a simulated clock (time advances only when told, so
// tests are deterministic and run faster than real time) and a real-time clock on
// std::chrono::steady_clock with sleep_until, for demos and hardware. Both count seconds as
// double from their creation (or from 0 for the simulated one).
#pragma once

#include <chrono>
#include <concepts>
#include <thread>

namespace rlmpc {

// A clock C provides now() [s], sleep_until(t) (returns once now() >= t), advance(dt) (lets
// dt seconds pass: used to inject a clock overrun) and C::kRealTime.
template <typename C>
concept LoopClock = requires(C& clock, const C& const_clock, double t) {
  { const_clock.now() } -> std::same_as<double>;
  clock.sleep_until(t);
  clock.advance(t);
  { C::kRealTime } -> std::convertible_to<bool>;
};

// Simulated time: now() changes only through sleep_until and advance. Never blocks.
class SimulatedClock {
 public:
  static constexpr bool kRealTime = false;
  explicit SimulatedClock(double start = 0.0) : time_(start) {}
  [[nodiscard]] double now() const noexcept { return time_; }
  void sleep_until(double t) noexcept {
    if (t > time_) time_ = t;
  }
  void advance(double dt) noexcept {
    if (dt > 0) time_ += dt;
  }

 private:
  double time_;
};

// Real time from std::chrono::steady_clock, zero at construction. sleep_until sleeps with
// std::this_thread::sleep_until; on Linux it wakes typically 50-100 us late, which the loop
// reports as jitter. `spin_margin` > 0 sleeps until that much before t and busy-waits the rest
// (lower jitter at the price of a busy core).
class SteadyClock {
 public:
  static constexpr bool kRealTime = true;
  explicit SteadyClock(double spin_margin = 0.0)
      : start_(std::chrono::steady_clock::now()), spin_margin_(spin_margin) {}
  [[nodiscard]] double now() const noexcept {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  void sleep_until(double t) noexcept {
    const double coarse = t - spin_margin_;
    if (coarse > now()) std::this_thread::sleep_until(to_time_point(coarse));
    while (now() < t) {
    }
  }
  void advance(double dt) noexcept { sleep_until(now() + dt); }

 private:
  [[nodiscard]] std::chrono::steady_clock::time_point to_time_point(double t) const {
    return start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(t));
  }
  std::chrono::steady_clock::time_point start_;
  double spin_margin_;
};

}  // namespace rlmpc
