rlmpc_add_test(rl_tests
  SOURCES test_random.cpp test_replay_buffer.cpp test_exploration_noise.cpp
  LABELS rl)
rlmpc_add_test(rl_ddpg_tests
  SOURCES test_ddpg.cpp
  LABELS rl)
# allocation_counter.hpp replaces the global operator new: its own executable.
rlmpc_add_test(rl_allocation_tests
  SOURCES test_ddpg_allocation.cpp
  LABELS rl allocation)
target_compile_definitions(rl_allocation_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# GCC 12 at -O1 (sanitizer preset) sees the replaced operator new (malloc) and delete (free)
# inlined into each other and reports a false -Wmismatched-new-delete.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(rl_allocation_tests PRIVATE -Wno-mismatched-new-delete)
endif()
rlmpc_add_test(rl_learning_tests
  SOURCES test_ddpg_learning.cpp
  LABELS rl)
