// Linear time-invariant models with compile-time sizes: x' = A_s x + B_s u (continuous) and
// x(k+1) = A x(k) + B u(k) (discrete, sample time Ts). Paper: "Model Predictive Control and
// Suboptimal Performance", equation (1), and "Dynamic Model" (A_s, B_s).
#pragma once

#include <Eigen/Core>

namespace rlmpc {

// Continuous-time LTI model x' = A x + B u with NX states and NU inputs.
template <int NX, int NU, typename Scalar = double>
struct ContinuousLtiModel {
  static constexpr int kStates = NX;
  static constexpr int kInputs = NU;
  using StateMatrix = Eigen::Matrix<Scalar, NX, NX>;
  using InputMatrix = Eigen::Matrix<Scalar, NX, NU>;

  StateMatrix A = StateMatrix::Zero();
  InputMatrix B = InputMatrix::Zero();
};

// Discrete-time LTI model x(k+1) = A x(k) + B u(k), obtained with sample time `sample_time`.
template <int NX, int NU, typename Scalar = double>
struct DiscreteLtiModel {
  static constexpr int kStates = NX;
  static constexpr int kInputs = NU;
  using StateMatrix = Eigen::Matrix<Scalar, NX, NX>;
  using InputMatrix = Eigen::Matrix<Scalar, NX, NU>;
  using State = Eigen::Matrix<Scalar, NX, 1>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;

  StateMatrix A = StateMatrix::Identity();
  InputMatrix B = InputMatrix::Zero();
  Scalar sample_time = Scalar(0);

  // One step of the recursion; allocation-free.
  [[nodiscard]] State next(const State& x, const Input& u) const { return A * x + B * u; }

  // The same model in another scalar type (e.g. a double design used by a float controller).
  template <typename Other>
  [[nodiscard]] DiscreteLtiModel<NX, NU, Other> cast() const {
    return {A.template cast<Other>(), B.template cast<Other>(), static_cast<Other>(sample_time)};
  }
};

}  // namespace rlmpc
