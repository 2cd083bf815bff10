// Forced-included (g++ -include) into every allocation-counting test executable, before Eigen.
//
// EIGEN_RUNTIME_NO_MALLOC reports a forbidden Eigen allocation through eigen_assert, which
// NDEBUG compiles away: a Release build would then let Eigen's own heap use (which bypasses
// operator new) pass unseen. Keeping eigen_assert live here makes the proof hold in every
// build type; the rest of the code keeps its NDEBUG behaviour.
#pragma once

#include <cstdio>
#include <cstdlib>

#define eigen_assert(x)                                                          \
  do {                                                                           \
    if (!static_cast<bool>(x)) {                                                 \
      std::fprintf(stderr, "%s:%d: Eigen check failed: %s\n", __FILE__, __LINE__, #x); \
      std::abort();                                                              \
    }                                                                            \
  } while (false)
