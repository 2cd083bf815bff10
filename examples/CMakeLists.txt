# Every example is one readable file (plus flag_value.hpp, their strict parsing of numbers),
# built with the project's optimisation flags (-O3, and -march=native when RLMPC_NATIVE)
# because their timing and cost figures are quoted in docs/.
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

# A malformed number on an example's command line stops it with a message naming the flag
# (examples/flag_value.hpp) instead of running with what std::atof makes of it. The message is
# printed only on that path, so matching it checks the rejection.
if(RLMPC_BUILD_TESTS)
  function(rlmpc_example_rejects name example flag value message)
    add_test(NAME example_flags.${name} COMMAND ${example} ${flag} ${value})
    set_tests_properties(example_flags.${name} PROPERTIES
      PASS_REGULAR_EXPRESSION "${flag}: '${value}' is not ${message}" LABELS examples)
  endfunction()
  rlmpc_example_rejects(decimal_comma train_rlmpc --tau "0,005" "a finite number")
  rlmpc_example_rejects(nan_even_where_inf_is_allowed train_rlmpc --recovery-rate nan "a number")
  rlmpc_example_rejects(trailing_text hardware_loop --seconds 3x "a finite number")
  rlmpc_example_rejects(infinity pendulum_compare --seconds inf "a finite number")
  rlmpc_example_rejects(negative_seed train_nnmpc --seed -1 "a non-negative integer in range")
  rlmpc_example_rejects(integer_out_of_range train_rlmpc --episodes 99999999999 "an integer in range")
endif()
