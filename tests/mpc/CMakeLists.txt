rlmpc_add_test(mpc_condensing_tests
  SOURCES test_condensed_qp.cpp
  LABELS mpc)
