# The same 64-bit ARM Linux target as aarch64-linux-gnu.cmake, compiled by clang++ instead of
# g++-aarch64-linux-gnu: clang is a cross compiler for every target it supports, and it uses
# that toolchain's libstdc++, glibc and binutils (so g++-aarch64-linux-gnu is installed either
# way). For the same test files it takes about half of g++'s compile time (docs/embedded.md);
# tools/test-aarch64.sh --clang uses it.
include(${CMAKE_CURRENT_LIST_DIR}/aarch64-linux-gnu.cmake)
set(CMAKE_CXX_COMPILER clang++)
set(CMAKE_CXX_COMPILER_TARGET aarch64-linux-gnu)
set(CMAKE_C_COMPILER clang)
set(CMAKE_C_COMPILER_TARGET aarch64-linux-gnu)
