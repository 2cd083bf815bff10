// A software watchdog for a control loop whose policy might not return (a solver stuck in a
// loop, a blocking call): a separate thread expects kick() at least every `timeout`; if the
// kicks stop it calls `on_expire` once, from its own thread, which must put the outputs in a
// safe state without waiting for the stuck loop (e.g. an atomic flag that the backend's output
// path honours, or a driver call that is safe from another thread). On real hardware prefer
// the device's own watchdog (Quanser HIL: hil_watchdog_start / hil_watchdog_reload), which
// also covers a crashed process; this class plays that role for simulated backends.
//
// kick() is one relaxed atomic increment: allocation-free and wait-free on the hot path.
// Construction starts the thread (set-up code; may throw std::system_error).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include "rlmpc/core/error.hpp"

namespace rlmpc {

class SoftwareWatchdog {
 public:
  // The thread checks for kicks every timeout / 4, so expiry is detected between 1 and 1.25
  // timeouts after the last kick. Throws std::invalid_argument (before starting the thread)
  // for a timeout below 4 ns (no check period) or an empty on_expire.
  SoftwareWatchdog(std::chrono::nanoseconds timeout, std::function<void()> on_expire)
      : timeout_(checked(timeout, on_expire)), on_expire_(std::move(on_expire)), thread_([this] { watch(); }) {}
  SoftwareWatchdog(const SoftwareWatchdog&) = delete;
  SoftwareWatchdog& operator=(const SoftwareWatchdog&) = delete;
  ~SoftwareWatchdog() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }

  void kick() noexcept { kicks_.fetch_add(1, std::memory_order_relaxed); }
  [[nodiscard]] bool expired() const noexcept { return expired_.load(std::memory_order_acquire); }
  // Re-arms after an expiry (set-up code, e.g. when a plant is reset).
  void rearm() noexcept {
    kick();
    expired_.store(false, std::memory_order_release);
  }

 private:
  void watch() {
    using Clock = std::chrono::steady_clock;
    std::uint64_t last_seen = kicks_.load(std::memory_order_relaxed);
    Clock::time_point last_kick = Clock::now();
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      wake_.wait_for(lock, timeout_ / 4);
      if (stop_) break;
      const std::uint64_t seen = kicks_.load(std::memory_order_relaxed);
      const Clock::time_point now = Clock::now();
      if (seen != last_seen) {
        last_seen = seen;
        last_kick = now;
      } else if (!expired_.load(std::memory_order_acquire) && now - last_kick >= timeout_) {
        expired_.store(true, std::memory_order_release);
        on_expire_();
      }
    }
  }

  static std::chrono::nanoseconds checked(std::chrono::nanoseconds timeout,
                                          const std::function<void()>& on_expire) {
    if (timeout < std::chrono::nanoseconds(4) || !on_expire) {
      RLMPC_THROW(std::invalid_argument, "SoftwareWatchdog: need a timeout >= 4 ns and an on_expire action");
    }
    return timeout;
  }

  std::chrono::nanoseconds timeout_;
  std::function<void()> on_expire_;
  std::atomic<std::uint64_t> kicks_{0};
  std::atomic<bool> expired_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;  // last: starts after every other member is initialised
};

}  // namespace rlmpc
