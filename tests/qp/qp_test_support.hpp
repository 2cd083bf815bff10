// Test support for the QP solver: an independent KKT checker working from the problem data
// (H, f, A, bounds) and a generator of random strictly convex QPs whose solution is known by
// construction (DAQP style: chosen solution, active set and multipliers; f follows from the
// stationarity condition). Neither uses the solver's internals.
// The functions are compiled once, in qp_test_support.cpp (a library linked by every qp test):
// their dynamic-size Eigen code (QR, products) cost each test file seconds of compile time.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <limits>
#include <random>

namespace rlmpc::test {

// Tolerance of the KKT checks of solutions (relative residuals), shared by the qp tests.
inline constexpr double kKktTolerance = 1e-8;

using MatrixX = Eigen::MatrixXd;
using VectorX = Eigen::VectorXd;
inline constexpr double kInf = std::numeric_limits<double>::infinity();

// A QP  min 1/2 z'Hz + f'z  s.t.  lb <= z <= ub, lbA <= A z <= ubA  in double, dynamic sizes.
struct QpData {
  MatrixX H;
  VectorX f;
  MatrixX A;
  VectorX lb, ub, lbA, ubA;
};

// Scaled KKT residuals of (z, y_b, y_c) with the convention H z + f + y_b + A' y_c = 0,
// y > 0 only at an active upper bound and y < 0 only at an active lower bound.
struct KktResiduals {
  double stationarity = 0;     // ||Hz + f + y_b + A'y_c|| / max(1, |||H||z|||, ||f||, ||y_b||, |||A'||y_c|||)
  double primal = 0;           // max violation / max(1, |bound|, sum_j |a_ij z_j|)
  double dual = 0;             // multipliers of the wrong sign or on an infinite bound, / max(1, ||y||)
  double complementarity = 0;  // |y_i| * gap_i / (max(1, ||y||) * scale_i)
  [[nodiscard]] double max() const {
    return std::max(std::max(stationarity, primal), std::max(dual, complementarity));
  }
};

KktResiduals kkt_residuals(const QpData& qp, const VectorX& z, const VectorX& yb, const VectorX& yc);

double objective(const QpData& qp, const VectorX& z);

// Symmetric positive definite matrix Q diag(lambda) Q' with eigenvalues log-spaced in
// [scale / condition, scale] and a random orthogonal Q.
MatrixX random_spd(std::mt19937& rng, int n, double condition, double scale = 1.0);

struct RandomQpOptions {
  double condition = 1e2;      // of H
  int active_bounds = 0;       // bounds active at the solution (strictly, nonzero multiplier)
  int active_rows = 0;         // rows active at the solution
  int weakly_active = 0;       // of those, how many get a zero multiplier (degenerate)
  int equalities = 0;          // of the active ones, how many are equalities (lb == ub)
  double infinite_fraction = 0.2;  // chance that an inactive side is infinite
};

// A random QP with known solution z_star (unique: H is positive definite).
struct KnownQp {
  QpData qp;
  VectorX z_star;
  double objective_star = 0;
};

KnownQp random_known_qp(std::mt19937& rng, int n, int m, const RandomQpOptions& o);

// The cold problems of ColdSolve.DenseFiftyVariableProblemsReachOptimalWithDefaults (and of
// tools/ab/qp_accuracy.cpp, with more seeds): n variables, m rows, cond(H) = condition, 25-40
// strictly active constraints split between rows and bounds, drawn from `seed`.
struct ColdProblem {
  KnownQp known;
  RandomQpOptions options;  // options.active_bounds + options.active_rows are active at z*
};
ColdProblem cold_dense_problem(int n, int m, double condition, int seed);

}  // namespace rlmpc::test
