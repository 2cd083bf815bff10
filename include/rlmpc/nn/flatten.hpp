// RLMPC_FLATTEN marks the small register-resident kernels of the networks and of Adam: GCC and
// Clang then inline every call inside the marked function (Eigen's fixed-size assignments
// included), so that the kernel's speed does not depend on the inliner's growth budget for the
// translation unit it is compiled in. Measured (GCC 12, -O3 -march=native): the actor forward
// took 430-540 ns instead of 85-105 ns in a benchmark file with many instantiations, where GCC
// had stopped inlining the `acc += column * a(j)` assignment of the chunked kernel, so the
// accumulator went through memory on every input. Other compilers: no attribute.
#pragma once

#if defined(__GNUC__) || defined(__clang__)
#define RLMPC_FLATTEN __attribute__((flatten))
#else
#define RLMPC_FLATTEN
#endif
