rlmpc_add_test(qp_tests
  SOURCES test_active_set_solver.cpp
  LABELS qp)
