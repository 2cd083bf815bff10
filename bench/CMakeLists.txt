find_package(benchmark REQUIRED)

# One benchmark executable per library module, built -O3 (-march=native when RLMPC_NATIVE).
# Largest compile first (see examples/CMakeLists.txt).
set(RLMPC_BENCHMARKS bench_control bench_nn bench_rl bench_qp bench_nnmpc bench_mpc bench_io
                     bench_model)
foreach(bench ${RLMPC_BENCHMARKS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${bench}.cpp)
    add_executable(${bench} ${bench}.cpp)
    rlmpc_project_target(${bench} OPTIMIZED)
    target_link_libraries(${bench} PRIVATE benchmark::benchmark benchmark::benchmark_main)
    target_compile_definitions(${bench} PRIVATE RLMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endforeach()

# rlmpc and libtorch side by side (issue 20 item 4), only when asked for: -DRLMPC_BENCH_TORCH=ON.
# Not part of CI; libtorch is no dependency of the library or of any other target.
if(RLMPC_BENCH_TORCH)
  find_package(Torch CONFIG QUIET)
  if(NOT Torch_FOUND)
    message(FATAL_ERROR "rlmpc: RLMPC_BENCH_TORCH=ON, but CMake did not find Torch (TorchConfig.cmake). "
                        "On Debian: tools/install-deps.sh --torch (libtorch-dev); elsewhere pass "
                        "-DTorch_DIR=<libtorch>/share/cmake/Torch, or configure with -DRLMPC_BENCH_TORCH=OFF")
  endif()
  message(STATUS "rlmpc: bench_torch against Torch ${Torch_VERSION} (${TORCH_LIBRARY})")
  add_executable(bench_torch bench_torch.cpp)
  rlmpc_project_target(bench_torch OPTIMIZED)
  target_link_libraries(bench_torch PRIVATE benchmark::benchmark benchmark::benchmark_main torch ${CMAKE_DL_LIBS})
endif()
