# Cross-compiling for 64-bit ARM Linux (a Raspberry Pi class board) with Debian's
# g++-aarch64-linux-gnu; the tests then run under qemu-user (tools/test-aarch64.sh).
# Eigen is header-only and architecture independent: the host's /usr/include/eigen3 is used.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
# Programs (cmake, the test discovery's emulator) from the host; libraries and packages (the
# cross-built GoogleTest under CMAKE_PREFIX_PATH) from the target's prefixes; Eigen's headers
# from the host (header-only, the same on every architecture).
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# gtest_discover_tests and ctest run the test executables through qemu-user.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu)
