# Every example is one readable file, built with the project's optimisation flags (-O3, and
# -march=native when RLMPC_NATIVE) because their timing and cost figures are quoted in docs/.
set(RLMPC_EXAMPLES qube_model pendulum_compare train_nnmpc hardware_loop train_rlmpc
                   double_integrator reference_downsampling)
foreach(example ${RLMPC_EXAMPLES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${example}.cpp)
    add_executable(${example} ${example}.cpp)
    rlmpc_project_target(${example} OPTIMIZED)
    target_compile_definitions(${example} PRIVATE
      RLMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endforeach()
