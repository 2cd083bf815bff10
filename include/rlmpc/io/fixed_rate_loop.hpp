// The fixed-rate control loop: every Ts it reads the encoders, estimates the state, fills the
// reference window, asks the policy for u (paper: u_k = f(x_k, W_k), equation (5)), and writes
// u, over any PlantIo backend and any Policy. It measures each step's compute time (read to
// write), the start jitter and deadline misses, accumulates J_ac (eval/average_cost.hpp, from
// the estimated state, whose measured angles are all the QUBE's stage cost needs) and enforces
// the safety rules (docs/io.md, "Safety rules"; hard constraints from the paper's Table
// "Defined Constraints"):
//
//   missed / stale / non-finite / jumping measurement, |alpha| >= 0.5 or |theta| >= 2,
//   a policy status other than Ok or a non-finite u, a write the backend refuses, a backend
//   watchdog expiry, more than `max_deadline_misses` late steps
//     -> 0 V written in the same step, amplifier disabled, run() returns the StopReason.
//
// The plant-specific half (measurement and command types, estimator, hard limits, glitch
// bound) is the loop's second template parameter, a plant shape (io/loop_plant_shape.hpp):
// FixedRateLoop<P> is the QUBE-Servo 2 (QubeShape, the limits above); FixedRateLoop<P,
// MeasuredPositionsShape<NY, NU>> runs any plant that measures NY positions and takes NU
// inputs (examples/double_integrator.cpp). The shape's kStates/kInputs must equal the
// policy's, and the backend's read()/write_voltage() types the shape's, at compile time.
//
// A policy that never returns cannot be stopped from inside this (single-threaded) loop: the
// backend's watchdog does it (the HIL card's watchdog on hardware, SoftwareWatchdog in
// SimulatedQube) and the loop stops with StopReason::Watchdog once the policy comes back.
// run() allocates nothing: the compute-time log is sized in the constructor.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/eval/average_cost.hpp"
#include "rlmpc/io/loop_plant_shape.hpp"
#include "rlmpc/io/plant_io.hpp"
#include "rlmpc/io/state_estimator.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"

namespace rlmpc {

// Defaults: the paper's Ts; the plant shape's settings (the base: for the QUBE theta_limit,
// alpha_limit, max_angle_step and estimator, the paper's hard constraints alpha_3 = 0.5,
// beta_3 = 2 rad) are members of the same struct (settings.theta_limit).
template <typename Scalar = double, typename Shape = QubeShape<Scalar>>
struct LoopSettings : Shape::Settings {
  double sample_time = 0.01;     // Ts [s]
  double deadline = 0.01;        // the write must happen within this of the step's start time [s]
  int max_deadline_misses = 0;   // stop at the first late step beyond this many
  Scalar voltage_limit = Scalar(15);    // every command component is clamped to +-this [V]
  double cost_window_start = 7.0;  // J_ac window [s], relative to the run's start (paper: 7-14 s)
  double cost_window_end = 14.0;
  // The stage cost of J_ac (default: the paper's); tracked_state is also the row of the
  // reference window that follows the reference signal.
  StageCostWeights<Scalar> cost_weights{};
  int max_recorded_steps = 100000;  // steps whose compute time enters the median (1000 s at Ts)
  // Longest run() accepted, in samples (default 2^31 - 1, 248 days at Ts = 0.01 s): a longer
  // duration is refused with StopReason::InvalidDuration before anything is commanded.
  long long max_run_steps = kMaxRunSteps;

