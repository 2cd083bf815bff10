find_package(GTest REQUIRED)
include(GoogleTest)

# rlmpc_add_test(<name> SOURCES <files...> [LABELS <labels...>])
#   One GoogleTest executable. Keep executables per module or per concept: template-heavy code
#   compiles slowly and this lets the two cores build several at once.
function(rlmpc_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  rlmpc_project_target(${name})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE RLMPC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

# One folder of tests per library module; a module's folder joins the suite once it exists.
foreach(module model qp mpc reference nn rl control io eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

add_subdirectory(downstream)
