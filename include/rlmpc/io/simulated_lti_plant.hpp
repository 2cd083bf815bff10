// A simulated linear plant behind the PlantIo interface of MeasuredPositionsShape
// (io/loop_plant_shape.hpp): x' = A x + B u (a ContinuousLtiModel), y = C x measured, u held
// between writes (zero-order hold) and saturated at +-input_limit, a disabled amplifier
// applying u = 0. It lets FixedRateLoop run any LTI plant without hardware, e.g. the double
// integrator of examples/double_integrator.cpp; SimulatedQube (io/simulated_qube.hpp) is the
// QUBE's counterpart with friction, quantization, noise, delay and injected faults.
//
// The state is integrated lazily up to the clock's time whenever the plant is touched, with
// RK4 in steps of at most max_integration_step (exact for a double integrator under a held
// input, whose solution is a quadratic in t).
//
// Besides the concept: reset(x0), true_state(), applied_input(), amplifier_enabled().
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/io/loop_clock.hpp"
#include "rlmpc/io/loop_plant_shape.hpp"
#include "rlmpc/io/plant_io.hpp"
#include "rlmpc/model/lti_model.hpp"
#include "rlmpc/model/rk4.hpp"

namespace rlmpc {

template <int NX, int NU, int NY, typename Scalar = double>
struct SimulatedLtiPlantSettings {
  ContinuousLtiModel<NX, NU, Scalar> model{};
  // y = C x; default: the first NY states.
  Eigen::Matrix<Scalar, NY, NX> output = Eigen::Matrix<Scalar, NY, NX>::Identity();
  double max_integration_step = 0.001;  // RK4 step bound [s]
  Scalar input_limit = Scalar(15);      // saturation of every input component
};

template <int NX, int NU, int NY, typename ScalarT = double, typename Clock = SimulatedClock>
  requires LoopClock<Clock>
class SimulatedLtiPlant {
 public:
  using Scalar = ScalarT;
  using State = Eigen::Matrix<Scalar, NX, 1>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using Shape = MeasuredPositionsShape<NY, NU, Scalar>;  // the loop's plant shape for it
  using Measurement = typename Shape::Measurement;
  using Command = typename Shape::Command;
  using Settings = SimulatedLtiPlantSettings<NX, NU, NY, Scalar>;

  // Throws std::invalid_argument on a non-finite model or output matrix, a non-positive or
  // non-finite integration step or input limit. Starts at x = 0, amplifier enabled.
  explicit SimulatedLtiPlant(const Settings& settings = {}, Clock clock = Clock{})
      : settings_(settings), clock_(clock) {
    const auto& s = settings_;
    if (!s.model.A.allFinite() || !s.model.B.allFinite() || !s.output.allFinite()) {
      RLMPC_THROW(std::invalid_argument, "SimulatedLtiPlant: model.A, model.B and output must be finite");
    }
    if (!(s.max_integration_step > 0) || !std::isfinite(s.max_integration_step)) {
      RLMPC_THROW(std::invalid_argument, "SimulatedLtiPlant: max_integration_step must be finite and > 0");
    }
    if (!(s.input_limit > 0) || !std::isfinite(static_cast<double>(s.input_limit))) {
      RLMPC_THROW(std::invalid_argument, "SimulatedLtiPlant: input_limit must be finite and > 0");
    }
    reset(State::Zero());
  }

  // ---- PlantIo (of Shape) --------------------------------------------------------------------

  [[nodiscard]] Measurement read() noexcept {
    const double t = clock_.now();
    sync(t);
    Measurement m;
    m.y = settings_.output * x_;
    m.timestamp = t;
    return m;
  }

  // Saturates each component to +-input_limit. A non-finite command is refused (0 applied,
  // DeviceError returned).
  IoStatus write_voltage(const Command& u) noexcept {
    sync(clock_.now());
    Input v;
    if constexpr (NU == 1) {
      v(0) = u;
    } else {
      v = u;
    }
    if (!v.allFinite()) {
      applied_.setZero();
      return IoStatus::DeviceError;
    }
    applied_ = v.cwiseMax(-settings_.input_limit).cwiseMin(settings_.input_limit);
    return IoStatus::Ok;
  }

  IoStatus enable_amplifier() noexcept {
    sync(clock_.now());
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

  // ---- Programmatic API ------------------------------------------------------------------------

  // Puts the plant at x0 now, 0 applied, amplifier enabled.
  void reset(const State& x0) noexcept {
    x_ = x0;
    time_ = clock_.now();
    applied_.setZero();
    amplifier_enabled_ = true;
  }

  [[nodiscard]] const State& true_state() noexcept {
    sync(clock_.now());
    return x_;
  }
  [[nodiscard]] const Input& applied_input() const noexcept { return applied_; }
  [[nodiscard]] bool amplifier_enabled() const noexcept { return amplifier_enabled_; }
  [[nodiscard]] const Settings& settings() const noexcept { return settings_; }
  [[nodiscard]] Clock& clock() noexcept { return clock_; }

 private:
  struct Dynamics {
    const ContinuousLtiModel<NX, NU, Scalar>* model;
    [[nodiscard]] State derivative(const State& x, const Input& u) const { return model->A * x + model->B * u; }
  };

  void sync(double t) noexcept {
    if (!(t > time_)) return;
    const double duration = t - time_;
    const int substeps = std::max(1, static_cast<int>(std::ceil(duration / settings_.max_integration_step - 1e-9)));
    const Input u = amplifier_enabled_ ? applied_ : Input::Zero();
    x_ = rk4_integrate(Dynamics{&settings_.model}, x_, u, static_cast<Scalar>(duration), substeps);
    time_ = t;
  }

  Settings settings_;
  Clock clock_;
  State x_ = State::Zero();
  double time_ = 0.0;
  Input applied_ = Input::Zero();
  bool amplifier_enabled_ = true;
};

}  // namespace rlmpc
