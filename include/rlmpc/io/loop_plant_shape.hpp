// The plant-specific half of FixedRateLoop (io/fixed_rate_loop.hpp): a "plant shape" says what
// a backend's read() returns and what its write_voltage() takes, how the loop turns a
// measurement into the policy's state (the estimator), which measured quantities have hard
// limits and a plausible largest jump per sample, and which extremes the result reports.
// The loop itself (pacing, timing, stop reasons, 0 V on every stop, J_ac) is the same for
// every plant.
//
//   QubeShape<Scalar>                     the QUBE-Servo 2 (the default of FixedRateLoop): two
//                                         encoder angles in Measurement<Scalar>, one voltage,
//                                         x = [theta, alpha, theta', alpha'] from StateEstimator,
//                                         the paper's hard constraints |alpha| < 0.5,
//                                         |theta| < 2 rad and a 0.5 rad encoder-glitch bound.
//   MeasuredPositionsShape<NY, NU, Scalar>  any plant that measures NY positions (in
//                                         OutputMeasurement<Scalar, NY>) and takes NU inputs:
//                                         x = [y, filtered dy/dt] (2 NY states), a hard limit
//                                         and a glitch bound per output, set by the user (no
//                                         defaults: a run without them is refused at set-up).
//
// A plant whose state is built differently (a full-state sensor, an observer) gets its own
// shape satisfying LoopPlantShape below; docs/io.md, "Another plant", shows one.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

#include "rlmpc/io/plant_io.hpp"
#include "rlmpc/io/state_estimator.hpp"

namespace rlmpc {

// One read of a plant with NY measured outputs (the generic counterpart of the QUBE's
// Measurement: the loop checks the same status, timestamp and finiteness).
template <typename Scalar, int NY>
struct OutputMeasurement {
  Eigen::Matrix<Scalar, NY, 1> y = Eigen::Matrix<Scalar, NY, 1>::Zero();
  double timestamp = 0.0;
  MeasurementStatus status = MeasurementStatus::Ok;
};

// What FixedRateLoop needs from a shape S (all static, all noexcept on the hot path except
// validate, which runs at set-up):
//   S::Scalar, S::kStates, S::kInputs            the policy's must match
//   S::Measurement, S::Command                   the backend's read() / write_voltage() types
//   S::Settings                                  the per-plant settings (LoopSettings derives from it)
//   S::Estimator(settings), reset(m), update(m)  measurement -> const State&
//   S::Extremes                                  what LoopResult reports (LoopResult derives from it)
//   S::validate(settings, require)               require(bool, "message") for each rule
//   S::finite(m), S::jumped(m, last, settings), S::beyond_limits(m, settings)
//   S::record_extremes(m, extremes), S::command(u), S::zero_command()
template <typename S>
concept LoopPlantShape =
    requires(const typename S::Measurement& m, const typename S::Settings& settings,
             typename S::Estimator& estimator, typename S::Extremes& extremes,
             const Eigen::Matrix<typename S::Scalar, S::kInputs, 1>& u) {
      typename S::Scalar;
      { S::kStates } -> std::convertible_to<int>;
      { S::kInputs } -> std::convertible_to<int>;
      requires std::constructible_from<typename S::Estimator, const typename S::Settings&>;
      estimator.reset(m);
      { estimator.update(m) } -> std::same_as<const Eigen::Matrix<typename S::Scalar, S::kStates, 1>&>;
      { m.timestamp } -> std::convertible_to<double>;
      { m.status } -> std::convertible_to<MeasurementStatus>;
      { S::finite(m) } -> std::same_as<bool>;
      { S::jumped(m, m, settings) } -> std::same_as<bool>;
      { S::beyond_limits(m, settings) } -> std::same_as<bool>;
      S::record_extremes(m, extremes);
      { S::command(u) } -> std::same_as<typename S::Command>;
      { S::zero_command() } -> std::same_as<typename S::Command>;
    };

// ---- The QUBE-Servo 2 --------------------------------------------------------------------------

// Defaults: the paper's hard constraints (alpha_3 = 0.5, beta_3 = 2 rad).
template <typename Scalar = double>
struct QubeLoopSettings {
  Scalar theta_limit = Scalar(2);       // hard constraint on |theta| [rad]
  Scalar alpha_limit = Scalar(0.5);     // hard constraint on |alpha| [rad]
  Scalar max_angle_step = Scalar(0.5);  // a larger change between two samples is a glitch [rad]
  DerivativeFilterSettings<Scalar> estimator{};
};

template <typename Scalar = double>
struct QubeLoopExtremes {
  Scalar max_abs_theta = Scalar(0);  // largest measured |theta| and |alpha| [rad]
  Scalar max_abs_alpha = Scalar(0);
};

template <typename ScalarT = double>
struct QubeShape {
  using Scalar = ScalarT;
  static constexpr int kStates = 4;
  static constexpr int kInputs = 1;
  using Measurement = rlmpc::Measurement<Scalar>;
  using Command = Scalar;  // the motor voltage [V]
  using Settings = QubeLoopSettings<Scalar>;
  using Extremes = QubeLoopExtremes<Scalar>;

