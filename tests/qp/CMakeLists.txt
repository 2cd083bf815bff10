rlmpc_add_test(qp_tests
  SOURCES test_active_set_solver.cpp
  LABELS qp)
rlmpc_add_test(qp_random_tests
  SOURCES test_random_qps.cpp
  LABELS qp)
