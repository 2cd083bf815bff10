rlmpc_add_test(io_tests
  SOURCES test_plant_io.cpp test_state_estimator.cpp test_simulated_qube.cpp
          test_fixed_rate_loop.cpp test_faults.cpp
  LABELS io)

# Allocation-freedom of the loop: the counting operator new lives in this executable only.
rlmpc_add_test(io_allocation_tests SOURCES test_loop_allocation.cpp LABELS io)
target_compile_definitions(io_allocation_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# GCC 12 at -O1 and above inlines the replaced operator delete (std::free) into gtest's
# `new TestClass` and reports a malloc/free mismatch it cannot see through (-Werror breaks the
# sanitizer build); the pairing is correct, both come from allocation_counter.hpp.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(io_allocation_tests PRIVATE -Wno-mismatched-new-delete)
endif()

# The lab profile against the paper's MPC (its own executable: the MPC is slow to compile).
rlmpc_add_test(io_lab_tests SOURCES test_lab_profile.cpp LABELS io)
