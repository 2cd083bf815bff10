# RLMPC (reward, supervisor, Warm Start RL, RL + MPC, trainer)
rlmpc_add_test(rlmpc_supervisor_tests
  SOURCES test_rlmpc_supervisor.cpp
  LABELS control)