  // StateEstimator, built from Settings::estimator.
  struct Estimator : StateEstimator<Scalar> {
    explicit Estimator(const Settings& s) : StateEstimator<Scalar>(s.estimator) {}
  };

  // theta_limit, max_angle_step finite and > 0; 0 < alpha_limit <= pi (alpha is wrapped to
  // (-pi, pi]). The estimator's settings are checked by DerivativeFilter.
  template <typename Require>
  static void validate(const Settings& s, const Require& require) {
    const auto finite_positive = [](Scalar v) { return v > Scalar(0) && std::isfinite(static_cast<double>(v)); };
    require(finite_positive(s.theta_limit), "theta_limit must be finite and > 0");
    require(finite_positive(s.alpha_limit) && static_cast<double>(s.alpha_limit) <= 3.141592653589793,
            "alpha_limit must lie in (0, pi] rad");
    require(finite_positive(s.max_angle_step), "max_angle_step must be finite and > 0");
  }

  [[nodiscard]] static bool finite(const Measurement& m) noexcept {
    return std::isfinite(static_cast<double>(m.theta)) && std::isfinite(static_cast<double>(m.alpha));
  }
  [[nodiscard]] static bool jumped(const Measurement& m, const Measurement& last, const Settings& s) noexcept {
    return std::abs(m.theta - last.theta) > s.max_angle_step || std::abs(m.alpha - last.alpha) > s.max_angle_step;
  }
  [[nodiscard]] static bool beyond_limits(const Measurement& m, const Settings& s) noexcept {
    return std::abs(m.theta) >= s.theta_limit || std::abs(m.alpha) >= s.alpha_limit;
  }
  static void record_extremes(const Measurement& m, Extremes& e) noexcept {
    e.max_abs_theta = std::max(e.max_abs_theta, std::abs(m.theta));
    e.max_abs_alpha = std::max(e.max_abs_alpha, std::abs(m.alpha));
  }
  [[nodiscard]] static Command command(const Eigen::Matrix<Scalar, 1, 1>& u) noexcept { return u(0); }
  [[nodiscard]] static Command zero_command() noexcept { return Scalar(0); }
};

// ---- A plant that measures positions -----------------------------------------------------------

// x = [y_1..y_NY, dy_1/dt..dy_NY/dt]: each output passed through, its velocity from one
// DerivativeFilter (io/state_estimator.hpp; for NY = 2 the QUBE's StateEstimator).
template <typename Scalar, int NY>
class MeasuredPositionsEstimator {
 public:
  using State = Eigen::Matrix<Scalar, 2 * NY, 1>;
  using Measurement = OutputMeasurement<Scalar, NY>;

  explicit MeasuredPositionsEstimator(const DerivativeFilterSettings<Scalar>& settings = {})
      : filters_(make(settings)) {}

  void reset(const Measurement& m) noexcept {
    for (int i = 0; i < NY; ++i) filters_[static_cast<std::size_t>(i)].reset(m.y(i));
    x_ << m.y, Eigen::Matrix<Scalar, NY, 1>::Zero();
  }
  const State& update(const Measurement& m) noexcept {
    x_.template head<NY>() = m.y;
    for (int i = 0; i < NY; ++i) x_(NY + i) = filters_[static_cast<std::size_t>(i)].update(m.y(i));
    return x_;
  }
  [[nodiscard]] const State& state() const noexcept { return x_; }

