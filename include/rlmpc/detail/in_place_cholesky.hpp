#pragma once
// Cholesky factorization, triangular inverse and solves on caller-owned storage, as plain
// loops: the set-up of the MPC (mpc/condensed_qp.hpp) and of the QP solver
// (qp/active_set_solver.hpp) without heap or large stack temporaries. Eigen's LLT allocates for
// run-time sizes, and its triangular solves and products with a matrix right-hand side take
// blocking workspace (tens of kB of stack for the paper's MPC, a microcontroller's whole stack).
// O(n^3) set-up work for n of a few hundred at most; never on a control step.

#include <cmath>

namespace rlmpc::detail {

// L with L L' = H from H's lower triangle into l's lower triangle (l's upper triangle zero).
// Returns false if a pivot d_j = H(j, j) - |L(j, 0..j-1)|^2 is not above pivot_floor (H not
// numerically positive definite); l is then partly written. h and l must not alias.
template <typename Scalar, typename Source, typename Factor>
bool cholesky_lower(const Source& h, Factor& l, int n, Scalar pivot_floor) {
  l.setZero();
  for (int j = 0; j < n; ++j) {
    const Scalar d = h(j, j) - l.row(j).head(j).squaredNorm();
    if (!(d > pivot_floor)) return false;
    l(j, j) = std::sqrt(d);
    for (int i = j + 1; i < n; ++i) {
      l(i, j) = (h(i, j) - l.row(i).head(j).dot(l.row(j).head(j))) / l(j, j);
    }
  }
  return true;
}

// b = (L L')^{-1} b for the factor of cholesky_lower (b a vector view of length n, contiguous
// or not): forward substitution by columns of L, then back substitution by dot products with
// them (both read L's columns contiguously).
template <typename Scalar, typename Factor, typename Rhs>
void cholesky_solve_in_place(const Factor& l, int n, Rhs&& b) {
  for (int k = 0; k < n; ++k) {
    const Scalar y = b(k) / l(k, k);
    b(k) = y;
    for (int i = k + 1; i < n; ++i) b(i) -= y * l(i, k);
  }
  for (int i = n - 1; i >= 0; --i) {
    Scalar s = b(i);
    for (int k = i + 1; k < n; ++k) s -= l(k, i) * b(k);
    b(i) = s / l(i, i);
  }
}

// L^{-1} in place (l lower triangular on entry and exit), column by column from the left:
// column j of L^{-1} needs only L's columns j..n-1, still intact, and its own entries above i.
template <typename Scalar, typename Factor>
void invert_lower_in_place(Factor& l, int n) {
  for (int j = 0; j < n; ++j) {
    const Scalar inverse_pivot = Scalar(1) / l(j, j);
    for (int i = j + 1; i < n; ++i) {
      Scalar s = l(i, j) * inverse_pivot;  // k = j: L(i, j) Li(j, j), read before overwritten
      for (int k = j + 1; k < i; ++k) s += l(i, k) * l(k, j);
      l(i, j) = -s / l(i, i);
    }
    l(j, j) = inverse_pivot;
  }
}

// Li' Li in place over Li = L^{-1} (lower on entry; on exit the full symmetric (L L')^{-1}):
// entry (i, j), i <= j, sums k >= j of Li(k, i) Li(k, j). The strict upper triangle is free,
// so it takes the off-diagonal entries first (they read the diagonal), then the diagonal (each
// reads only its own column), then the lower triangle is copied from the upper.
template <typename Scalar, typename Factor>
void lower_inverse_gram_in_place(Factor& l, int n) {
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < j; ++i) {
      Scalar s = Scalar(0);
      for (int k = j; k < n; ++k) s += l(k, i) * l(k, j);
      l(i, j) = s;
    }
  }
  for (int j = 0; j < n; ++j) {
    Scalar s = Scalar(0);
    for (int k = j; k < n; ++k) s += l(k, j) * l(k, j);
    l(j, j) = s;
  }
  for (int j = 0; j < n; ++j) {
    for (int i = j + 1; i < n; ++i) l(i, j) = l(j, i);
  }
}

}  // namespace rlmpc::detail
