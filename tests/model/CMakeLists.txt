rlmpc_add_test(model_tests
  SOURCES test_qube_servo2.cpp test_zoh_discretization.cpp test_matrix_exponential.cpp test_rk4.cpp
          test_model_hostile.cpp
  LABELS model)
