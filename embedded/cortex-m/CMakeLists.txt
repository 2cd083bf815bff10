# The Cortex-M closed loops (closed_loops.cpp) and on-device learning (on_device_learning.cpp),
# a project of its own, outside the main build: tools/test-cortex-m.sh configures it twice, with
# cmake/toolchains/arm-none-eabi-cortex-m7.cmake (the bare-metal executables, run under
# qemu-system-arm's mps2-an500) and without (the host build of the same source, whose output
# the target's is compared with). docs/embedded.md.
cmake_minimum_required(VERSION 3.20)
project(rlmpc_cortex_m LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# The optimization level (RLMPC_MCU_OPTIMIZATION, -O3 as the main build's examples and
# benchmarks, whose figures docs/ reports; docs/embedded.md compares -O2 and -O3).
set(RLMPC_MCU_OPTIMIZATION "-O3" CACHE STRING "optimization flag of the Cortex-M programs and their host builds")
set(CMAKE_CXX_FLAGS_RELEASE "${RLMPC_MCU_OPTIMIZATION} -DNDEBUG")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
get_filename_component(rlmpc_root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

# RLMPC_MCU_STRICT_FP: the same floating-point operations in the same order on both machines,
# no fused multiply-adds (-ffp-contract=off; g++'s default for GNU C++ is =fast, which on the
# Cortex-M7 turns a*b + c into vfma) and, on the host, no SIMD (Eigen's SSE/AVX kernels sum
# dot products in another order than its scalar code, the only code it has for Cortex-M), and
# Eigen's product blocking fixed to the same cache sizes (closed_loops.cpp), and glibc's
# hypotf on the target (startup.cpp).
option(RLMPC_MCU_STRICT_FP "no FMA contraction, no host SIMD" OFF)

# One program from `source`, compiled with the definitions that follow it.
function(rlmpc_mcu_program name source)
  add_executable(${name} ${source})
  target_compile_definitions(${name} PRIVATE ${ARGN})
  # The compact storage layout of the MPC and its solver (include/rlmpc/core/storage_layout.hpp:
  # 111 kB less RAM for the paper's float MPC, the 256 KiB goal), on both machines, so that
  # the host's build of the same source does the same operations.
  target_compile_definitions(${name} PRIVATE RLMPC_COMPACT_STORAGE=1)
  target_include_directories(${name} PRIVATE "${rlmpc_root}/include" "${rlmpc_root}/examples")
  target_link_libraries(${name} PRIVATE Eigen3::Eigen)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  # GCC 12 at -O3 reports false maybe-uninitialized warnings on fixed-size Eigen temporaries
  # (cmake/rlmpc_project_options.cmake turns off the same ones for its -O3 targets).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${name} PRIVATE -Wno-uninitialized -Wno-maybe-uninitialized
      -Wno-aggressive-loop-optimizations)
  endif()
  if(RLMPC_MCU_STRICT_FP)
    target_compile_options(${name} PRIVATE -ffp-contract=off)
    target_compile_definitions(${name} PRIVATE RLMPC_MCU_FIXED_CACHE_SIZES)
    if(NOT CMAKE_CROSSCOMPILING)
      target_compile_definitions(${name} PRIVATE EIGEN_DONT_VECTORIZE)
    endif()
  endif()
  if(CMAKE_CROSSCOMPILING)
    # The freestanding configuration (include/rlmpc/core/error.hpp): no exceptions, no RTTI;
    # the library's errors reach rlmpc_error_handler in startup.cpp.
    target_compile_options(${name} PRIVATE -fno-exceptions -fno-rtti)
    target_sources(${name} PRIVATE startup.cpp)
    target_compile_options(${name} PRIVATE -ffunction-sections -fdata-sections -fstack-usage)
    target_link_options(${name} PRIVATE -nostartfiles --specs=nosys.specs
      "-T${CMAKE_CURRENT_SOURCE_DIR}/mps2-an500.ld" -Wl,--gc-sections -Wl,--wrap=malloc
      "-Wl,-Map=$<TARGET_FILE:${name}>.map")
    set_target_properties(${name} PROPERTIES SUFFIX ".elf"
      LINK_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/mps2-an500.ld")
  endif()
endfunction()

function(rlmpc_mcu_executable name)
  rlmpc_mcu_program(${name} closed_loops.cpp ${ARGN})
endfunction()

# Every controller in one program (the host comparison; the RAM of all of them together) and
# one program per controller (its own flash and RAM).
rlmpc_mcu_executable(closed_loops_all)
if(CMAKE_CROSSCOMPILING)
  foreach(controller MPC DRMPC NNMPC WARMSTART RLPLUSMPC)
    string(TOLOWER ${controller} lower)
    rlmpc_mcu_executable(closed_loops_${lower} RLMPC_MCU_${controller}=1)
  endforeach()
  # The issue's RAM goal: MPC, NNMPC and RL + MPC inference in one program.
  rlmpc_mcu_executable(closed_loops_mpc_nnmpc_rlplusmpc RLMPC_MCU_MPC=1 RLMPC_MCU_NNMPC=1 RLMPC_MCU_RLPLUSMPC=1)
  # The footprint of the start-up code, the runtime and the output alone (no controller).
  rlmpc_mcu_executable(closed_loops_none RLMPC_MCU_NONE=1)
endif()
# On-device learning (on_device_learning.cpp): Algorithm 1's DDPG updates in the RL + MPC loop.
rlmpc_mcu_program(on_device_learning on_device_learning.cpp)