  static constexpr long long kMaxRunSteps = 2147483647LL;     // LoopResult::steps is an int
  static constexpr int kMaxRecordedSteps = 10'000'000;        // 160 MB of timing log
};

enum class StopReason : std::uint8_t {
  Completed,           // the requested duration elapsed
  MissedMeasurement,   // the backend reported a missed read
  StaleMeasurement,    // the timestamp did not advance
  InvalidMeasurement,  // NaN or Inf angle
  EncoderGlitch,       // an angle jumped by more than max_angle_step in one sample (any
                       // shape: a measured value by more than its glitch bound)
  HardConstraint,      // |alpha| >= alpha_limit or |theta| >= theta_limit (any shape: a
                       // measured value at or beyond its hard limit)
  PolicyError,         // status other than Ok, or a non-finite u
  ActuatorFault,       // the backend refused the write or reported an amplifier fault
  DeadlineMisses,      // more than max_deadline_misses late steps
  Watchdog,            // the backend's watchdog expired (a step took far too long)
  AmplifierError,      // the amplifier could not be enabled
  InvalidDuration,     // run() was given a NaN, infinite or negative duration, or one of more
                       // than LoopSettings::max_run_steps samples: nothing was run (0 V written,
                       // amplifier disabled, 0 steps)
};

[[nodiscard]] constexpr const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::Completed: return "completed";
    case StopReason::MissedMeasurement: return "missed measurement";
    case StopReason::StaleMeasurement: return "stale measurement";
    case StopReason::InvalidMeasurement: return "invalid measurement";
    case StopReason::EncoderGlitch: return "encoder glitch";
    case StopReason::HardConstraint: return "hard constraint";
    case StopReason::PolicyError: return "policy error";
    case StopReason::ActuatorFault: return "actuator fault";
    case StopReason::DeadlineMisses: return "deadline misses";
    case StopReason::Watchdog: return "watchdog";
    case StopReason::AmplifierError: return "amplifier error";
    case StopReason::InvalidDuration: return "invalid duration";
  }
  return "unknown";
}

// Timing of a run [s]. compute = read to write of one step; jitter = start - scheduled start.
struct LoopTiming {
  double compute_median = 0.0;
  double compute_max = 0.0;
  double jitter_median = 0.0;
  double jitter_max = 0.0;
  int deadline_misses = 0;
};

// The shape's extremes are the base (QUBE: max_abs_theta, max_abs_alpha).
template <typename Scalar = double, typename Shape = QubeShape<Scalar>>
struct LoopResult : Shape::Extremes {
  StopReason reason = StopReason::Completed;
  int steps = 0;               // steps whose command was applied
  int stop_step = -1;          // the step at which a safety rule fired, -1 when Completed
  double stop_time = 0.0;      // run time when 0 V was written [s]
  PolicyStatus policy_status = PolicyStatus::Ok;  // of the last act()
  LoopTiming timing{};
  Scalar average_cost = Scalar(0);  // J_ac over the settings' window (the part covered)
  int cost_samples = 0;              // samples that entered J_ac
  // Whether the run covered the whole J_ac window (false: average_cost is over the part the
  // run reached, 0 if it stopped or ended before the window).
  bool cost_window_covered = false;
};

// What the observer sees after each applied step.
template <typename Scalar = double, typename Shape = QubeShape<Scalar>>
struct StepRecord {
  int step = 0;
  double time = 0.0;  // scheduled time relative to the run's start, k Ts [s]
  typename Shape::Measurement measurement{};
  Eigen::Matrix<Scalar, Shape::kStates, 1> state = Eigen::Matrix<Scalar, Shape::kStates, 1>::Zero();  // the estimate
  typename Shape::Command voltage = Shape::zero_command();  // the command written (clamped)
  Scalar reference = Scalar(0);  // the tracked row's reference now
  double compute_time = 0.0;
  double jitter = 0.0;
};

struct NoStepObserver {
  template <typename Record>
  void operator()(const Record& /*record*/) const noexcept {}
};

// The loop for a policy P on a plant of shape `Shape` (default: the QUBE-Servo 2).
template <typename P, typename Shape = QubeShape<typename P::Scalar>>
  requires Policy<P> && LoopPlantShape<Shape>
