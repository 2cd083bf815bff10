// Stabilisability of a discrete LTI model x(k+1) = A x(k) + B u(k) (paper: equation (1); an MPC
// can only keep the state bounded if every mode it cannot move decays on its own).
//
// The test splits the state space into the part the input reaches and the rest (the
// controllability staircase): an orthonormal basis Q = [Q1 Q2] whose first r columns span the
// reachable subspace R = range[B, AB, ..., A^(NX-1) B]. A maps R into itself, so in that basis
// A = [A11 A12; 0 A22], and the eigenvalues of A22 = Q2' A Q2 are exactly the modes the input
// cannot move. (A, B) is stabilisable iff the spectral radius of A22 is below 1 (the
// Popov-Belevitch-Hautus condition, without computing eigenvalues).
//
// Why not eigenvalues: the PBH test with Eigen::EigenSolver and a complex QR cost ~9 s of g++ 12
// compile time in every file that constructs an Mpc (docs/architecture.md, "Build time"). This
// version uses only fixed-size NX x NX arithmetic in double: Gram-Schmidt with pivoting and
// re-orthogonalisation for the basis, and repeated squaring for the spectral radius,
// rho(M) = lim ||M^k||^(1/k), where every ||M^k||_F^(1/k) is an upper bound of rho(M).
// Set-up code: runs once (e.g. in the Mpc constructor), allocates nothing, never on the hot path.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <Eigen/Core>

#include "rlmpc/model/lti_model.hpp"

namespace rlmpc {

// Settings of the test. The uncontrollable part counts as not asymptotically stable when its
// spectral radius is >= 1 - stability_margin; a direction counts as reached when its component
// orthogonal to the directions already found is above rank_tolerance times its length.
struct StabilizabilityTolerances {
  double stability_margin = 1e-9;
  double rank_tolerance = 1e-9;
};

// The part of the state the input cannot move, when it does not decay on its own.
struct UncontrollablePart {
  int dimension = 0;             // NX - dim(reachable subspace)
  double spectral_radius = 0.0;  // of A22; NaN for a non-finite model
};

namespace detail {

// An orthonormal basis grown one direction at a time (columns 0..rank-1 of q).
template <int NX>
struct OrthonormalBasis {
  Eigen::Matrix<double, NX, NX> q = Eigen::Matrix<double, NX, NX>::Zero();
  int rank = 0;

  // v minus its projection on the basis, twice ("twice is enough": Giraud, Langou and
  // Rozloznik 2005), so that the basis stays orthonormal to rounding even for nearly dependent
  // candidates.
  [[nodiscard]] Eigen::Matrix<double, NX, 1> residual(Eigen::Matrix<double, NX, 1> v) const {
    for (int pass = 0; pass < 2; ++pass) {
      for (int j = 0; j < rank; ++j) v -= q.col(j).dot(v) * q.col(j);
    }
    return v;
  }

