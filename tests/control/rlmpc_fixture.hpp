// Test fixture for the RLMPC tests: a hand-built "NNMPC" network that is an LQR tracking
// controller saturating smoothly at 12 V, u = 12 tanh(-K (x - [c0, 0, 0, 0]) / 12), written as a
// 10-H-1 ReLU/tanh Mlp (two ReLU units carry +v and -v, v = -K x + K_0 c0). K is the discrete LQR
// gain of the nominal QUBE (ZOH, Ts = 0.01 s, Q = diag(5, 5, 0, 0), R = 0.5) from a Riccati
// iteration, independent of the library's MPC. It stabilises the plant, so the supervisor really
// reaches Training, without depending on the shipped NNMPC weights.
#pragma once

#include <Eigen/Dense>

#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/zoh_discretization.hpp"
#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/rl/ddpg.hpp"

namespace rlmpc::test {

inline Eigen::Matrix<double, 1, 4> qube_lqr_gain() {
  const QubeServo2<double> qube;
  const auto model = discretize_zoh(qube.linearized(), 0.01);
  const Eigen::Matrix4d& a = model.A;
  const Eigen::Vector4d b = model.B;
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q.diagonal() << 5, 5, 0, 0;
  const double r = 0.5;
  Eigen::Matrix4d p = q;
  for (int i = 0; i < 5000; ++i) {
    const double s = r + b.dot(p * b);
    const Eigen::RowVector4d k = (b.transpose() * p * a) / s;
    p = q + a.transpose() * p * a - (a.transpose() * p * b) * k;
  }
  return (b.transpose() * p * a) / (r + b.dot(p * b));
}

// The LQR-as-network of the header comment; `Hidden` >= 2 (unused units stay dead).
template <typename Scalar, int Hidden = 32>
DdpgActor<Scalar, 10, 1, Hidden> lqr_network(Scalar bound = Scalar(12)) {
  DdpgActor<Scalar, 10, 1, Hidden> net;
  const Eigen::Matrix<double, 1, 4> k = qube_lqr_gain();
  auto w0 = net.template weights<0>();
  w0.setZero();
  for (int j = 0; j < 4; ++j) {
    w0(0, j) = static_cast<Scalar>(-k(j));
    w0(1, j) = static_cast<Scalar>(k(j));
  }
  w0(0, 4) = static_cast<Scalar>(k(0));  // + K_0 c0
  w0(1, 4) = static_cast<Scalar>(-k(0));
  net.template bias<0>().setZero();
  auto w1 = net.template weights<1>();
  w1.setZero();
  w1(0, 0) = Scalar(1) / bound;
  w1(0, 1) = Scalar(-1) / bound;
  net.template bias<1>().setZero();
  net.output_scale().setConstant(bound);
  return net;
}

}  // namespace rlmpc::test