class FixedRateLoop {
  static_assert(std::same_as<typename P::Scalar, typename Shape::Scalar>,
                "FixedRateLoop<P, Shape>: the policy's Scalar must be the plant shape's Scalar");
  static_assert(P::kStates == Shape::kStates,
                "FixedRateLoop<P, Shape>: the policy's kStates must equal the plant shape's kStates "
                "(the estimator's state); the default shape is the QUBE's (4 states, 1 input): pass "
                "another plant's shape, e.g. FixedRateLoop<P, MeasuredPositionsShape<NY, NU>>");
  static_assert(P::kInputs == Shape::kInputs,
                "FixedRateLoop<P, Shape>: the policy's kInputs must equal the plant shape's kInputs "
                "(the backend's command); the default shape is the QUBE's (4 states, 1 input)");

 public:
  using Scalar = typename P::Scalar;
  using State = typename P::State;
  using Window = typename P::ReferenceWindow;
  using Settings = LoopSettings<Scalar, Shape>;
  using Result = LoopResult<Scalar, Shape>;
  using Record = StepRecord<Scalar, Shape>;
  using Measurement = typename Shape::Measurement;
  using Command = typename Shape::Command;
  using Estimator = typename Shape::Estimator;

  // Throws std::invalid_argument on invalid settings (validated() below: every time and limit
  // finite and in range, the shape's own rules) or an invalid estimator setting
  // (DerivativeFilter).
  explicit FixedRateLoop(const Settings& settings = {})
      : settings_(settings), estimator_(validated(settings)) {
    compute_times_.resize(static_cast<std::size_t>(settings.max_recorded_steps));
    jitters_.resize(static_cast<std::size_t>(settings.max_recorded_steps));
  }

