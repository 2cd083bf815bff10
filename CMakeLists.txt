cmake_minimum_required(VERSION 3.20)
project(rlmpc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Header-only C++20 library for reinforcement-learning-assisted model predictive control")

# Tests, examples and benchmarks build by default only when rlmpc is the top-level project,
# so that add_subdirectory/FetchContent users get just the library target.
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(RLMPC_IS_TOP_LEVEL ON)
else()
  set(RLMPC_IS_TOP_LEVEL OFF)
endif()
option(RLMPC_BUILD_TESTS "Build the rlmpc test suite" ${RLMPC_IS_TOP_LEVEL})
option(RLMPC_BUILD_EXAMPLES "Build the rlmpc examples" ${RLMPC_IS_TOP_LEVEL})
option(RLMPC_BUILD_BENCHMARKS "Build the rlmpc benchmarks" ${RLMPC_IS_TOP_LEVEL})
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
endif()
