// Steady-state target calculation of the offset-free MPC (Muske and Badgwell 2002; Pannocchia and
// Rawlings 2003): for the disturbance model of mpc/disturbance_model.hpp (y = x + Cd d) and NU
// tracked measured components H y (H selects tracked_states), the equilibrium (x_s, u_s) with
//   x_s = A x_s + B u_s + Bd d,   H (x_s + Cd d) = r,
// i.e. [I - A, -B; H, 0] [x_s; u_s] = [Bd d; r - H Cd d]. As many tracked components as inputs
// make the matrix square; set-up inverts it once (and refuses it if singular: the inputs cannot
// hold the tracked components at arbitrary set points), so a target is two small mat-vecs,
//   [x_s; u_s] = T_d d + T_r r,   allocation-free and noexcept.
// The target is not clipped to the input bounds (a constant disturbance beyond the actuator's
// range leaves an offset the MPC's bounds decide; docs/mpc.md, "Offset-free tracking").
#pragma once

#include <array>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/LU>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"

namespace rlmpc {

template <int NX, int NU, int ND, typename Scalar = double>
class TargetCalculation {
 public:
  static constexpr int kSize = NX + NU;
  using State = Eigen::Matrix<Scalar, NX, 1>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using Disturbance = Eigen::Matrix<Scalar, ND, 1>;
  using Tracked = Eigen::Matrix<Scalar, NU, 1>;  // r: one set point per tracked component
  using DisturbanceMap = Eigen::Matrix<Scalar, kSize, ND>;
  using ReferenceMap = Eigen::Matrix<Scalar, kSize, NU>;

  // Throws std::invalid_argument on a tracked component outside [0, NX) or repeated, non-finite
  // matrices, or a singular [I - A, -B; H, 0].
  TargetCalculation(const DisturbanceModel<NX, NU, ND, Scalar>& dm,
                    const std::array<int, NU>& tracked_states)
      : tracked_(tracked_states) {
    Eigen::Matrix<Scalar, NU, NX> h = Eigen::Matrix<Scalar, NU, NX>::Zero();
    for (int k = 0; k < NU; ++k) {
      const int c = tracked_[static_cast<std::size_t>(k)];
      if (c < 0 || c >= NX || (h.col(c).array() != Scalar(0)).any()) {
        RLMPC_THROW(std::invalid_argument, detail::message(
            "TargetCalculation: tracked state ", c, " is outside [0, ", NX, ") or repeated"));
      }
      h(k, c) = Scalar(1);
    }
    if (!dm.model.A.allFinite() || !dm.model.B.allFinite() || !dm.Bd.allFinite() ||
        !dm.Cd.allFinite()) {
      RLMPC_THROW(std::invalid_argument, "TargetCalculation: A, B, Bd and Cd must be finite");
    }
    Eigen::Matrix<Scalar, kSize, kSize> m = Eigen::Matrix<Scalar, kSize, kSize>::Zero();
    m.template topLeftCorner<NX, NX>() = Eigen::Matrix<Scalar, NX, NX>::Identity() - dm.model.A;
    m.template topRightCorner<NX, NU>() = -dm.model.B;
    m.template bottomLeftCorner<NU, NX>() = h;
    Eigen::FullPivLU<Eigen::Matrix<Scalar, kSize, kSize>> lu(m);
    lu.setThreshold(Scalar(1e-9));
    if (lu.rank() < kSize) {
      RLMPC_THROW(std::invalid_argument, detail::message(
          "TargetCalculation: the steady-state target problem is singular: rank [I - A, -B; H, 0] = ",
          static_cast<int>(lu.rank()), " < NX + NU = ", kSize,
          ": the inputs cannot hold the tracked states at arbitrary set points"));
    }
    Eigen::Matrix<Scalar, kSize, ND> rhs_d;
    rhs_d.template topRows<NX>() = dm.Bd;
    rhs_d.template bottomRows<NU>() = -(h * dm.Cd);
    Eigen::Matrix<Scalar, kSize, NU> rhs_r = Eigen::Matrix<Scalar, kSize, NU>::Zero();
    rhs_r.template bottomRows<NU>().setIdentity();
    disturbance_map_ = lu.solve(rhs_d);
    reference_map_ = lu.solve(rhs_r);
  }

  // (x_s, u_s) for the set points r of the tracked components and the disturbance d.
  void target(const Tracked& r, const Disturbance& d, State& xs, Input& us) const noexcept {
    Eigen::Matrix<Scalar, kSize, 1> t;
    t.noalias() = disturbance_map_ * d;
    t.noalias() += reference_map_ * r;
    xs = t.template head<NX>();
    us = t.template tail<NU>();
  }
  // The disturbance part alone (r = 0): T_d d.
  void disturbance_target(const Disturbance& d, State& xs, Input& us) const noexcept {
    Eigen::Matrix<Scalar, kSize, 1> t;
    t.noalias() = disturbance_map_ * d;
    xs = t.template head<NX>();
    us = t.template tail<NU>();
  }

  [[nodiscard]] const DisturbanceMap& disturbance_map() const { return disturbance_map_; }  // T_d
  [[nodiscard]] const ReferenceMap& reference_map() const { return reference_map_; }       // T_r
  // T_r's input rows (the steady input a set point needs), entries at rounding level of an exact
  // zero (|t| <= 64 eps max|T_r|) taken as zero: all zero for a plant that holds any set point of
  // the tracked components with u = 0 (an integrator in each tracked channel).
  [[nodiscard]] Eigen::Matrix<Scalar, NU, NU> steady_input_map() const {
    const Scalar scale = reference_map_.cwiseAbs().maxCoeff();
    const Eigen::Matrix<Scalar, NU, NU> map = reference_map_.template bottomRows<NU>();
    return (map.array().abs() <= Scalar(64) * std::numeric_limits<Scalar>::epsilon() * scale).select(Scalar(0), map);
  }
  [[nodiscard]] const std::array<int, NU>& tracked_states() const { return tracked_; }

 private:
  std::array<int, NU> tracked_;
  DisturbanceMap disturbance_map_;
  ReferenceMap reference_map_;
};

}  // namespace rlmpc