  // Runs `policy` on `plant` for `duration` seconds (rounded to whole samples) tracking
  // `reference` (row 0 of the window, the arm angle), calling observer(StepRecord) after each
  // applied step. Resets the policy and the estimator first. Allocation-free. A duration that
  // is NaN, infinite, negative or longer than settings().max_run_steps samples runs nothing:
  // StopReason::InvalidDuration (0 V written and the amplifier disabled, as every stop).
  template <typename Plant, typename Signal, typename Observer = NoStepObserver>
    requires ReferenceSignal<Signal, Scalar>
  Result run(Plant& plant, P& policy, const Signal& reference, double duration,
             Observer&& observer = {}) {
    static_assert(PlantIoWith<Plant, Measurement, Command>,
                  "FixedRateLoop::run: the backend is not a PlantIo of the loop's plant shape: its read() "
                  "must return Shape::Measurement and write_voltage() take Shape::Command (for the "
                  "default QubeShape: Measurement<Scalar> and Scalar, i.e. PlantIo<Plant>)");
    static_assert(std::same_as<typename Plant::Scalar, Scalar>,
                  "FixedRateLoop::run: the backend's Scalar must be the policy's");
    const Settings& s = settings_;
    Result result;
    recorded_ = 0;
    policy.reset();
    AverageCost<Scalar> cost(static_cast<Scalar>(s.cost_window_start),
                             static_cast<Scalar>(s.cost_window_end), static_cast<Scalar>(s.sample_time),
                             s.cost_weights);
    const double t0 = plant.now();
    const double samples = duration / s.sample_time;
    // Compared as double before any conversion: a NaN or out-of-range cast is undefined.
    if (!(duration >= 0) || !(samples < static_cast<double>(s.max_run_steps) + 0.5)) {
      return stop(plant, result, StopReason::InvalidDuration, 0, t0);
    }
    const int steps = static_cast<int>(std::llround(samples));
    if (plant.enable_amplifier() != IoStatus::Ok) {
      return stop(plant, result, StopReason::AmplifierError, 0, t0);
    }
    double last_timestamp = -std::numeric_limits<double>::infinity();
    Measurement last{};
    const int tracked = s.cost_weights.tracked_state;
    for (int k = 0; k < steps; ++k) {
      const double scheduled = t0 + k * s.sample_time;
      plant.sleep_until(scheduled);
      const double start = plant.now();
      const Measurement m = plant.read();

      StopReason reason = check(m, k == 0, last_timestamp, last);
      if (reason != StopReason::Completed) return stop(plant, result, reason, k, t0);
      last_timestamp = m.timestamp;
      last = m;
      if (k == 0) estimator_.reset(m);
      const State& x = estimator_.update(m);
      Shape::record_extremes(m, result);
      if (Shape::beyond_limits(m, s)) return stop(plant, result, StopReason::HardConstraint, k, t0);

      const double t = k * s.sample_time;
      (void)fill_horizon_window(reference, static_cast<Scalar>(t), static_cast<Scalar>(s.sample_time), window_,
                                tracked);  // tracked_state was checked at construction
      const PolicyAction<Scalar, P::kInputs> action = policy.act(x, window_);
      result.policy_status = action.status;
      bool finite = true;
      for (int i = 0; i < P::kInputs; ++i) finite = finite && std::isfinite(static_cast<double>(action.u(i)));
      if (action.status != PolicyStatus::Ok || !finite) {
        return stop(plant, result, StopReason::PolicyError, k, t0);
      }
      Eigen::Matrix<Scalar, P::kInputs, 1> u_vector;
      for (int i = 0; i < P::kInputs; ++i) u_vector(i) = std::clamp(action.u(i), -s.voltage_limit, s.voltage_limit);
      const Command u = Shape::command(u_vector);
      const IoStatus written = plant.write_voltage(u);
      const double end = plant.now();
      record(end - start, start - scheduled, result.timing);
      if (written != IoStatus::Ok) {
        reason = written == IoStatus::WatchdogExpired ? StopReason::Watchdog : StopReason::ActuatorFault;
        return stop(plant, result, reason, k, t0);
      }
      if (end - scheduled > s.deadline && ++result.timing.deadline_misses > s.max_deadline_misses) {
        return stop(plant, result, StopReason::DeadlineMisses, k, t0);
      }
      cost.add(static_cast<Scalar>(t), x, u_vector, window_(tracked, 0));
      result.average_cost = cost.value();
      result.cost_samples = cost.samples();
      result.cost_window_covered = cost.covered();
      observer(Record{k, t, m, x, u, window_(tracked, 0), end - start, start - scheduled});
      ++result.steps;
    }
    return stop(plant, result, StopReason::Completed, -1, t0);
  }

  [[nodiscard]] const Settings& settings() const noexcept { return settings_; }
  // For the QUBE a StateEstimator<Scalar> (QubeShape::Estimator derives from it).
  [[nodiscard]] const Estimator& estimator() const noexcept { return estimator_; }

