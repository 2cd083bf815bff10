# The freestanding configuration (include/rlmpc/core/error.hpp, docs/embedded.md): the library
# compiled without exceptions, RTTI or heap, on the host. One small executable (not GoogleTest:
# GoogleTest is built with exceptions), three ctest entries.
add_executable(freestanding_check freestanding_check.cpp)
rlmpc_project_target(freestanding_check)
# Its own instantiations: rlmpc_instances is compiled with exceptions, and mixing the two
# versions of an inline function in one program would break the one-definition rule.
set_target_properties(freestanding_check PROPERTIES RLMPC_OWN_INSTANTIATIONS ON)
target_compile_options(freestanding_check PRIVATE -fno-exceptions -fno-rtti)
# Eigen's own check, on from construction to the end of the steps: in the Debug (sanitizer)
# build an Eigen allocation fails its assertion; in Release, where eigen_assert is compiled out,
# the counting wrappers below see it.
target_compile_definitions(freestanding_check PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# The microcontroller's storage layout (include/rlmpc/core/storage_layout.hpp, as
# embedded/cortex-m builds it): its host build and test here (its own instantiations, above).
target_compile_definitions(freestanding_check PRIVATE RLMPC_COMPACT_STORAGE=1)
# Heap use counted by link time: the program's own references to the allocation functions go to
# the counting wrappers in freestanding_check.cpp (references inside the shared C and C++ runtimes
# are not affected: their start-up is not ours). The sanitizers replace malloc themselves, so
# their build checks the behaviour without the count.
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  target_compile_definitions(freestanding_check PRIVATE RLMPC_FREESTANDING_COUNT_HEAP=1)
  foreach(symbol malloc calloc realloc _Znwm)
    target_link_options(freestanding_check PRIVATE "LINKER:--wrap=${symbol}")
  endforeach()
endif()
add_test(NAME freestanding.closed_loop COMMAND freestanding_check)
set(closed_loop_output "freestanding closed loop: 200 steps Ok")
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  # The count must have seen the deliberate probe (the wrappers are live), and nothing else:
  # construction and steps heap-free.
  set(closed_loop_output "heap: probe 1 \\(wrappers live\\), network 0, Mpc 0 allocations while constructing, 0 during the steps\n${closed_loop_output}")
endif()
set_tests_properties(freestanding.closed_loop PROPERTIES
  PASS_REGULAR_EXPRESSION "${closed_loop_output}"
  FAIL_REGULAR_EXPRESSION "heap allocation")
add_test(NAME freestanding.error_handler_mpc COMMAND freestanding_check bad-mpc)
set_tests_properties(freestanding.error_handler_mpc PROPERTIES
  PASS_REGULAR_EXPRESSION "rlmpc_error_handler: std::invalid_argument at [^ ]*mpc/[a-z_]+\\.hpp:[0-9]+ in [a-z_]+: input weight R must be symmetric positive definite")
add_test(NAME freestanding.error_handler_network COMMAND freestanding_check bad-network)
set_tests_properties(freestanding.error_handler_network PROPERTIES
  PASS_REGULAR_EXPRESSION "rlmpc_error_handler: std::invalid_argument at [^ ]*nn/parameter_check\\.hpp:[0-9]+ in check_parameters: freestanding_check")
set_tests_properties(freestanding.closed_loop freestanding.error_handler_mpc freestanding.error_handler_network
  PROPERTIES LABELS freestanding)
