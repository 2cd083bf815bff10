// QP solver costs on random strictly convex problems of MPC-like size (NV = 50 variables,
// NC = 100 general rows, double): cold solve, warm solve of a slowly drifting f, the
// unconstrained fast path (empty working set, feasible unconstrained minimum), and the set-up
// (set_hessian, which also rebuilds the Gram matrix).
#include <benchmark/benchmark.h>

#include <Eigen/QR>

#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include <rlmpc/qp/active_set_solver.hpp>

namespace {

constexpr int kNv = 50;
constexpr int kNc = 100;
using Solver = rlmpc::ActiveSetSolver<kNv, kNc>;

struct Problem {
  Solver::Hessian H;
  Solver::ConstraintMatrix A;
  Solver::Vector f, lb, ub, direction;
  Solver::RowVector lbA, ubA;
};

// H with condition 1e3, Gaussian rows, box [-1, 1] and rows |a'z| <= 1 + |noise|, f sized so
// that roughly `active` constraints bind at the optimum (cold start from z0 = -H^{-1} f).
std::unique_ptr<Problem> make_problem(double f_scale, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  auto p = std::make_unique<Problem>();
  Eigen::MatrixXd M(kNv, kNv);
  for (int i = 0; i < M.size(); ++i) M.data()[i] = normal(rng);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(M).householderQ();
  Eigen::VectorXd lambda(kNv);
  for (int i = 0; i < kNv; ++i) lambda(i) = std::pow(1e3, -static_cast<double>(i) / (kNv - 1));
  const Eigen::MatrixXd H = Q * lambda.asDiagonal() * Q.transpose();
  p->H = 0.5 * (H + H.transpose());
  for (int i = 0; i < p->A.size(); ++i) p->A.data()[i] = normal(rng) / std::sqrt(kNv);
  for (int i = 0; i < kNv; ++i) {
    p->f(i) = f_scale * normal(rng);
    p->direction(i) = normal(rng);
  }
  p->lb.setConstant(-1);
  p->ub.setConstant(1);
  for (int i = 0; i < kNc; ++i) {
    p->ubA(i) = 1 + std::abs(normal(rng));
    p->lbA(i) = -p->ubA(i);
  }
  return p;
}

void BM_QpColdSolve(benchmark::State& state) {
  const auto p = make_problem(0.02, 1);
  auto solver = std::make_unique<Solver>();
  solver->set_hessian(p->H);
  solver->set_constraints(p->A);
  rlmpc::QpResult<double> r;
  for (auto _ : state) {
    solver->reset_working_set();
    r = solver->solve(p->f, p->lb, p->ub, p->lbA, p->ubA);
    benchmark::DoNotOptimize(r);
  }
  state.counters["iterations"] = r.iterations;
  state.counters["active"] = r.active_bounds + r.active_constraints;
  if (r.status != rlmpc::QpStatus::Optimal) state.SkipWithError("not optimal");
}
BENCHMARK(BM_QpColdSolve);

void BM_QpWarmSolve(benchmark::State& state) {
  // f drifts by 0.1% of its size per solve (and back), as between MPC steps.
  const auto p = make_problem(0.02, 1);
  auto solver = std::make_unique<Solver>();
  solver->set_hessian(p->H);
  solver->set_constraints(p->A);
  solver->solve(p->f, p->lb, p->ub, p->lbA, p->ubA);
  const Solver::Vector step = 0.001 * p->f.norm() / p->direction.norm() * p->direction;
  Solver::Vector f = p->f;
  int k = 0;
  long iterations = 0, solves = 0, active = 0;
  for (auto _ : state) {
    f += ((k++ / 20) % 2 == 0) ? step : Solver::Vector(-step);
    const auto r = solver->solve(f, p->lb, p->ub, p->lbA, p->ubA);
    iterations += r.iterations;
    active += r.active_bounds + r.active_constraints;
    ++solves;
    benchmark::DoNotOptimize(r);
  }
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(solves);
  state.counters["active"] = static_cast<double>(active) / static_cast<double>(solves);
}
BENCHMARK(BM_QpWarmSolve);

void BM_QpUnconstrainedFastPath(benchmark::State& state) {
  const auto p = make_problem(0.02, 1);
  auto solver = std::make_unique<Solver>();
  solver->set_hessian(p->H);
  solver->set_constraints(p->A);
  const double inf = std::numeric_limits<double>::infinity();
  const Solver::Vector lb = Solver::Vector::Constant(-inf), ub = Solver::Vector::Constant(inf);
  const Solver::RowVector lbA = Solver::RowVector::Constant(-1e9), ubA = Solver::RowVector::Constant(1e9);
  for (auto _ : state) {
    const auto r = solver->solve(p->f, lb, ub, lbA, ubA);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_QpUnconstrainedFastPath);

void BM_QpSetHessian(benchmark::State& state) {
  const auto p = make_problem(0.02, 1);
  auto solver = std::make_unique<Solver>();
  solver->set_constraints(p->A);
  for (auto _ : state) benchmark::DoNotOptimize(solver->set_hessian(p->H));
}
BENCHMARK(BM_QpSetHessian);

}  // namespace
