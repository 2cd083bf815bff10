// The disturbance model of an offset-free MPC (Pannocchia and Rawlings 2003; Muske and Badgwell
// 2002): the nominal model x(k+1) = A x + B u augmented with ND constant disturbances d,
//   x(k+1) = A x + B u + Bd d,   d(k+1) = d,   y = x + Cd d,
// where y is what the loop measures (its state vector: C = I). An input disturbance (Bd = B,
// Cd = 0, ND = NU) stands for a constant offset on the actuator; an output disturbance
// (Bd = 0, Cd = e_c, one per measured component c) for a constant bias between the model's and
// the plant's state c. Which one is a compile-time choice (the factories below fix ND); any
// other Bd, Cd can be set by hand. The augmented pair ([A Bd; 0 I], [I Cd]) is detectable iff
//   rank [I - A, -Bd; I, Cd] = NX + ND
// ((C, A) = (I, A) is always detectable); require_detectable() checks it at set-up. Set-up code
// (the rank test allocates); the matrices are fixed-size. docs/mpc.md, "Offset-free tracking".
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/QR>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/model/lti_model.hpp"

namespace rlmpc {

template <int NX, int NU, int ND, typename Scalar = double>
struct DisturbanceModel {
  static_assert(NX >= 1 && NU >= 1 && ND >= 1, "DisturbanceModel: sizes must be positive");
  static_assert(ND <= NX, "DisturbanceModel: at most NX disturbances can be detectable (ND <= NY = NX)");
  static constexpr int kStates = NX;
  static constexpr int kInputs = NU;
  static constexpr int kDisturbances = ND;
  static constexpr int kAugmented = NX + ND;
  using Model = DiscreteLtiModel<NX, NU, Scalar>;
  using Augmented = DiscreteLtiModel<NX + ND, NU, Scalar>;
  using DisturbanceMatrix = Eigen::Matrix<Scalar, NX, ND>;
  using OutputMatrix = Eigen::Matrix<Scalar, NX, NX + ND>;

  Model model;                                        // the nominal (A, B)
  DisturbanceMatrix Bd = DisturbanceMatrix::Zero();  // d's effect on the state
  DisturbanceMatrix Cd = DisturbanceMatrix::Zero();  // d's effect on the measurement

  // ([A Bd; 0 I], [B; 0]) and [I Cd].
  [[nodiscard]] Augmented augmented() const {
    Augmented aug;
    aug.A.setIdentity();
    aug.A.template topLeftCorner<NX, NX>() = model.A;
    aug.A.template topRightCorner<NX, ND>() = Bd;
    aug.B.setZero();
    aug.B.template topRows<NX>() = model.B;
    aug.sample_time = model.sample_time;
    return aug;
  }
  [[nodiscard]] OutputMatrix output_matrix() const {
    OutputMatrix c;
    c.template leftCols<NX>().setIdentity();
    c.template rightCols<ND>() = Cd;
    return c;
  }

  // rank [I - A, -Bd; I, Cd] by a column-pivoted QR in double (pivots below 1e-9 of the largest
  // count as zero).
  [[nodiscard]] int detectability_rank() const {
    Eigen::MatrixXd m(2 * NX, NX + ND);
    m.topLeftCorner(NX, NX) = (Eigen::MatrixXd::Identity(NX, NX) - model.A.template cast<double>());
    m.topRightCorner(NX, ND) = -Bd.template cast<double>();
    m.bottomLeftCorner(NX, NX).setIdentity();
    m.bottomRightCorner(NX, ND) = Cd.template cast<double>();
    if (!m.allFinite()) return -1;
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(m.rows(), m.cols());
    qr.setThreshold(1e-9);
    qr.compute(m);
    return static_cast<int>(qr.rank());
  }

  // Throws std::invalid_argument unless every matrix is finite and the augmented model is
  // detectable (rank condition above).
  void require_detectable() const {
    if (!model.A.allFinite() || !model.B.allFinite() || !Bd.allFinite() || !Cd.allFinite()) {
      RLMPC_THROW(std::invalid_argument, "DisturbanceModel: A, B, Bd and Cd must be finite");
    }
    const int rank = detectability_rank();
    if (rank < NX + ND) {
      RLMPC_THROW(std::invalid_argument, detail::message(
          "DisturbanceModel: the augmented model is not detectable: rank [I - A, -Bd; C, Cd] = ",
          rank, " < NX + ND = ", NX + ND,
          " (Pannocchia and Rawlings 2003); e.g. an output disturbance on a state that the model "
          "integrates (eigenvalue 1 of A) cannot be told apart from that state"));
    }
  }
};

// d is a constant offset on every input: Bd = B, Cd = 0 (ND = NU).
template <int NX, int NU, typename Scalar>
[[nodiscard]] DisturbanceModel<NX, NU, NU, Scalar> input_disturbance_model(
    const DiscreteLtiModel<NX, NU, Scalar>& model) {
  DisturbanceModel<NX, NU, NU, Scalar> dm;
  dm.model = model;
  dm.Bd = model.B;
  return dm;
}

// d(s) is a constant bias on the measured state component components[s]: Bd = 0, Cd = e_c.
// Throws std::invalid_argument on a component outside [0, NX) or repeated.
template <int ND, int NX, int NU, typename Scalar>
[[nodiscard]] DisturbanceModel<NX, NU, ND, Scalar> output_disturbance_model(
    const DiscreteLtiModel<NX, NU, Scalar>& model, const std::array<int, ND>& components) {
  DisturbanceModel<NX, NU, ND, Scalar> dm;
  dm.model = model;
  for (int s = 0; s < ND; ++s) {
    const int c = components[static_cast<std::size_t>(s)];
    if (c < 0 || c >= NX || (dm.Cd.row(c).array() != Scalar(0)).any()) {
      RLMPC_THROW(std::invalid_argument, detail::message(
          "output_disturbance_model: component ", c, " is outside [0, ", NX, ") or repeated"));
    }
    dm.Cd(c, s) = Scalar(1);
  }
  return dm;
}

}  // namespace rlmpc
