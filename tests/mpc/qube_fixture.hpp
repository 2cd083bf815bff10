// Shared by the mpc tests: the paper's discrete QUBE-Servo 2 model (Ts = 0.01 s), its MPC and
// DRMPC types, a random generator for states and windows and an independent Riccati recursion.
#pragma once

#include <random>

#include <Eigen/Core>
#include <Eigen/LU>  // inverse() of the 1 x 1 Riccati term

#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/mpc/drmpc.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/mpc_settings.hpp"

namespace rlmpc::test {

// The paper's horizon, MPC and DRMPC (factor 10), one soft state bound.
inline constexpr int kN = 50;
using PaperMpc = Mpc<4, 1, kN, double, 1>;
using PaperDrmpc = Drmpc<4, 1, kN, 10, double, 1>;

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

// Finite-horizon LQ tracking by dynamic programming, independent of the condensing:
// V_i(x) = x'P_i x + 2 p_i'x + const, V_N from the last stage weight, and
// u(i) = -(R + B'P B)^{-1} (B'P A x + B'p) with P, p of step i + 1.
template <int kN>
Eigen::Matrix<double, 1, 1> riccati_first_move(const DiscreteLtiModel<4, 1>& m,
                                               const MpcSettings<4, 1, double, 1>& s,
                                               const Eigen::Vector4d& x0,
                                               const Eigen::Matrix<double, 4, kN + 1>& window) {
  auto weight = [&](int i) {
    const bool paper = s.alignment == CostAlignment::PaperEquation;
    Eigen::Matrix4d w = Eigen::Matrix4d::Zero();
    if (i < kN || !paper) w += s.state_weight;
    if (i == kN) w += s.terminal_weight;
    return w;
  };
  Eigen::Matrix4d P = weight(kN);
  Eigen::Vector4d p = -P * window.col(kN);
  Eigen::Matrix<double, 1, 4> K;
  double k = 0;
  for (int i = kN - 1; i >= 0; --i) {
    const Eigen::Matrix<double, 1, 1> S = s.input_weight + m.B.transpose() * P * m.B;
    K = S.inverse() * m.B.transpose() * P * m.A;
    k = (S.inverse() * m.B.transpose() * p)(0);
    const Eigen::Matrix4d closed = m.A - m.B * K;
    const Eigen::Matrix4d W = i >= 1 ? weight(i) : Eigen::Matrix4d::Zero();
    const Eigen::Matrix4d P_next = W + m.A.transpose() * P * closed;
    p = -W * window.col(i) + closed.transpose() * p;
    P = 0.5 * (P_next + P_next.transpose());
  }
  return -(K * x0) - Eigen::Matrix<double, 1, 1>(k);
}

}  // namespace rlmpc::test
