rlmpc_add_test(mpc_condensing_tests SOURCES test_condensed_qp.cpp LABELS mpc)
rlmpc_add_test(mpc_controller_tests SOURCES test_linear_mpc.cpp LABELS mpc)
rlmpc_add_test(mpc_float_tests SOURCES test_mpc_float.cpp LABELS mpc)
rlmpc_add_test(mpc_drmpc_tests SOURCES test_drmpc.cpp LABELS mpc)

# Allocation-freedom of Mpc/Drmpc steps: the counting operator new lives in this executable only.
rlmpc_add_test(mpc_allocation_tests SOURCES test_mpc_allocation.cpp LABELS mpc)
rlmpc_count_allocations(mpc_allocation_tests)
