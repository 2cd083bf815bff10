// Definitions of tests/qp/qp_test_support.hpp.
#include "qp_test_support.hpp"

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <vector>

namespace rlmpc::test {

KktResiduals kkt_residuals(const QpData& qp, const VectorX& z, const VectorX& yb, const VectorX& yc) {
  KktResiduals r;
  // Componentwise scaling (|H||z|, |A'||y_c|): the size of the terms summed, the floor of what
  // any method computing in floating point can reach.
  const VectorX s = qp.H * z + qp.f + yb + qp.A.transpose() * yc;
  const VectorX Hz = qp.H.cwiseAbs() * z.cwiseAbs();
  const VectorX Aty = qp.A.transpose().cwiseAbs() * yc.cwiseAbs();
  const double scale = std::max({1.0, Hz.lpNorm<Eigen::Infinity>(), qp.f.lpNorm<Eigen::Infinity>(),
                                 yb.lpNorm<Eigen::Infinity>(), Aty.lpNorm<Eigen::Infinity>()});
  r.stationarity = s.lpNorm<Eigen::Infinity>() / scale;
  const double y_scale = std::max({1.0, yb.size() ? yb.lpNorm<Eigen::Infinity>() : 0.0,
                                   yc.size() ? yc.lpNorm<Eigen::Infinity>() : 0.0});
  const auto check = [&](double value, double magnitude, double lo, double up, double y) {
    double bound_scale = std::max(1.0, magnitude);
    if (std::isfinite(lo)) bound_scale = std::max(bound_scale, std::abs(lo));
    if (std::isfinite(up)) bound_scale = std::max(bound_scale, std::abs(up));
    const double violation = std::max({lo - value, value - up, 0.0});
    r.primal = std::max(r.primal, violation / bound_scale);
    if (y > 0) {
      if (!std::isfinite(up)) r.dual = std::max(r.dual, y / y_scale);
      else r.complementarity = std::max(r.complementarity, y * std::abs(up - value) / (y_scale * bound_scale));
    } else if (y < 0) {
      if (!std::isfinite(lo)) r.dual = std::max(r.dual, -y / y_scale);
      else r.complementarity = std::max(r.complementarity, -y * std::abs(value - lo) / (y_scale * bound_scale));
    }
  };
  for (int i = 0; i < z.size(); ++i) check(z(i), std::abs(z(i)), qp.lb(i), qp.ub(i), yb(i));
  for (int i = 0; i < qp.A.rows(); ++i) {
    const double magnitude = qp.A.row(i).cwiseAbs().dot(z.cwiseAbs());
    check(qp.A.row(i).dot(z), magnitude, qp.lbA(i), qp.ubA(i), yc(i));
  }
  return r;
}

double objective(const QpData& qp, const VectorX& z) { return 0.5 * z.dot(qp.H * z) + qp.f.dot(z); }

MatrixX random_spd(std::mt19937& rng, int n, double condition, double scale) {
  std::normal_distribution<double> normal;
  MatrixX M(n, n);
  for (int i = 0; i < M.size(); ++i) M.data()[i] = normal(rng);
  const MatrixX Q = Eigen::HouseholderQR<MatrixX>(M).householderQ();
  VectorX lambda(n);
  for (int i = 0; i < n; ++i) {
    const double t = n == 1 ? 0.0 : static_cast<double>(i) / (n - 1);
    lambda(i) = scale * std::pow(condition, -t);
  }
  MatrixX H = Q * lambda.asDiagonal() * Q.transpose();
  return 0.5 * (H + H.transpose());
}

KnownQp random_known_qp(std::mt19937& rng, int n, int m, const RandomQpOptions& o) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::uniform_real_distribution<double> gap(0.1, 1.0);
  std::uniform_real_distribution<double> magnitude(0.1, 1.0);
  std::bernoulli_distribution coin(0.5);
  std::bernoulli_distribution infinite(o.infinite_fraction);
  std::normal_distribution<double> normal;
  KnownQp k;
  QpData& qp = k.qp;
  qp.H = random_spd(rng, n, o.condition, std::pow(10.0, 2 * uniform(rng)));
  qp.A.resize(m, n);
  for (int i = 0; i < qp.A.size(); ++i) qp.A.data()[i] = normal(rng);
  k.z_star = VectorX::NullaryExpr(n, [&] { return uniform(rng); });

  // Pick which items (bounds 0..n-1, rows n..n+m-1) are active.
  std::vector<int> bounds(n), rows(m);
  for (int i = 0; i < n; ++i) bounds[i] = i;
  for (int i = 0; i < m; ++i) rows[i] = n + i;
  std::shuffle(bounds.begin(), bounds.end(), rng);
  std::shuffle(rows.begin(), rows.end(), rng);
  std::vector<int> active(bounds.begin(), bounds.begin() + std::min(n, o.active_bounds));
  active.insert(active.end(), rows.begin(), rows.begin() + std::min(m, o.active_rows));
  std::shuffle(active.begin(), active.end(), rng);

  const int items = n + m;
  VectorX value(items);
  value.head(n) = k.z_star;
  value.tail(m) = qp.A * k.z_star;
  VectorX lo(items), up(items), y = VectorX::Zero(items);
  for (int c = 0; c < items; ++c) {
    lo(c) = infinite(rng) ? -kInf : value(c) - gap(rng);
    up(c) = infinite(rng) ? kInf : value(c) + gap(rng);
  }
  for (std::size_t a = 0; a < active.size(); ++a) {
    const int c = active[a];
    const bool weak = static_cast<int>(a) < o.weakly_active;
    const bool equality = !weak && static_cast<int>(a) < o.weakly_active + o.equalities;
    const bool upper = coin(rng);
    const double mult = weak ? 0.0 : magnitude(rng) * std::pow(10.0, uniform(rng));
    if (equality) {
      lo(c) = up(c) = value(c);
      y(c) = upper ? mult : -mult;
    } else if (upper) {
      up(c) = value(c);
      y(c) = mult;
    } else {
      lo(c) = value(c);
      y(c) = -mult;
    }
  }
  qp.lb = lo.head(n);
  qp.ub = up.head(n);
  qp.lbA = lo.tail(m);
  qp.ubA = up.tail(m);
  qp.f = -(qp.H * k.z_star + y.head(n) + qp.A.transpose() * y.tail(m));
  k.objective_star = objective(qp, k.z_star);
  return k;
}

ColdProblem cold_dense_problem(int n, int m, double condition, int seed) {
  std::mt19937 rng(static_cast<unsigned>(1000 * seed + m + static_cast<int>(std::log10(condition))));
  std::uniform_int_distribution<int> total_active(25, 40);
  const int total = total_active(rng);
  ColdProblem p;
  p.options.condition = condition;
  p.options.active_rows = std::min(m, total / 2 + static_cast<int>(rng() % static_cast<unsigned>(total / 2)));
  p.options.active_bounds = std::min(total - p.options.active_rows, n - p.options.active_rows);
  p.known = random_known_qp(rng, n, m, p.options);
  return p;
}

}  // namespace rlmpc::test
