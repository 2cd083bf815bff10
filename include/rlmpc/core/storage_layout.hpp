#pragma once
// The compile-time storage choice of the MPC and its QP solver (issue 19: the paper's float
// controllers on a microcontroller with 256 KiB of RAM; issue 17: the host's fast path no
// slower). Both layouts are heap-free and built in place; they differ in what is stored and
// what is recomputed on a step:
//
//   RLMPC_COMPACT_STORAGE=0 (default, the host): the unconstrained plan's state rows
//     (S_r = Gamma_c K_r and the rate and input-reference maps' state rows), the reference
//     part of f (-2 Gamma' W for the referenced components) and the Gram matrix's block
//     H^{-1} A' are stored, so a fast-path step is two contiguous mat-vecs and the solver
//     reads every Gram column contiguously.
//   RLMPC_COMPACT_STORAGE=1 (the Cortex-M build, embedded/cortex-m/CMakeLists.txt): they are
//     not; X_c* = Phi_c x0 + Gamma_c U* is formed from the inputs, the reference part of f as a
//     convolution over the Markov parameters, and H^{-1} A' is read transposed from A H^{-1}.
//     For the paper's float Mpc<4, 1, 50, float> 203,632 B instead of 347,296 B (host sizeof, SSE2;
//     docs/mpc.md "Storage layout", docs/qp.md "Gram storage", docs/embedded.md).
//
// Define it the same way in every translation unit of a program (the classes' layouts differ).
#ifndef RLMPC_COMPACT_STORAGE
#define RLMPC_COMPACT_STORAGE 0
#endif

namespace rlmpc {

inline constexpr bool kCompactStorage = RLMPC_COMPACT_STORAGE != 0;

}  // namespace rlmpc
