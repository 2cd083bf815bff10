rlmpc_add_test(nn_tests
  SOURCES test_activation.cpp test_flush_denormals.cpp test_optimizer.cpp test_weight_file.cpp
          test_supervised_training.cpp
  LABELS nn)

# Gradient checks split in three executables so that each compiles in well under a minute.
foreach(set 1 2 3)
  rlmpc_add_test(nn_gradient_tests_${set} SOURCES test_gradients.cpp LABELS nn)
  target_compile_definitions(nn_gradient_tests_${set} PRIVATE RLMPC_NN_GRADIENT_SET=${set})
endforeach()


# Header export: a generator writes the headers of seeded networks at build time; the test
# compiles them in and compares with the same networks built at run time.
add_executable(nn_export_generator export_generator.cpp)
rlmpc_project_target(nn_export_generator)
set(RLMPC_NN_EXPORT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${RLMPC_NN_EXPORT_DIR}/exported_float.hpp ${RLMPC_NN_EXPORT_DIR}/exported_double.hpp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${RLMPC_NN_EXPORT_DIR}
  COMMAND nn_export_generator ${RLMPC_NN_EXPORT_DIR}/exported_float.hpp ${RLMPC_NN_EXPORT_DIR}/exported_double.hpp
  DEPENDS nn_export_generator
  COMMENT "Exporting the nn test networks as C++ headers")
rlmpc_add_test(nn_header_export_tests
  SOURCES test_header_export.cpp ${RLMPC_NN_EXPORT_DIR}/exported_float.hpp ${RLMPC_NN_EXPORT_DIR}/exported_double.hpp
  LABELS nn)
target_include_directories(nn_header_export_tests PRIVATE ${RLMPC_NN_EXPORT_DIR})

