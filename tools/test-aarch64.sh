#!/usr/bin/env bash
# The numerical test suites (labels model, qp, mpc, nn, rl, reference and their hostile tests)
# cross-built for 64-bit ARM Linux with Debian's g++-aarch64-linux-gnu and run under qemu-user:
# Eigen's NEON paths and rlmpc's numerics on a second architecture (docs/embedded.md).
#   tools/test-aarch64.sh            install what is missing, build, run
# Builds in build/aarch64/ (GoogleTest from Debian's googletest sources, then rlmpc's tests).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh googletest g++-aarch64-linux-gnu qemu-user
build=build/aarch64
toolchain=$PWD/cmake/toolchains/aarch64-linux-gnu.cmake
if [ ! -f "$build/deps/lib/libgtest.a" ]; then
  cmake -S /usr/src/googletest -B "$build/googletest" -DCMAKE_TOOLCHAIN_FILE="$toolchain" \
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PWD/$build/deps" -DBUILD_GMOCK=OFF
  cmake --build "$build/googletest" -j2
  cmake --install "$build/googletest"
fi
cmake -S . -B "$build/rlmpc" -DCMAKE_TOOLCHAIN_FILE="$toolchain" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$PWD/$build/deps" -DRLMPC_BUILD_EXAMPLES=OFF -DRLMPC_BUILD_BENCHMARKS=OFF \
  -DRLMPC_DOWNSTREAM_TESTS=OFF -DRLMPC_NATIVE=OFF
targets=(model_tests qp_tests mpc_tests nn_tests nn_gradient_tests_1 nn_gradient_tests_2
         nn_gradient_tests_3 rl_tests reference_tests)
cmake --build "$build/rlmpc" -j2 --target "${targets[@]}"
# The executables not built here have only a placeholder test without labels; the hostile label
# then selects the bad-input tests of the built ones.
(cd "$build/rlmpc" && ctest -j2 --output-on-failure --no-tests=error -L 'model|qp|mpc|nn|rl|reference|hostile')
