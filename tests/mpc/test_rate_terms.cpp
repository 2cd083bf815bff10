// Input-rate terms of the MPC (MpcSettings::input_rate_weight / input_rate_lower / upper): the
// condensed Hessian and the KKT conditions of every step against a QP built here independently
// (the cost by simulation, H and f by polarisation of that quadratic, the du rows written out),
// a closed loop whose du never exceeds its bound (and the same loop without rate bounds, which
// does), zero rate terms = no rate terms bit for bit, and hostile settings.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "rlmpc/mpc/linear_mpc.hpp"

namespace rlmpc::rate_test {

// Horizon 10, as in test_offset_free.cpp and test_mpc_hostile.cpp: PlainMpc is their
// Mpc<2, 1, 10> (mpc_tests is one unity file; each distinct Mpc costs compile time).
constexpr int kH = 10;
using RateMpc = Mpc<2, 1, kH, double, 0, true>;
using PlainMpc = Mpc<2, 1, kH, double, 0, false>;
using Settings = MpcSettings<2, 1, double, 0>;

DiscreteLtiModel<2, 1, double> double_integrator(double h = 0.1) {
  DiscreteLtiModel<2, 1, double> m;
  m.A << 1, h, 0, 1;
  m.B << h * h / 2, h;
  m.sample_time = h;
  return m;
}

Settings rate_settings() {
  Settings s;
  s.state_weight.diagonal() << 1, 0.1;
  s.terminal_weight.diagonal() << 100, 50;
  s.input_weight(0, 0) = 0.01;
  s.input_rate_weight(0, 0) = 0.5;
  s.alignment = CostAlignment::MatlabToolbox;
  s.input_lower << -1;
  s.input_upper << 1;
  s.input_rate_lower << -0.15;
  s.input_rate_upper << 0.15;
  return s;
}

// The cost of the settings' OCP by simulation, written here from the problem statement (not
// with CondensedQp::cost): MATLAB alignment (x(1..N) against window columns 1..N, P at x(N)),
// R on u, S on du(i) = u(i) - u(i-1) with u(-1) = u_prev.
double ocp_cost(const DiscreteLtiModel<2, 1, double>& m, const Settings& s, const Eigen::Vector2d& x0,
                const Eigen::Matrix<double, kH, 1>& u, const RateMpc::ReferenceWindow& w, double u_prev) {
  Eigen::Vector2d x = x0;
  double j = 0;
  for (int i = 0; i < kH; ++i) {
    const double du = u(i) - (i == 0 ? u_prev : u(i - 1));
    j += s.input_weight(0, 0) * u(i) * u(i) + s.input_rate_weight(0, 0) * du * du;
    x = m.A * x + m.B * u(i);
    const Eigen::Vector2d e = x - w.col(i + 1);
    j += e.dot(s.state_weight * e);
    if (i == kH - 1) j += e.dot(s.terminal_weight * e);
  }
  return j;
}

struct IndependentQp {
  Eigen::Matrix<double, kH, kH> h;
  Eigen::Matrix<double, kH, 1> f;
  Eigen::Matrix<double, kH, kH> d;  // du rows: du = d U - [u_prev; 0 ...]
  Eigen::Matrix<double, kH, 1> lower_rows;
  Eigen::Matrix<double, kH, 1> upper_rows;
};

// 1/2 U'HU + f'U = J(U) - J(0): H_ij = J(e_i + e_j) - J(e_i) - J(e_j) + J(0),
// f_i = (J(e_i) - J(-e_i)) / 2.
IndependentQp independent_qp(const DiscreteLtiModel<2, 1, double>& m, const Settings& s,
                             const Eigen::Vector2d& x0, const RateMpc::ReferenceWindow& w, double u_prev) {
  using U = Eigen::Matrix<double, kH, 1>;
  auto j = [&](const U& u) { return ocp_cost(m, s, x0, u, w, u_prev); };
  IndependentQp q;
  const double j0 = j(U::Zero());
  for (int a = 0; a < kH; ++a) {
    const U ea = U::Unit(a);
    q.f(a) = (j(ea) - j(-ea)) / 2;
    for (int b = 0; b < kH; ++b) q.h(a, b) = j(ea + U::Unit(b)) - j(ea) - j(U::Unit(b)) + j0;
  }
  q.d.setZero();
  for (int i = 0; i < kH; ++i) {
    q.d(i, i) = 1;
    if (i > 0) q.d(i, i - 1) = -1;
    q.lower_rows(i) = s.input_rate_lower(0) + (i == 0 ? u_prev : 0.0);
    q.upper_rows(i) = s.input_rate_upper(0) + (i == 0 ? u_prev : 0.0);
  }
  return q;
}

RateMpc::ReferenceWindow square_window(int k) {
  RateMpc::ReferenceWindow w = RateMpc::ReferenceWindow::Zero();
  for (int i = 0; i <= kH; ++i) w(0, i) = ((k + i) / 80) % 2 == 0 ? 0.5 : -0.5;
  return w;
}

TEST(MpcRateTerms, HessianEqualsTheIndependentQp) {
  const auto m = double_integrator();
  const Settings s = rate_settings();
  const auto mpc = std::make_unique<RateMpc>(m, s);
  const IndependentQp q = independent_qp(m, s, Eigen::Vector2d(0.3, -0.2), square_window(0), 0.4);
  const double scale = q.h.cwiseAbs().maxCoeff();
  EXPECT_LE((mpc->problem().hessian() - q.h).cwiseAbs().maxCoeff(), 1e-10 * scale);
  // The rate rows are the independent D.
  EXPECT_EQ(mpc->problem().constraint_matrix(), q.d);
}

// Every step of a closed loop on a square wave: the KKT conditions of the independent QP at the
// MPC's z and multipliers (fast path and solver path), and |du| <= bound on the applied inputs.
TEST(MpcRateTerms, ClosedLoopMeetsKktAndNeverExceedsTheRateBound) {
  const auto m = double_integrator();
  const Settings s = rate_settings();
  auto mpc = std::make_unique<RateMpc>(m, s);
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  double applied = 0;  // the plant starts at rest: u(-1) = 0
  int rate_active = 0;
  int fast = 0;
  int box_active = 0;
  double worst_stationarity = 0;
  double worst_primal = 0;
  double worst_sign = 0;
  double worst_du = 0;
  for (int k = 0; k < 400; ++k) {
    const auto w = square_window(k);
    ASSERT_EQ(mpc->last_input()(0), applied);
    const auto step = mpc->step(x, w);
    ASSERT_EQ(step.status, MpcStatus::Optimal) << k;
    const IndependentQp q = independent_qp(m, s, x, w, applied);
    const auto& z = mpc->solution();
    const auto& yb = mpc->bound_multipliers();
    const auto& yc = mpc->constraint_multipliers();
    const Eigen::Matrix<double, kH, 1> g = q.h * z + q.f + yb + q.d.transpose() * yc;
    worst_stationarity = std::max(worst_stationarity, g.cwiseAbs().maxCoeff() / (1 + q.f.cwiseAbs().maxCoeff()));
    const Eigen::Matrix<double, kH, 1> dz = q.d * z;
    for (int i = 0; i < kH; ++i) {
      worst_primal = std::max({worst_primal, z(i) - 1.0, -1.0 - z(i), dz(i) - q.upper_rows(i),
                               q.lower_rows(i) - dz(i)});
      // A multiplier > 0 only at an active upper bound, < 0 only at an active lower one.
      if (yb(i) > 0) worst_sign = std::max(worst_sign, yb(i) * std::abs(1.0 - z(i)));
      if (yb(i) < 0) worst_sign = std::max(worst_sign, -yb(i) * std::abs(z(i) + 1.0));
      if (yc(i) > 0) worst_sign = std::max(worst_sign, yc(i) * std::abs(q.upper_rows(i) - dz(i)));
      if (yc(i) < 0) worst_sign = std::max(worst_sign, -yc(i) * std::abs(dz(i) - q.lower_rows(i)));
    }
    rate_active += step.active_constraints > 0;
    box_active += step.active_bounds > 0;
    fast += step.unconstrained;
    worst_du = std::max(worst_du, std::abs(step.u(0) - applied));
    applied = step.u(0);
    x = m.next(x, step.u);
  }
  EXPECT_LE(worst_stationarity, 1e-9);
  EXPECT_LE(worst_primal, 1e-9);
  EXPECT_LE(worst_sign, 1e-9);
  EXPECT_LE(worst_du, 0.15 + 1e-12);
  EXPECT_GT(rate_active, 0);  // the rate rows bind in some steps,
  EXPECT_GT(fast, 0);         // the fast path serves others
  RecordProperty("rate_active_steps", rate_active);
  RecordProperty("box_active_steps", box_active);

  // The same loop without the rate bounds (weight kept) moves faster than the bound allows: the
  // test above could fail.
  Settings free = s;
  free.input_rate_lower << -Settings::kInf;
  free.input_rate_upper << Settings::kInf;
  auto plain = std::make_unique<PlainMpc>(m, free);
  x.setZero();
  double previous = 0;
  double free_du = 0;
  for (int k = 0; k < 400; ++k) {
    const auto step = plain->step(x, square_window(k));
    ASSERT_EQ(step.status, MpcStatus::Optimal);
    free_du = std::max(free_du, std::abs(step.u(0) - previous));
    previous = step.u(0);
    x = m.next(x, step.u);
  }
  EXPECT_GT(free_du, 0.3);
}

// A caller that applied something else says so: the rate rows start from that input.
TEST(MpcRateTerms, SetLastInputMovesTheFirstRateRow) {
  const auto m = double_integrator();
  auto mpc = std::make_unique<RateMpc>(m, rate_settings());
  mpc->set_last_input(Eigen::Matrix<double, 1, 1>(0.9));
  const auto step = mpc->step(Eigen::Vector2d(2.0, 0.0), square_window(0));  // wants u < 0
  ASSERT_EQ(step.status, MpcStatus::Optimal);
  EXPECT_NEAR(step.u(0), 0.9 - 0.15, 1e-12);
  EXPECT_EQ(mpc->last_input()(0), step.u(0));
  mpc->reset();
  EXPECT_EQ(mpc->last_input()(0), 0.0);
}

// Zero rate weight and infinite rate bounds: the same QP as the Mpc without rate rows (H and the
// plan maps bit for bit: no rate term is formed), and every step's u to rounding (the rows
// exist but never bind; the solver's products over NV + NC rows round differently). That the
// default Mpc (no rows) is today's QP bit for bit is measured against the previous commit
// (docs/mpc.md, "Input-rate terms").
TEST(MpcRateTerms, ZeroRateTermsAreTheQpWithoutThem) {
  const auto m = double_integrator();
  Settings s = rate_settings();
  s.input_rate_weight.setZero();
  s.input_rate_lower << -Settings::kInf;
  s.input_rate_upper << Settings::kInf;
  auto with_rows = std::make_unique<RateMpc>(m, s);
  auto without = std::make_unique<PlainMpc>(m, s);
  EXPECT_EQ(with_rows->problem().hessian(), without->problem().hessian());
  EXPECT_EQ(with_rows->problem().unconstrained_state_map(), without->problem().unconstrained_state_map());
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  double worst = 0;
  int solved = 0;
  for (int k = 0; k < 400; ++k) {
    const auto a = with_rows->step(x, square_window(k));
    const auto b = without->step(x, square_window(k));
    ASSERT_EQ(a.status, b.status);
    ASSERT_EQ(a.unconstrained, b.unconstrained);
    solved += !a.unconstrained;
    worst = std::max(worst, std::abs(a.u(0) - b.u(0)));
    x = m.next(x, a.u);
  }
  EXPECT_LE(worst, 1e-12);
  EXPECT_GT(solved, 0);  // the solver path is compared too
}

template <typename M = RateMpc>
std::string rate_error(const Settings& s) {
  try {
    M mpc(double_integrator(), s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(HostileRateSettings, RefusesNaNRateWeight) {
  Settings s = rate_settings();
  s.input_rate_weight(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(rate_error(s).find("input_rate_weight"), std::string::npos) << rate_error(s);
}

TEST(HostileRateSettings, RefusesNegativeRateWeight) {
  Settings s = rate_settings();
  s.input_rate_weight(0, 0) = -0.1;
  EXPECT_NE(rate_error(s).find("input_rate_weight"), std::string::npos) << rate_error(s);
}

TEST(HostileRateSettings, RefusesLowerRateBoundAboveUpper) {
  Settings s = rate_settings();
  s.input_rate_lower << 0.3;
  s.input_rate_upper << 0.2;
  EXPECT_NE(rate_error(s).find("input_rate_lower <= 0 <= input_rate_upper"), std::string::npos)
      << rate_error(s);
}

TEST(HostileRateSettings, RefusesRateBoundsThatExcludeZero) {
  Settings s = rate_settings();
  s.input_rate_lower << -0.5;
  s.input_rate_upper << -0.1;  // the input could never stay constant
  EXPECT_NE(rate_error(s).find("input_rate_lower <= 0 <= input_rate_upper"), std::string::npos)
      << rate_error(s);
}

TEST(HostileRateSettings, RefusesNaNRateBound) {
  Settings s = rate_settings();
  s.input_rate_upper << std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(rate_error(s).find("input_rate_upper"), std::string::npos) << rate_error(s);
}

TEST(HostileRateSettings, RefusesFiniteRateBoundsWithoutRateRows) {
  EXPECT_NE(rate_error<PlainMpc>(rate_settings()).find("RateBounds"), std::string::npos)
      << rate_error<PlainMpc>(rate_settings());
}

TEST(HostileRateSettings, NaNLastInputGivesInvalidInputAndZero) {
  auto mpc = std::make_unique<RateMpc>(double_integrator(), rate_settings());
  mpc->set_last_input(Eigen::Matrix<double, 1, 1>(std::numeric_limits<double>::quiet_NaN()));
  const auto step = mpc->step(Eigen::Vector2d(0.5, 0.0), square_window(0));
  EXPECT_EQ(step.status, MpcStatus::InvalidInput);
  EXPECT_EQ(step.u(0), 0.0);
  EXPECT_EQ(mpc->last_input()(0), 0.0);  // what the loop applies instead
  EXPECT_EQ(mpc->step(Eigen::Vector2d(0.5, 0.0), square_window(0)).status, MpcStatus::Optimal);
}

}  // namespace rlmpc::rate_test
