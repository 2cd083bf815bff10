rlmpc_add_test(rl_tests
  SOURCES test_random.cpp test_replay_buffer.cpp test_exploration_noise.cpp test_ddpg.cpp
          test_ddpg_learning.cpp
  LABELS rl)
