// The KKT residuals of an MPC's last QP, from the QP's data and the MPC's solution and
// multipliers, evaluated in double whatever the MPC's scalar (an independent check of a float
// solve, not one with the solver's own rounding).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "rlmpc/qp/constraint_state.hpp"

namespace rlmpc::test {

struct Kkt {
  double stationarity = 0;  // ||H z + f + y_b + A' y_c||_inf / (1 + ||f||_inf)
  double primal = 0;        // largest bound or row violation
  double dual = 0;          // largest multiplier of the wrong sign
  double complementarity = 0;  // largest |y_i| * distance of constraint i from its bound
  double multiplier = 0;       // largest |y_i| (the scale of the dual residuals)
};

// KKT residuals of the MPC's last QP from its data (H, f, bounds, A) and the MPC's z and
// multipliers (convention H z + f + y_b + A' y_c = 0, y >= 0 at an upper, <= 0 at a lower),
// whether they came from the solver or from the unconstrained fast path. `w` is the window the
// MPC's QP was formed for (for a DRMPC its regenerated_window()).
template <typename M>
Kkt kkt_residuals(const M& mpc, const typename M::State& x, const typename M::ReferenceWindow& w) {
  using Problem = typename M::Problem;
  Problem problem = mpc.problem();  // a copy, to form f and the row bounds independently
  typename Problem::Vector f_s;
  typename Problem::RowVector lbA_s;
  typename Problem::RowVector ubA_s;
  problem.linear_term(x, w, f_s);
  problem.row_bounds(x, lbA_s, ubA_s);
  const Eigen::VectorXd f = f_s.template cast<double>();
  const Eigen::VectorXd lbA = lbA_s.template cast<double>();
  const Eigen::VectorXd ubA = ubA_s.template cast<double>();
  const Eigen::VectorXd z = mpc.solution().template cast<double>();
  const Eigen::VectorXd yb = mpc.bound_multipliers().template cast<double>();
  const Eigen::VectorXd yc = mpc.constraint_multipliers().template cast<double>();
  const Eigen::MatrixXd A = problem.constraint_matrix().template cast<double>();
  const Eigen::MatrixXd H = problem.hessian().template cast<double>();
  const Eigen::VectorXd lb = problem.lower_bounds().template cast<double>();
  const Eigen::VectorXd ub = problem.upper_bounds().template cast<double>();
  Kkt k;
  const Eigen::VectorXd g = H * z + f + yb + A.transpose() * yc;
  k.stationarity = g.cwiseAbs().maxCoeff() / (1 + f.cwiseAbs().maxCoeff());
  auto check = [&](double value, double lo, double hi, double y) {
    k.primal = std::max({k.primal, lo - value, value - hi});
    // (A multiplier pushing against an infinite bound is a dual violation, counted below.)
    if (y > 0 && hi < std::numeric_limits<double>::infinity()) {
      k.complementarity = std::max(k.complementarity, y * std::abs(hi - value));
    } else if (y < 0 && lo > -std::numeric_limits<double>::infinity()) {
      k.complementarity = std::max(k.complementarity, -y * std::abs(value - lo));
    }
    if (y > 0 && hi == std::numeric_limits<double>::infinity()) k.dual = std::max(k.dual, y);
    if (y < 0 && lo == -std::numeric_limits<double>::infinity()) k.dual = std::max(k.dual, -y);
  };
  k.multiplier = std::max(yb.cwiseAbs().maxCoeff(), yc.size() > 0 ? yc.cwiseAbs().maxCoeff() : 0.0);
  for (int i = 0; i < Problem::kVariables; ++i) check(z(i), lb(i), ub(i), yb(i));
  const Eigen::VectorXd az = A * z;
  for (int i = 0; i < Problem::kRows; ++i) check(az(i), lbA(i), ubA(i), yc(i));
  return k;
}

// The condition number, in the max-norm, of the dual Hessian of the MPC's last working set, in
// double from the QP's data: S = N_W' H^{-1} N_W with N_W the normals of the active items (unit
// vectors of the bounds, rows of A), the matrix whose system the solver's multipliers solve;
// cond = ||S||_inf ||S^{-1}||_inf (1 for an empty working set). A solve in precision eps carries
// multiplier errors of about eps cond relative to the largest multiplier (first-order
// perturbation bound, in the max-norm that Kkt's dual residual uses: Higham, "Accuracy and
// Stability of Numerical Algorithms", 7.1): the scale of a float solve's wrong-sign multipliers
// on a weakly active item.
template <typename M>
double working_set_condition(const M& mpc) {
  using Problem = typename M::Problem;
  const Eigen::MatrixXd H = mpc.problem().hessian().template cast<double>();
  const Eigen::MatrixXd A = mpc.problem().constraint_matrix().template cast<double>();
  Eigen::MatrixXd normals(Problem::kVariables, Problem::kVariables + Problem::kRows);
  int q = 0;
  const auto bounds = mpc.bound_states();
  for (int i = 0; i < Problem::kVariables; ++i) {
    if (bounds[static_cast<std::size_t>(i)] != ConstraintState::Inactive) {
      normals.col(q++) = Eigen::VectorXd::Unit(Problem::kVariables, i);
    }
  }
  const auto rows = mpc.constraint_states();
  for (int r = 0; r < Problem::kRows; ++r) {
    if (rows[static_cast<std::size_t>(r)] != ConstraintState::Inactive) normals.col(q++) = A.row(r).transpose();
  }
  if (q == 0) return 1.0;
  const Eigen::MatrixXd nw = normals.leftCols(q);
  const Eigen::MatrixXd dual = nw.transpose() * Eigen::LLT<Eigen::MatrixXd>(H).solve(nw);
  const Eigen::MatrixXd inverse = Eigen::LLT<Eigen::MatrixXd>(dual).solve(Eigen::MatrixXd::Identity(q, q));
  const auto max_row_sum = [](const Eigen::MatrixXd& m) { return m.cwiseAbs().rowwise().sum().maxCoeff(); };
  return max_row_sum(dual) * max_row_sum(inverse);
}

}  // namespace rlmpc::test
