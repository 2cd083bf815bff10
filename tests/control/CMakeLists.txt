# NNMPC (policy, dataset generation, training, shipped weights); one translation unit each
# (unity build, tests/CMakeLists.txt): the files share the DRMPC and network instantiations.
rlmpc_add_test(nnmpc_tests
  SOURCES test_nnmpc_policy.cpp test_nnmpc_dataset.cpp test_nnmpc_training.cpp test_nnmpc_weights.cpp
  LABELS control)
# RLMPC (reward, supervisor, recovery shield, Warm Start RL, RL + MPC, LQR network, trainer,
# the Algorithm 1 harness: settings, checkpoint selection, training run, Table III)
rlmpc_add_test(rlmpc_tests
  SOURCES test_rlmpc_supervisor.cpp test_recovery_shield.cpp test_rlmpc_architectures.cpp
          test_lqr_network.cpp test_rlmpc_trainer.cpp test_rlmpc_experiment.cpp
  LABELS control)
