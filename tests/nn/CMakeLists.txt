# Gradient checks split in three executables so that each compiles in well under a minute.
foreach(set 1 2 3)
  rlmpc_add_test(nn_gradient_tests_${set} SOURCES test_gradients.cpp LABELS nn)
  target_compile_definitions(nn_gradient_tests_${set} PRIVATE RLMPC_NN_GRADIENT_SET=${set})
endforeach()
rlmpc_add_test(nn_tests SOURCES test_activation.cpp test_optimizer.cpp LABELS nn)
