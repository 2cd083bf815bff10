// The KKT residuals of an MPC's last QP, from the QP's data and the MPC's solution and
// multipliers, evaluated in double whatever the MPC's scalar (an independent check of a float
// solve, not one with the solver's own rounding).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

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

}  // namespace rlmpc::test
