# Proves both ways of consuming rlmpc: find_package after `cmake --install`, and
# add_subdirectory of the source tree. Each consumer is a tiny project configured and built by
# CTest itself, with the same compiler as this build.
set(prefix ${CMAKE_BINARY_DIR}/downstream/prefix)
set(generator_args -G ${CMAKE_GENERATOR} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                   -DCMAKE_BUILD_TYPE=Release)

add_test(NAME downstream.install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${prefix})
set_tests_properties(downstream.install PROPERTIES FIXTURES_SETUP rlmpc_installed)

add_test(NAME downstream.find_package
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/find_package
                     ${CMAKE_BINARY_DIR}/downstream/find_package
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DCMAKE_PREFIX_PATH=${prefix}
    --test-command consumer)
set_tests_properties(downstream.find_package PROPERTIES FIXTURES_REQUIRED rlmpc_installed)

add_test(NAME downstream.add_subdirectory
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/add_subdirectory
                     ${CMAKE_BINARY_DIR}/downstream/add_subdirectory
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DRLMPC_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    --test-command consumer)
