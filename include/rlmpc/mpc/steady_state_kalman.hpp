// Steady-state Kalman filter (current-estimate form) for x(k+1) = A x + B u + w, y = C x + v,
// cov(w) = W, cov(v) = V: the estimator of the offset-free MPC (mpc/offset_free_mpc.hpp), where
// x is the state augmented with the disturbance. The predicted-covariance Riccati equation
//   P = A P A' - A P C' (C P C' + V)^-1 C P A' + W
// is iterated once at construction from P = W until the relative change is below `tolerance`
// (the pattern of control/lqr_network.hpp's discrete_lqr_gain); the filter gain is
//   L = P C' (C P C' + V)^-1.
// Per step, allocation-free and noexcept:
//   correct:  x(k|k) = x(k|k-1) + L (y - C x(k|k-1))
//   predict:  x(k+1|k) = A x(k|k) + B u(k)
// Set-up throws std::invalid_argument (non-finite data, W not symmetric PSD, V not symmetric
// PD) or std::runtime_error (the iteration does not converge: (C, A) not detectable, or a
// marginally stable mode that W does not excite, e.g. a disturbance state with zero noise).
#pragma once

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"

namespace rlmpc {

template <int NA, int NU, int NY, typename Scalar = double>
class SteadyStateKalman {
 public:
  using StateMatrix = Eigen::Matrix<Scalar, NA, NA>;
  using InputMatrix = Eigen::Matrix<Scalar, NA, NU>;
  using OutputMatrix = Eigen::Matrix<Scalar, NY, NA>;
  using NoiseMatrix = Eigen::Matrix<Scalar, NY, NY>;
  using Gain = Eigen::Matrix<Scalar, NA, NY>;
  using State = Eigen::Matrix<Scalar, NA, 1>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using Output = Eigen::Matrix<Scalar, NY, 1>;

  SteadyStateKalman(const StateMatrix& a, const InputMatrix& b, const OutputMatrix& c,
                    const StateMatrix& w, const NoiseMatrix& v, int max_iterations = 100000,
                    Scalar tolerance = Scalar(1e-12))
      : a_(a), b_(b), c_(c) {
    require(a.allFinite() && b.allFinite() && c.allFinite(), "A, B and C must be finite");
    require(w.allFinite() && symmetric(w) && psd(w),
            "the process noise covariance W must be finite, symmetric positive semidefinite");
    require(v.allFinite() && symmetric(v) && Eigen::LLT<NoiseMatrix>(v).info() == Eigen::Success,
            "the measurement noise covariance V must be finite, symmetric positive definite");
    require(max_iterations > 0 && std::isfinite(tolerance) && tolerance > 0,
            "max_iterations and tolerance must be > 0");
    StateMatrix p = w;
    for (int i = 0; i < max_iterations; ++i) {
      const NoiseMatrix s = c * p * c.transpose() + v;
      const Eigen::Matrix<Scalar, NA, NY> apc = a * p * c.transpose();
      StateMatrix next = a * p * a.transpose() - apc * Eigen::LLT<NoiseMatrix>(s).solve(apc.transpose()) + w;
      next = (Scalar(0.5) * (next + next.transpose())).eval();
      if (!next.allFinite()) break;
      const Scalar change = (next - p).cwiseAbs().maxCoeff();
      p = next;
      if (change <= tolerance * p.cwiseAbs().maxCoeff()) {
        covariance_ = p;
        iterations_ = i + 1;
        const NoiseMatrix sc = c * p * c.transpose() + v;
        gain_ = Eigen::LLT<NoiseMatrix>(sc).solve(c * p).transpose();  // P C' S^-1 (S, P sym.)
        return;
      }
    }
    RLMPC_THROW(std::runtime_error,
        "SteadyStateKalman: the Riccati iteration did not converge (is (C, A) detectable, and "
        "does W excite every marginally stable mode, e.g. each disturbance state?)");
  }

  // x(k|k) from the prediction x(k|k-1) and the measurement y. Allocation-free.
  void correct(const State& prior, const Output& y, State& posterior) const noexcept {
    posterior = prior;
    posterior.noalias() += gain_ * (y - c_ * prior);
  }
  // x(k+1|k) from x(k|k) and the applied input. Allocation-free.
  void predict(const State& posterior, const Input& u, State& prior) const noexcept {
    prior.noalias() = a_ * posterior;
    prior.noalias() += b_ * u;
  }

  [[nodiscard]] const Gain& gain() const { return gain_; }                 // L
  [[nodiscard]] const StateMatrix& covariance() const { return covariance_; }  // P (predicted)
  [[nodiscard]] int iterations() const { return iterations_; }
  [[nodiscard]] const StateMatrix& a() const { return a_; }
  [[nodiscard]] const InputMatrix& b() const { return b_; }
  [[nodiscard]] const OutputMatrix& c() const { return c_; }

 private:
  static void require(bool ok, const char* what) {
    if (!ok) RLMPC_THROW_DETAIL(std::invalid_argument, what, detail::message("SteadyStateKalman: ", what));
  }
  template <typename M>
  static bool symmetric(const M& m) {
    const Scalar scale = m.cwiseAbs().maxCoeff() + Scalar(1);
    return (m - m.transpose()).cwiseAbs().maxCoeff() <=
           Scalar(64) * std::numeric_limits<Scalar>::epsilon() * scale;
  }
  static bool psd(const StateMatrix& m) {
    const Eigen::LDLT<StateMatrix> ldlt(m);
    return ldlt.info() == Eigen::Success && ldlt.isPositive();
  }

  StateMatrix a_;
  InputMatrix b_;
  OutputMatrix c_;
  Gain gain_ = Gain::Zero();
  StateMatrix covariance_ = StateMatrix::Zero();
  int iterations_ = 0;
};

}  // namespace rlmpc
