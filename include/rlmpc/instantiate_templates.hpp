// Opt-in build-time saving for programs with many translation units (docs/architecture.md,
// "Build time"). The paper's QUBE controllers are the heaviest instantiations in rlmpc: one
// Mpc<4, 1, 50, double> costs about 20 s of compile time in every file that constructs or
// steps it. A program that
//   1. compiles every file with RLMPC_EXTERN_TEMPLATES defined (e.g.
//      target_compile_definitions(my_controller PRIVATE RLMPC_EXTERN_TEMPLATES)), and
//   2. includes this header in exactly one of its .cpp files,
// compiles them once, in that file; every other file sees an `extern template` declaration (at
// the end of each class's own header) and only calls the compiled code. Behaviour and speed are
// the same: only where the code is compiled changes. Both steps use the same flags for all
// files (a file compiled with other -O/-march flags than the instantiating one would call code
// built with that one's flags). Without RLMPC_EXTERN_TEMPLATES this header is harmless: its
// explicit instantiations merge with the implicit ones.
#pragma once

// (An explicit instantiation may follow an `extern template` of the same class in one file, so
// this header works with RLMPC_EXTERN_TEMPLATES defined here too.)
#include "rlmpc/mpc/drmpc.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"

// Keep this list equal to the `extern template` lines at the end of those headers: a class
// declared there but missing here is a link error, one here but not there saves nothing.
template class rlmpc::Mpc<4, 1, 50, double, 1>;
template class rlmpc::Drmpc<4, 1, 50, 10, double, 1>;
