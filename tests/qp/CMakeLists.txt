# The random-QP generator and the KKT checker, compiled once for the qp tests that link it.
add_library(qp_test_support STATIC qp_test_support.cpp)
rlmpc_project_target(qp_test_support)
target_link_libraries(qp_test_support PUBLIC Eigen3::Eigen)

rlmpc_add_test(qp_tests
  SOURCES test_active_set_solver.cpp test_warm_start_degenerate.cpp
  LABELS qp)
rlmpc_add_test(qp_random_tests
  SOURCES test_random_qps.cpp
  LABELS qp)
rlmpc_add_test(qp_maros_meszaros_tests
  SOURCES test_maros_meszaros.cpp
  LABELS qp)
# Replaces the global operator new: one translation unit of its own, plus the support code
# compiled with the same allocation checks (not the library: one definition of Eigen's
# allocation functions per executable).
rlmpc_add_test(qp_allocation_tests
  SOURCES test_qp_allocation.cpp qp_test_support.cpp
  LABELS qp)
rlmpc_count_allocations(qp_allocation_tests)
rlmpc_add_test(qp_bounds_only_tests
  SOURCES test_bounds_only.cpp
  LABELS qp)
foreach(t qp_tests qp_random_tests qp_maros_meszaros_tests qp_bounds_only_tests)
  target_link_libraries(${t} PRIVATE qp_test_support)
endforeach()
