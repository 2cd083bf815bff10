# Runs a command and checks its exit code and its output (stdout and stderr together):
#
#   cmake -DCODE=<exit code> -DMATCH=<regex> [-DSETUP=<sh command>] -P expect_exit.cmake -- <command> <args...>
#
# SETUP runs first with sh -c (to create a bad input file); the test fails if it fails, if the
# exit code differs from CODE or if the output does not match MATCH. PASS_REGULAR_EXPRESSION alone
# would ignore the exit code; this checks both.
set(command)
set(after_separator FALSE)
math(EXPR last "${CMAKE_ARGC} - 1")
foreach(i RANGE ${last})
  if(after_separator)
    list(APPEND command "${CMAKE_ARGV${i}}")
  elseif("${CMAKE_ARGV${i}}" STREQUAL "--")
    set(after_separator TRUE)
  endif()
endforeach()
if(NOT command)
  message(FATAL_ERROR "expect_exit.cmake: no command after --")
endif()
if(DEFINED SETUP)
  execute_process(COMMAND sh -c "${SETUP}" RESULT_VARIABLE setup_code)
  if(NOT setup_code EQUAL 0)
    message(FATAL_ERROR "setup failed (${setup_code}): ${SETUP}")
  endif()
endif()
execute_process(COMMAND ${command} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(output "${out}${err}")
if(NOT "${code}" STREQUAL "${CODE}")
  message(FATAL_ERROR "exit code ${code}, expected ${CODE}\n--- output:\n${output}")
endif()
if(NOT output MATCHES "${MATCH}")
  message(FATAL_ERROR "the output does not match '${MATCH}'\n--- output:\n${output}")
endif()
message(STATUS "exit code ${code} and output as expected:\n${output}")