  // Adds the candidates' new directions, the one with the largest relative residual first
  // (column pivoting), while one is above the tolerance. Returns how many were added.
  template <int NC>
  int add(Eigen::Matrix<double, NX, NC> candidates, double tolerance) {
    int added = 0;
    Eigen::Matrix<double, 1, NC> length = candidates.colwise().norm();
    while (rank < NX) {
      int best = -1;
      double best_ratio = tolerance;
      Eigen::Matrix<double, NX, 1> best_residual = Eigen::Matrix<double, NX, 1>::Zero();
      for (int c = 0; c < NC; ++c) {
        if (!(length(c) > 0.0)) continue;
        const Eigen::Matrix<double, NX, 1> r = residual(candidates.col(c));
        const double ratio = r.norm() / length(c);
        if (ratio > best_ratio) {
          best = c;
          best_ratio = ratio;
          best_residual = r;
        }
      }
      if (best < 0) break;
      q.col(rank++) = best_residual.normalized();
      length(best) = 0.0;  // used
      ++added;
    }
    return added;
  }
};

// Spectral radius by repeated squaring: M_{j+1} = (M_j / s_j)^2, so that
// ||M^(2^j)|| = exp(L_j) ||M_j|| with L_{j+1} = 2 (L_j + log s_j), and
// rho <= ||M^(2^j)||_F^(2^-j) for every j, the bound tightening to rho as j grows (a Jordan
// block of size p adds a factor (2^j)^((p-1) / 2^j), 1 + 4e-17 p at j = 60). Rounding in step i
// enters the bound divided by 2^i, so the result is accurate to a few ulps of rho.
template <int NX>
[[nodiscard]] double spectral_radius(Eigen::Matrix<double, NX, NX> m) {
  double bound = std::numeric_limits<double>::infinity();
  double log_scale = 0.0;  // L_j
  double power = 1.0;      // 2^j
  for (int j = 0; j <= 60; ++j) {
    // ||m|| as largest * ||m / largest||: the Frobenius norm of entries above ~1e154 would
    // overflow (and m / inf would look nilpotent).
    const double largest = m.cwiseAbs().maxCoeff();
    if (!(largest > 0.0)) return largest == 0.0 ? 0.0 : std::numeric_limits<double>::quiet_NaN();
    if (!std::isfinite(largest)) return std::numeric_limits<double>::quiet_NaN();
    const Eigen::Matrix<double, NX, NX> scaled = m / largest;
    const double scaled_norm = scaled.norm();
    const double log_norm = std::log(largest) + std::log(scaled_norm);
    bound = std::min(bound, std::exp((log_scale + log_norm) / power));
    log_scale = 2.0 * (log_scale + log_norm);
    power *= 2.0;
    const Eigen::Matrix<double, NX, NX> normalized = scaled / scaled_norm;
    m.noalias() = normalized * normalized;
  }
  return bound;
}

}  // namespace detail

// The uncontrollable part of (A, B) when its spectral radius is >= 1 - stability_margin (the
// model is not stabilisable), or nothing if (A, B) is stabilisable. A non-finite model returns
// a part with NaN spectral radius.
template <int NX, int NU, typename Scalar>
[[nodiscard]] std::optional<UncontrollablePart> uncontrollable_unstable_part(
    const DiscreteLtiModel<NX, NU, Scalar>& model, const StabilizabilityTolerances& tol = {}) {
  using Square = Eigen::Matrix<double, NX, NX>;
  const Square a = model.A.template cast<double>();
  const Eigen::Matrix<double, NX, NU> b = model.B.template cast<double>();
  if (!a.allFinite() || !b.allFinite()) {
    return UncontrollablePart{NX, std::numeric_limits<double>::quiet_NaN()};
  }
  // The reachable subspace: range(B), then A applied to each direction found last, until no
  // new direction appears (R_{k+1} = R_k + A R_k, at most NX rounds).
  detail::OrthonormalBasis<NX> basis;
  int first_new = 0;
  int new_directions = basis.add(b, tol.rank_tolerance);
  while (new_directions > 0 && basis.rank < NX) {
    Square images = Square::Zero();
    for (int j = 0; j < new_directions; ++j) images.col(j) = a * basis.q.col(first_new + j);
    first_new = basis.rank;
    new_directions = basis.add(images, tol.rank_tolerance);
  }
  const int reachable = basis.rank;
  if (reachable == NX) return std::nullopt;
  // Complete the basis with the unit vectors; A22 = Q2' A Q2 sits in the lower right of Q' A Q.
  basis.add(Square::Identity().eval(), tol.rank_tolerance);
  Square a22 = basis.q.transpose() * a * basis.q;
  // Zero the rows and columns of the reachable part: the eigenvalues are those of A22 and
  // `reachable` zeros. (Coefficient by coefficient: g++ 12 with AVX-512 reports false
  // -Warray-bounds on a runtime-sized block of a 2 x 2 matrix.)
  for (int i = 0; i < NX; ++i) {
    for (int j = 0; j < NX; ++j) {
      if (i < reachable || j < reachable) a22(i, j) = 0.0;
    }
  }
  const double radius = detail::spectral_radius<NX>(a22);
  if (radius < 1.0 - tol.stability_margin) return std::nullopt;
  return UncontrollablePart{NX - reachable, radius};
}

template <int NX, int NU, typename Scalar>
[[nodiscard]] bool is_stabilizable(const DiscreteLtiModel<NX, NU, Scalar>& model,
                                   const StabilizabilityTolerances& tol = {}) {
  return !uncontrollable_unstable_part(model, tol).has_value();
}

}  // namespace rlmpc
