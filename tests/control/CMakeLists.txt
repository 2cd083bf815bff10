# RLMPC (reward, supervisor, Warm Start RL, RL + MPC, trainer)
rlmpc_add_test(rlmpc_supervisor_tests
  SOURCES test_rlmpc_supervisor.cpp test_recovery_shield.cpp
  LABELS control)
rlmpc_add_test(rlmpc_architecture_tests
  SOURCES test_rlmpc_architectures.cpp test_lqr_network.cpp
  LABELS control)

# NNMPC (policy, dataset generation, training, shipped weights)
rlmpc_add_test(nnmpc_policy_tests
  SOURCES test_nnmpc_policy.cpp
  LABELS control)
rlmpc_add_test(nnmpc_dataset_tests
  SOURCES test_nnmpc_dataset.cpp test_nnmpc_training.cpp
  LABELS control)
rlmpc_add_test(nnmpc_weights_tests
  SOURCES test_nnmpc_weights.cpp
  LABELS control)
# allocation_counter.hpp replaces the global operator new: its own executable.
rlmpc_add_test(nnmpc_allocation_tests
  SOURCES test_nnmpc_allocation.cpp
  LABELS control)
rlmpc_count_allocations(nnmpc_allocation_tests)
rlmpc_add_test(rlmpc_trainer_tests
  SOURCES test_rlmpc_trainer.cpp
  LABELS control)
# allocation_counter.hpp replaces the global operator new: its own executable.
rlmpc_add_test(rlmpc_allocation_tests
  SOURCES test_rlmpc_allocation.cpp
  LABELS control)
rlmpc_count_allocations(rlmpc_allocation_tests)
