rlmpc_add_test(qp_tests
  SOURCES test_active_set_solver.cpp test_warm_start_degenerate.cpp
  LABELS qp)
rlmpc_add_test(qp_random_tests
  SOURCES test_random_qps.cpp
  LABELS qp)
rlmpc_add_test(qp_maros_meszaros_tests
  SOURCES test_maros_meszaros.cpp
  LABELS qp)
# Replaces the global operator new: one translation unit, its own executable.
rlmpc_add_test(qp_allocation_tests
  SOURCES test_qp_allocation.cpp
  LABELS qp)
rlmpc_count_allocations(qp_allocation_tests)
rlmpc_add_test(qp_bounds_only_tests
  SOURCES test_bounds_only.cpp
  LABELS qp)
