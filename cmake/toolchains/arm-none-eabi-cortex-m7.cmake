# Cross-compiling for a Cortex-M7 with its double-precision FPU (FPv5-D16, hard-float ABI) with
# Debian's gcc-arm-none-eabi and newlib: the bare-metal closed loops of embedded/cortex-m/,
# run under QEMU's mps2-an500 (tools/test-cortex-m.sh, docs/embedded.md). Eigen is header-only:
# the host's /usr/include/eigen3 is used.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
# No operating system to link a test program against: CMake's compiler checks build a library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(RLMPC_CORTEX_M_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${RLMPC_CORTEX_M_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${RLMPC_CORTEX_M_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${RLMPC_CORTEX_M_FLAGS}")
set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
