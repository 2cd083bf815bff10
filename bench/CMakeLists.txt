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
