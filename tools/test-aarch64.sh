#!/usr/bin/env bash
# The numerical test suites (labels model, qp, mpc, nn, rl, reference and their hostile tests)
# cross-built for 64-bit ARM Linux with Debian's g++-aarch64-linux-gnu and run under qemu-user:
# Eigen's NEON paths and rlmpc's numerics on a second architecture (docs/embedded.md).
#   tools/test-aarch64.sh            install what is missing, build with g++-aarch64-linux-gnu, run
#   tools/test-aarch64.sh --clang    the same tests compiled by clang++ for the same target (CI's
#                                    choice: half of g++'s compile time; docs/embedded.md)
# Builds in build/aarch64/ (GoogleTest from Debian's googletest sources, then rlmpc's tests in
# rlmpc/, or rlmpc-clang/ with --clang).
set -euo pipefail
cd "$(dirname "$0")/.."
compiler=gcc
case "${1:-}" in
  "") ;;
  --clang) compiler=clang ;;
  *) echo "test-aarch64: unknown option $1 (known: --clang)" >&2; exit 2 ;;
esac
tools/install-deps.sh --aarch64
[ $compiler = clang ] && tools/install-deps.sh --sanitizer  # Debian's clang package
build=build/aarch64
toolchain=$PWD/cmake/toolchains/aarch64-linux-gnu.cmake
if [ ! -f "$build/deps/lib/libgtest.a" ]; then
  cmake -S /usr/src/googletest -B "$build/googletest" -DCMAKE_TOOLCHAIN_FILE="$toolchain" \
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PWD/$build/deps" -DBUILD_GMOCK=OFF
  cmake --build "$build/googletest" -j2
  cmake --install "$build/googletest"
fi
suite=$build/rlmpc
if [ $compiler = clang ]; then
  suite=$build/rlmpc-clang
  toolchain=$PWD/cmake/toolchains/aarch64-linux-gnu-clang.cmake
fi
cmake -S . -B "$suite" -DCMAKE_TOOLCHAIN_FILE="$toolchain" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$PWD/$build/deps" -DRLMPC_BUILD_EXAMPLES=OFF -DRLMPC_BUILD_BENCHMARKS=OFF \
  -DRLMPC_DOWNSTREAM_TESTS=OFF -DRLMPC_NATIVE=OFF
# One target for the nine executables (tests/CMakeLists.txt: listed one by one, make builds them
# one after another, a single translation unit each).
cmake --build "$suite" -j2 --target rlmpc_numerical_tests
# ctest runs the longest tests first once it knows their cost (Testing/Temporary/CTestCostData.txt,
# written by a run); a fresh build does not know them, and the emulator's four longest tests
# (the DDPG learning tests: 20-43 s each under qemu-user, 0.1 s natively: every floating-point
# operation is a call into qemu, 4.5-10 ns each: docs/embedded.md) could then run one after
# another at the end of a -j2 run. Seed their cost when none is known.
costs=$suite/Testing/Temporary/CTestCostData.txt
if [ ! -f "$costs" ]; then
  mkdir -p "$(dirname "$costs")"
  printf '%s 1 60\n' DdpgLearning.ScalarLqrReachesTheRiccatiGain \
    DdpgLearning.Td3ScalarLqrReachesTheRiccatiGain DdpgLearning.BanditReachesTheClosedFormOptimalAction \
    DdpgLearning.Td3BanditReachesTheClosedFormOptimalAction >"$costs"
  echo --- >>"$costs"
fi
# The executables not built here have only a placeholder test without labels; the hostile label
# then selects the bad-input tests of the built ones.
(cd "$suite" && ctest -j2 --output-on-failure --no-tests=error -L 'model|qp|mpc|nn|rl|reference|hostile')
