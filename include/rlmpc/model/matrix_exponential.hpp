// The matrix exponential e^M of a small square matrix, by scaling and squaring a Taylor series:
//   e^M = (e^{M / 2^s})^{2^s}  with s the smallest integer such that ||M / 2^s||_inf <= 1/2,
// and e^X summed term by term until a term no longer changes the sum in double precision.
//
// Why not Eigen's unsupported MatrixFunctions (Pade 13 with an LU solve): it drags the
// eigenvalue and Schur machinery into every translation unit that discretizes a model, and each
// fixed size instantiated cost about 20 s of compile time (release) and over a minute under the
// sanitizers, for matrices that are 2x2 to 5x5 and evaluated once at set-up. The series needs
// only products of the fixed-size type. Accuracy: with ||X|| <= 1/2 the truncation error is
// below 1e-17 relative after at most 17 terms; the s squarings grow the rounding error of e^X,
// which stays at a few ulps for the matrices of a discretization (||A T|| of order 1;
// tests/model/test_matrix_exponential.cpp checks closed forms and e^M e^-M = I).
#pragma once

#include <cmath>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"

namespace rlmpc {

// Returns e^m. Throws std::invalid_argument if m is not square or has NaN/Inf entries.
// Set-up code: allocates nothing for fixed sizes.
template <int N>
[[nodiscard]] Eigen::Matrix<double, N, N> matrix_exponential(const Eigen::Matrix<double, N, N>& m) {
  using Matrix = Eigen::Matrix<double, N, N>;
  if (m.rows() != m.cols()) RLMPC_THROW(std::invalid_argument, "matrix_exponential: the matrix must be square");
  if (!m.allFinite()) RLMPC_THROW(std::invalid_argument, "matrix_exponential: the matrix contains NaN or Inf");
  const auto inf_norm = [](const Matrix& x) { return x.cwiseAbs().rowwise().sum().maxCoeff(); };
  const double norm = m.size() == 0 ? 0.0 : inf_norm(m);
  int squarings = 0;
  if (norm > 0.5) {
    int exponent = 0;
    std::frexp(norm / 0.5, &exponent);  // norm / 0.5 = f 2^exponent with f in [0.5, 1)
    squarings = exponent;
  }
  const Matrix x = m / std::ldexp(1.0, squarings);
  const Matrix identity = Matrix::Identity(m.rows(), m.cols());
  Matrix sum = identity;
  Matrix term = identity;
  constexpr int kMaxTerms = 30;  // ||X|| <= 1/2: the terms fall below 1e-17 relative by k = 17
  for (int k = 1; k <= kMaxTerms; ++k) {
    term = (term * x) / static_cast<double>(k);
    sum += term;
    if (inf_norm(term) <= 1e-17 * inf_norm(sum)) break;
  }
  for (int i = 0; i < squarings; ++i) sum = (sum * sum).eval();
  return sum;
}

}  // namespace rlmpc
