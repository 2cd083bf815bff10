#pragma once
// Eigen's packet width for a scalar in this build, and row counts rounded up to whole packets:
// the storage of the matrices whose columns the QP solver's products and value updates read (H,
// the Gram blocks, the copy of H^{-1}, qp/active_set_solver.hpp). A column-major matrix whose
// rows are a whole number of packets has every column on a packet boundary, and Eigen's
// fixed-size products take full packets without a scalar tail per column (docs/qp.md "Session
// 19": in cache, y = M x for a 51 x 51 M 164 ns, for 56 x 51 87 ns). One scalar where Eigen does
// not vectorize (the Cortex-M build, EIGEN_DONT_VECTORIZE): no padding, no extra RAM.

#include <Eigen/Core>

namespace rlmpc::detail {

template <typename Scalar>
inline constexpr int kPacketLanes =
    Eigen::internal::packet_traits<Scalar>::Vectorizable ? Eigen::internal::packet_traits<Scalar>::size : 1;

// rows rounded up to whole packets (Eigen::Dynamic stays Dynamic).
template <typename Scalar>
constexpr int packet_rows(int rows) {
  return rows == Eigen::Dynamic ? Eigen::Dynamic : (rows + kPacketLanes<Scalar> - 1) / kPacketLanes<Scalar> * kPacketLanes<Scalar>;
}

}  // namespace rlmpc::detail
