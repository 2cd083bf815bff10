cmake_minimum_required(VERSION 3.20)

# The version lives in one place, include/rlmpc/version.hpp; the project takes it from there.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/rlmpc/version.hpp rlmpc_version_lines
     REGEX "^#define RLMPC_VERSION_(MAJOR|MINOR|PATCH) [0-9]+$")
foreach(part MAJOR MINOR PATCH)
  string(REGEX REPLACE ".*#define RLMPC_VERSION_${part} ([0-9]+).*" "\\1" rlmpc_version_${part}
         "${rlmpc_version_lines}")
endforeach()
project(rlmpc VERSION ${rlmpc_version_MAJOR}.${rlmpc_version_MINOR}.${rlmpc_version_PATCH}
        LANGUAGES CXX
        DESCRIPTION "Header-only C++20 library for reinforcement-learning-assisted model predictive control")

# Tests, examples and benchmarks build by default only when rlmpc is the top-level project,
# so that add_subdirectory/FetchContent users get just the library target.
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(RLMPC_IS_TOP_LEVEL ON)
else()
  set(RLMPC_IS_TOP_LEVEL OFF)
endif()
# Each also needs its own dependency. Unless set with -DRLMPC_BUILD_<PART>=ON/OFF, a part
# follows its dependency on every configure: ON when rlmpc is the top-level project and the
# dependency is found, else OFF with a message saying what to install (so installing it later
# and re-running cmake turns the part on; asking for a part whose dependency is missing fails
# in that part's find_package with CMake's own message).
foreach(part_dep "TESTS;GTest;GoogleTest (libgtest-dev)"
                 "EXAMPLES;CLI11;CLI11 (libcli11-dev)"
                 "BENCHMARKS;benchmark;Google Benchmark (libbenchmark-dev)")
  list(GET part_dep 0 part)
  list(GET part_dep 1 dependency)
  list(GET part_dep 2 package)
  if(NOT DEFINED CACHE{RLMPC_BUILD_${part}})
    set(RLMPC_BUILD_${part} OFF)
    if(RLMPC_IS_TOP_LEVEL)
      find_package(${dependency} CONFIG QUIET)
      if(NOT ${dependency}_FOUND)
        find_package(${dependency} QUIET)
      endif()
      if(${dependency}_FOUND)
        set(RLMPC_BUILD_${part} ON)
      else()
        string(TOLOWER ${part} what)
        message(STATUS "rlmpc: ${package} not found, so the ${what} are off "
                       "(tools/install-deps.sh installs it)")
      endif()
    endif()
  endif()
endforeach()
# (CMP0077: a normal variable set above takes precedence; option() documents the switches.)
option(RLMPC_BUILD_TESTS "Build the rlmpc test suite (needs GoogleTest)" OFF)
option(RLMPC_BUILD_EXAMPLES "Build the rlmpc examples (needs CLI11)" OFF)
option(RLMPC_BUILD_BENCHMARKS "Build the rlmpc benchmarks (needs Google Benchmark)" OFF)
# The libtorch side-by-side benchmark (bench/bench_torch.cpp, docs/benchmarks.md): off unless
# asked for, so the default configure never looks for Torch.
option(RLMPC_BENCH_TORCH "Build bench_torch, rlmpc against libtorch (needs Torch: tools/install-deps.sh --torch)" OFF)
option(RLMPC_INSTALL "Generate the install target" ${RLMPC_IS_TOP_LEVEL})
option(RLMPC_NATIVE "Build the project's own targets with -march=native (never forced on users)" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# Before the target: its INSTALL_INTERFACE reads CMAKE_INSTALL_INCLUDEDIR when the target is
# declared, and that variable only exists after GNUInstallDirs (a fresh configure would
# otherwise export an empty include directory).
include(GNUInstallDirs)

# The library: one INTERFACE target. It forces no flags on its users, only C++20 and Eigen.
add_library(rlmpc INTERFACE)
add_library(rlmpc::rlmpc ALIAS rlmpc)
target_compile_features(rlmpc INTERFACE cxx_std_20)
target_include_directories(rlmpc INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rlmpc INTERFACE Eigen3::Eigen)

include(cmake/rlmpc_project_options.cmake)

if(RLMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RLMPC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(RLMPC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
elseif(RLMPC_BENCH_TORCH)
  message(FATAL_ERROR "rlmpc: RLMPC_BENCH_TORCH=ON needs the benchmarks (RLMPC_BUILD_BENCHMARKS, Google Benchmark)")
endif()

if(RLMPC_INSTALL)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS rlmpc EXPORT rlmpcTargets)
  install(EXPORT rlmpcTargets NAMESPACE rlmpc:: DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/rlmpc)
  configure_package_config_file(cmake/rlmpcConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/rlmpcConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/rlmpc)
  # Header-only and architecture independent: any 64/32-bit consumer may use it.
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rlmpcConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rlmpcConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/rlmpcConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/rlmpc)
  # pkg-config, next to the CMake package (header-only, so in the architecture-independent
  # datadir). Relocatable: the prefix is found from the .pc file's own place
  # (<prefix>/share/pkgconfig), so `cmake --install --prefix` anywhere works; an absolute
  # include dir is taken as given.
  if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
    set(RLMPC_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
  else()
    set(RLMPC_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
  endif()
  configure_file(cmake/rlmpc.pc.in ${CMAKE_CURRENT_BINARY_DIR}/rlmpc.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rlmpc.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
  # The shipped NNMPC weights (weight file and constexpr header, docs/nnmpc.md) for users who
  # run the QUBE controllers without training their own.
  install(FILES examples/weights/nnmpc_qube_float.rlw examples/weights/nnmpc_qube_float.hpp
          DESTINATION ${CMAKE_INSTALL_DATADIR}/rlmpc/weights)
endif()
