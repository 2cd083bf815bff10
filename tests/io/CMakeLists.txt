rlmpc_add_test(io_tests
  SOURCES test_plant_io.cpp test_state_estimator.cpp test_simulated_qube.cpp
          test_fixed_rate_loop.cpp test_faults.cpp test_lab_profile.cpp test_loop_hostile.cpp
          test_generic_loop.cpp
  LABELS io)

# The lab profile against the paper's MPC (its own executable: the MPC is slow to compile).
