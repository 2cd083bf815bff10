// Stabilisability of a discrete LTI model x(k+1) = A x(k) + B u(k) (paper: equation (1); the
// MPC of "Model Predictive Control and Suboptimal Performance" can only keep the state bounded
// if every mode it cannot move decays on its own). The Popov-Belevitch-Hautus test: (A, B) is
// stabilisable iff rank [A - lambda I, B] = NX for every eigenvalue lambda of A with
// |lambda| >= 1. Set-up code: runs once (e.g. in the Mpc constructor) in double on dynamic
// temporaries, so it allocates; never on the hot path.
#pragma once

#include <complex>
#include <limits>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "rlmpc/model/lti_model.hpp"

namespace rlmpc {

// Settings of the PBH test. An eigenvalue counts as not asymptotically stable when
// |lambda| >= 1 - stability_margin; a column-pivoted QR pivot counts as zero below
// rank_tolerance times the largest pivot of [A - lambda I, B].
struct StabilizabilityTolerances {
  double stability_margin = 1e-9;
  double rank_tolerance = 1e-9;
};

// The first eigenvalue of A with |lambda| >= 1 (within the margin) that B cannot move
// (rank [A - lambda I, B] < NX), or nothing if (A, B) is stabilisable. Also returns an
// eigenvalue (NaN) when A's eigenvalues cannot be computed (non-finite A, B).
template <int NX, int NU, typename Scalar>
[[nodiscard]] std::optional<std::complex<double>> uncontrollable_unstable_mode(
    const DiscreteLtiModel<NX, NU, Scalar>& model, const StabilizabilityTolerances& tol = {}) {
  using Dense = Eigen::MatrixXd;
  using ComplexDense = Eigen::MatrixXcd;
  const Dense a = model.A.template cast<double>();
  const Dense b = model.B.template cast<double>();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!a.allFinite() || !b.allFinite()) return std::complex<double>(nan, nan);
  const Eigen::EigenSolver<Dense> eigen(a, /*computeEigenvectors=*/false);
  if (eigen.info() != Eigen::Success) return std::complex<double>(nan, nan);
  const Eigen::Index n = a.rows();
  ComplexDense pbh(n, n + b.cols());
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> lambda = eigen.eigenvalues()(i);
    if (std::abs(lambda) < 1.0 - tol.stability_margin) continue;
    pbh.leftCols(n) = a.cast<std::complex<double>>();
    pbh.leftCols(n).diagonal().array() -= lambda;
    pbh.rightCols(b.cols()) = b.cast<std::complex<double>>();
    Eigen::ColPivHouseholderQR<ComplexDense> qr(pbh.rows(), pbh.cols());
    qr.setThreshold(tol.rank_tolerance);
    qr.compute(pbh);
    if (qr.rank() < n) return lambda;
  }
  return std::nullopt;
}

template <int NX, int NU, typename Scalar>
[[nodiscard]] bool is_stabilizable(const DiscreteLtiModel<NX, NU, Scalar>& model,
                                   const StabilizabilityTolerances& tol = {}) {
  return !uncontrollable_unstable_mode(model, tol).has_value();
}

}  // namespace rlmpc
