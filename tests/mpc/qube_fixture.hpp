// Shared by the mpc tests: the paper's discrete QUBE-Servo 2 model (Ts = 0.01 s) and a random
// generator for states and windows.
#pragma once

#include <random>

#include <Eigen/Core>

#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"

namespace rlmpc::test {

template <typename Scalar = double>
inline DiscreteLtiModel<4, 1, Scalar> qube_discrete_model() {
  const QubeServo2<double> plant;
  return discretize_zoh(plant.linearized(), 0.01).template cast<Scalar>();
}

template <typename Matrix>
Matrix random_matrix(std::mt19937& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> d(-scale, scale);
  Matrix m;
  for (int j = 0; j < m.cols(); ++j) {
    for (int i = 0; i < m.rows(); ++i) m(i, j) = static_cast<typename Matrix::Scalar>(d(rng));
  }
  return m;
}

}  // namespace rlmpc::test