 private:
  // Every rule names its setting. Ranges: 0 < sample_time <= 1 s; 0 < deadline <= sample_time;
  // max_deadline_misses >= 0; the shape's own rules (QubeShape: theta_limit, max_angle_step
  // finite and > 0, 0 < alpha_limit <= pi as alpha is wrapped to (-pi, pi]); voltage_limit
  // finite and > 0; 0 <= cost_window_start < cost_window_end, both finite; 0 <=
  // cost_weights.tracked_state, regulated_state < kStates (the weights themselves: AverageCost);
  // 1 <= max_recorded_steps <= kMaxRecordedSteps; 1 <= max_run_steps <= kMaxRunSteps.
  // Returns the shape's settings, from which the estimator is built.
  static const typename Shape::Settings& validated(const Settings& s) {
    const auto require = [](bool ok, const auto&... what) {
      if (!ok) RLMPC_THROW(std::invalid_argument, detail::message("FixedRateLoop: ", what...));
    };
    const auto finite_positive = [](auto v) {
      return v > decltype(v)(0) && std::isfinite(static_cast<double>(v));
    };
    require(finite_positive(s.sample_time) && s.sample_time <= 1.0, "sample_time must lie in (0, 1] s");
    require(finite_positive(s.deadline) && s.deadline <= s.sample_time,
            "deadline must lie in (0, sample_time]");
    require(s.max_deadline_misses >= 0, "max_deadline_misses must be >= 0");
    Shape::validate(s, require);
    require(finite_positive(s.voltage_limit), "voltage_limit must be finite and > 0");
    require(std::isfinite(s.cost_window_start) && std::isfinite(s.cost_window_end) &&
                s.cost_window_start >= 0 && s.cost_window_end > s.cost_window_start,
            "the cost window must be finite with 0 <= cost_window_start < cost_window_end");
    require(s.cost_weights.tracked_state >= 0 && s.cost_weights.tracked_state < P::kStates,
            "cost_weights.tracked_state must index the state (0 <= it < kStates)");
    require(s.cost_weights.regulated_state >= 0 && s.cost_weights.regulated_state < P::kStates,
            "cost_weights.regulated_state must index the state (0 <= it < kStates)");
    require(s.max_recorded_steps >= 1 && s.max_recorded_steps <= Settings::kMaxRecordedSteps,
            "max_recorded_steps must lie in [1, 1e7]");
    require(s.max_run_steps >= 1 && s.max_run_steps <= Settings::kMaxRunSteps,
            "max_run_steps must lie in [1, 2^31 - 1]");
    // The J_ac accumulator's own checks (a window of fewer than 2^31 samples, the weights), at
    // set-up.
    (void)AverageCost<Scalar>(static_cast<Scalar>(s.cost_window_start), static_cast<Scalar>(s.cost_window_end),
                              static_cast<Scalar>(s.sample_time), s.cost_weights);
    return s;
  }

  [[nodiscard]] StopReason check(const Measurement& m, bool first, double last_timestamp,
                                 const Measurement& last) const noexcept {
    switch (m.status) {
      case MeasurementStatus::Ok: break;
      case MeasurementStatus::Missed: return StopReason::MissedMeasurement;
      case MeasurementStatus::AmplifierFault: return StopReason::ActuatorFault;
      case MeasurementStatus::WatchdogExpired: return StopReason::Watchdog;
    }
    if (!Shape::finite(m)) return StopReason::InvalidMeasurement;
    if (!(m.timestamp > last_timestamp)) return StopReason::StaleMeasurement;
    if (!first && Shape::jumped(m, last, settings_)) return StopReason::EncoderGlitch;
    return StopReason::Completed;
  }

  void record(double compute, double jitter, LoopTiming& timing) noexcept {
    timing.compute_max = std::max(timing.compute_max, compute);
    timing.jitter_max = std::max(timing.jitter_max, jitter);
    if (recorded_ < settings_.max_recorded_steps) {
      compute_times_[static_cast<std::size_t>(recorded_)] = compute;
      jitters_[static_cast<std::size_t>(recorded_)] = jitter;
      ++recorded_;
    }
  }

  [[nodiscard]] double median(std::vector<double>& values) const noexcept {
    if (recorded_ == 0) return 0.0;
    const auto middle = values.begin() + recorded_ / 2;
    std::nth_element(values.begin(), middle, values.begin() + recorded_);
    return *middle;
  }

  // 0 V and amplifier off, in this order, then the statistics.
  template <typename Plant>
  Result stop(Plant& plant, Result& result, StopReason reason, int step, double t0) noexcept {
    (void)plant.write_voltage(Shape::zero_command());
    (void)plant.disable_amplifier();
    result.reason = reason;
    result.stop_step = reason == StopReason::Completed ? -1 : step;
    result.stop_time = plant.now() - t0;
    result.timing.compute_median = median(compute_times_);
    result.timing.jitter_median = median(jitters_);
    return result;
  }

  Settings settings_;
  Estimator estimator_;
  Window window_ = Window::Zero();
  std::vector<double> compute_times_;
  std::vector<double> jitters_;
  int recorded_ = 0;
};

}  // namespace rlmpc
