# The random-QP generator and the KKT checker, compiled once for the qp tests that link it.
add_library(qp_test_support STATIC qp_test_support.cpp)
rlmpc_project_target(qp_test_support)
target_link_libraries(qp_test_support PUBLIC Eigen3::Eigen)

rlmpc_add_test(qp_tests
  SOURCES test_active_set_solver.cpp test_warm_start_degenerate.cpp test_random_qps.cpp
          test_maros_meszaros.cpp test_bounds_only.cpp test_qp_hostile.cpp
          test_cold_solves.cpp
  LABELS qp)
# Replaces the global operator new: one translation unit of its own, plus the support code
# compiled with the same allocation checks (not the library: one definition of Eigen's
# allocation functions per executable).
rlmpc_add_test(qp_allocation_tests
  SOURCES test_qp_allocation.cpp qp_test_support.cpp
  LABELS qp)
rlmpc_count_allocations(qp_allocation_tests)
target_link_libraries(qp_tests PRIVATE qp_test_support)
