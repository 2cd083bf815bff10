find_package(GTest REQUIRED)
include(GoogleTest)

# rlmpc_add_test(<name> SOURCES <files...> [LABELS <label>])
#   One GoogleTest executable, compiled as ONE translation unit (CMake's unity build): the files
#   of a module instantiate the same fixed-size types (Mpc<4, 1, 50>, the 10-128-1 networks),
#   and template instantiation, not parsing, is what this suite's compile time is made of
#   (docs/architecture.md "Build time": the four mpc test files took 130 s of front end
#   separately, 82 s as one). So a file's file-scope names must not clash with its neighbours'.
#   A module may compile a file that shares little with the others apart, with g++ only, whose
#   cost grows faster than a translation unit's size (UNITY_GROUP in tests/mpc and tests/qp,
#   allocation_tests below; session 16).
function(rlmpc_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  rlmpc_project_target(${name})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE RLMPC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  # One label (the module): gtest_discover_tests flattens PROPERTIES into one list, so a second
  # label would silently become a property name. Refuse it instead of dropping it.
  list(LENGTH ARG_LABELS label_count)
  if(label_count GREATER 1)
    message(FATAL_ERROR "rlmpc_add_test(${name}): one label only, got '${ARG_LABELS}'")
  endif()
  # Test suites whose name starts with "Hostile" (TEST(HostileWeightFile, ...), a typed suite
  # Hostile*) are the bad-input tests of docs/reliability.md: they get the label `hostile`
  # instead of the module's, so `ctest -L hostile` runs exactly them.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-Hostile*:*/Hostile*"
                       PROPERTIES LABELS "${ARG_LABELS}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "Hostile*:*/Hostile*"
                       PROPERTIES LABELS hostile)
endfunction()

# rlmpc_count_allocations(<target>)
#   For the executables that prove "allocates nothing": tests/support/allocation_counter.hpp
#   counts every call of the C allocator that the executable makes, Eigen's included, through the
#   linker's --wrap (the counting functions: tests/support/allocation_counter.cpp and their test,
#   added here). The executable links the shared rlmpc_instances like every other target, so the
#   proofs check the code the examples run. -fno-builtin-*: so that the compiler treats the
#   allocation functions as ordinary calls and reads the count after them (see the header). GCC
#   12 reports a false -Wmismatched-new-delete inside GoogleTest once the global operator
#   new/delete are replaced in the executable, so that one warning is off here only.
function(rlmpc_count_allocations target)
  # The counting functions, in one translation unit with the counter's own test: that test needs
  # the replaced operator new in sight, or g++ removes its new/delete pair as a whole (C++14
  # allows that) and nothing reaches the counter.
  set(counter ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support/allocation_counter.cpp)
  set(counter_test ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support/test_allocation_counter.cpp)
  target_sources(${target} PRIVATE ${counter} ${counter_test})
  # g++ compiles the proofs' files one by one (the rest of the executable's unity file cost more
  # than its files did separately: 195 against 141 s of CPU, g++ 12 -O2); clang keeps the one
  # unity file (133 s against 170 s one by one, the sanitize preset). docs/architecture.md,
  # "Build time".
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    set_source_files_properties(${counter} ${counter_test} PROPERTIES UNITY_GROUP allocation_counter)
    set_target_properties(${target} PROPERTIES UNITY_BUILD_MODE GROUP)
  endif()
  foreach(symbol malloc calloc realloc aligned_alloc posix_memalign)
    target_link_options(${target} PRIVATE "LINKER:--wrap=${symbol}")
    target_compile_options(${target} PRIVATE -fno-builtin-${symbol})
  endforeach()
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-mismatched-new-delete)
  endif()
endfunction()

# One folder of tests per library module; a module's folder joins the suite once it exists.
foreach(module model qp mpc reference nn rl control io eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# The numerical suites (the executables of the labels model, qp, mpc, nn, rl and reference) as
# one target, which tools/test-aarch64.sh builds for 64-bit ARM. One target, because CMake's
# Makefiles build the targets listed on one command line one after another (the top-level
# Makefile is .NOTPARALLEL), and each of these is one translation unit: listed, the nine took
# 239 s wall for 214 s of CPU on 2 cores.
add_custom_target(rlmpc_numerical_tests)
add_dependencies(rlmpc_numerical_tests model_tests qp_tests mpc_tests nn_tests nn_gradient_tests_1
                 nn_gradient_tests_2 nn_gradient_tests_3 rl_tests reference_tests)

# The allocation proofs of every module (docs/architecture.md, "Build time"): one executable
# with the allocation counting of tests/support/allocation_counter.hpp (which must not reach the
# other tests). Since they link the shared QUBE instantiations (rlmpc_instances) its files share
# little else, and g++ compiles them one by one (rlmpc_count_allocations).
# qp_test_support.cpp is compiled here again (see tests/qp/CMakeLists.txt for why it is not a
# library).
rlmpc_add_test(allocation_tests
  SOURCES qp/test_qp_allocation.cpp qp/qp_test_support.cpp mpc/test_mpc_allocation.cpp
          nn/test_allocation.cpp rl/test_ddpg_allocation.cpp control/test_nnmpc_allocation.cpp
          control/test_rlmpc_allocation.cpp io/test_loop_allocation.cpp
  LABELS allocation)
rlmpc_count_allocations(allocation_tests)

add_subdirectory(architecture)
add_subdirectory(freestanding)

# The consumers build with their own flags, never this build's: a sanitizer build skips them
# (RLMPC_DOWNSTREAM_TESTS=OFF in the sanitize preset) rather than repeat the release build's.
option(RLMPC_DOWNSTREAM_TESTS "Test find_package, add_subdirectory and pkg-config consumers" ON)
if(RLMPC_DOWNSTREAM_TESTS)
  add_subdirectory(downstream)
endif()
