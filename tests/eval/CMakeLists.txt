rlmpc_add_test(eval_tests
  SOURCES test_closed_loop.cpp test_csv_log.cpp test_eval_hostile.cpp
  LABELS eval)
