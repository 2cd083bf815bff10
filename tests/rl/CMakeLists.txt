rlmpc_add_test(rl_tests
  SOURCES test_random.cpp test_replay_buffer.cpp test_exploration_noise.cpp test_ddpg.cpp
          test_ddpg_learning.cpp
  LABELS rl)
# allocation_counter.hpp replaces the global operator new: its own executable.
rlmpc_add_test(rl_allocation_tests
  SOURCES test_ddpg_allocation.cpp
  LABELS rl)
rlmpc_count_allocations(rl_allocation_tests)
