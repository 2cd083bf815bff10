rlmpc_add_test(io_tests
  SOURCES test_plant_io.cpp test_state_estimator.cpp test_simulated_qube.cpp
          test_fixed_rate_loop.cpp test_faults.cpp test_lab_profile.cpp test_loop_hostile.cpp
          test_generic_loop.cpp
  LABELS io)

# Allocation-freedom of the loop: the counting operator new lives in this executable only.
rlmpc_add_test(io_allocation_tests SOURCES test_loop_allocation.cpp LABELS io)
rlmpc_count_allocations(io_allocation_tests)

# The lab profile against the paper's MPC (its own executable: the MPC is slow to compile).