 private:
  static std::array<DerivativeFilter<Scalar>, NY> make(const DerivativeFilterSettings<Scalar>& s) {
    return [&]<std::size_t... I>(std::index_sequence<I...>) {
      return std::array<DerivativeFilter<Scalar>, NY>{((void)I, DerivativeFilter<Scalar>(s))...};
    }(std::make_index_sequence<NY>{});
  }

  std::array<DerivativeFilter<Scalar>, NY> filters_;
  State x_ = State::Zero();
};

// No defaults for the limits (NaN): every output's hard limit and glitch bound must be set
// (+inf says explicitly that an output has none).
template <int NY, typename Scalar = double>
struct MeasuredPositionsSettings {
  using Output = Eigen::Matrix<Scalar, NY, 1>;
  Output output_limit = Output::Constant(std::numeric_limits<Scalar>::quiet_NaN());     // |y_i| >= this: stop
  Output max_output_step = Output::Constant(std::numeric_limits<Scalar>::quiet_NaN());  // larger jump: glitch
  DerivativeFilterSettings<Scalar> estimator{};
};

template <int NY, typename Scalar = double>
struct MeasuredPositionsExtremes {
  Eigen::Matrix<Scalar, NY, 1> max_abs_output = Eigen::Matrix<Scalar, NY, 1>::Zero();  // largest |y_i|
};

template <int NY, int NU, typename ScalarT = double>
struct MeasuredPositionsShape {
  static_assert(NY >= 1 && NU >= 1, "MeasuredPositionsShape: need at least one output and one input");
  using Scalar = ScalarT;
  static constexpr int kOutputs = NY;
  static constexpr int kStates = 2 * NY;
  static constexpr int kInputs = NU;
  using Measurement = OutputMeasurement<Scalar, NY>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using Command = std::conditional_t<NU == 1, Scalar, Input>;
  using Settings = MeasuredPositionsSettings<NY, Scalar>;
  using Extremes = MeasuredPositionsExtremes<NY, Scalar>;

  struct Estimator : MeasuredPositionsEstimator<Scalar, NY> {
    explicit Estimator(const Settings& s) : MeasuredPositionsEstimator<Scalar, NY>(s.estimator) {}
  };

  // Each output_limit(i) and max_output_step(i) > 0 (+inf allowed: no limit); NaN (unset) or
  // <= 0 is refused with the index named.
  template <typename Require>
  static void validate(const Settings& s, const Require& require) {
    for (int i = 0; i < NY; ++i) {
      require(s.output_limit(i) > Scalar(0), "output_limit(", i,
              ") must be > 0 (+inf: no hard limit; it has no default)");
      require(s.max_output_step(i) > Scalar(0), "max_output_step(", i,
              ") must be > 0 (+inf: no glitch check; it has no default)");
    }
  }

  [[nodiscard]] static bool finite(const Measurement& m) noexcept {
    for (int i = 0; i < NY; ++i) {
      if (!std::isfinite(static_cast<double>(m.y(i)))) return false;
    }
    return true;
  }
  [[nodiscard]] static bool jumped(const Measurement& m, const Measurement& last, const Settings& s) noexcept {
    for (int i = 0; i < NY; ++i) {
      if (std::abs(m.y(i) - last.y(i)) > s.max_output_step(i)) return true;
    }
    return false;
  }
  [[nodiscard]] static bool beyond_limits(const Measurement& m, const Settings& s) noexcept {
    for (int i = 0; i < NY; ++i) {
      if (std::abs(m.y(i)) >= s.output_limit(i)) return true;
    }
    return false;
  }
  static void record_extremes(const Measurement& m, Extremes& e) noexcept {
    e.max_abs_output = e.max_abs_output.cwiseMax(m.y.cwiseAbs());
  }
  [[nodiscard]] static Command command(const Input& u) noexcept {
    if constexpr (NU == 1) {
      return u(0);
    } else {
      return u;
    }
  }
  [[nodiscard]] static Command zero_command() noexcept {
    if constexpr (NU == 1) {
      return Scalar(0);
    } else {
      return Input::Zero();
    }
  }
};

}  // namespace rlmpc
