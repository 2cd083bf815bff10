# Proves every way of consuming rlmpc: find_package after `cmake --install` (with README.md's
# code sample as the consumer program), add_subdirectory of the source tree and pkg-config (with
# consumer_smoke.cpp: every public header, through the path's flags only).
# Each consumer is a tiny project (or one compiler call) run by CTest itself with the same
# compiler as this build, so a broken install or a README sample that no longer compiles, or
# no longer tracks its reference, fails a test.

# The sample: the first ```cpp block after the readme-sample marker in README.md. Re-extracted
# whenever README.md changes (configure dependency).
set(readme ${PROJECT_SOURCE_DIR}/README.md)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${readme})
file(READ ${readme} readme_text)
string(FIND "${readme_text}" "<!-- readme-sample:" marker)
if(marker LESS 0)
  message(FATAL_ERROR "README.md has no '<!-- readme-sample:' marker before its code sample")
endif()
string(SUBSTRING "${readme_text}" ${marker} -1 readme_text)
string(FIND "${readme_text}" "```cpp\n" open)
string(FIND "${readme_text}" "\n```\n" close)
if(open LESS 0 OR close LESS open)
  message(FATAL_ERROR "README.md: no ```cpp ... ``` block after the readme-sample marker")
endif()
math(EXPR first "${open} + 7")
math(EXPR length "${close} + 1 - ${first}")
string(SUBSTRING "${readme_text}" ${first} ${length} sample)
set(RLMPC_README_SAMPLE ${CMAKE_BINARY_DIR}/downstream/readme_sample.cpp)
file(CONFIGURE OUTPUT ${RLMPC_README_SAMPLE} CONTENT "${sample}" @ONLY)

set(prefix ${CMAKE_BINARY_DIR}/downstream/prefix)

add_test(NAME downstream.install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${prefix})
# COST: ctest starts the costliest tests first, and a fresh build has no measured times yet
# (Testing/Temporary/CTestCostData.txt): find_package's consumer compiles an Mpc for about 20 s,
# which otherwise started near the end of the suite and ran alone on one core. The install it
# needs comes first.
set_tests_properties(downstream.install PROPERTIES FIXTURES_SETUP rlmpc_installed COST 1000)

add_test(NAME downstream.find_package
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/find_package
                     ${CMAKE_BINARY_DIR}/downstream/find_package
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DCMAKE_PREFIX_PATH=${prefix}
                    -DRLMPC_README_SAMPLE=${RLMPC_README_SAMPLE}
                    -DRLMPC_EXPECTED_VERSION=${PROJECT_VERSION}
    --test-command consumer)
set_tests_properties(downstream.find_package PROPERTIES FIXTURES_REQUIRED rlmpc_installed COST 900)

add_test(NAME downstream.add_subdirectory
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/add_subdirectory
                     ${CMAKE_BINARY_DIR}/downstream/add_subdirectory
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DRLMPC_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                    -DRLMPC_README_SAMPLE=${RLMPC_README_SAMPLE}
    --test-command consumer)

# pkg-config: the installed rlmpc.pc gives the include flags (Eigen's through Requires).
find_program(RLMPC_PKG_CONFIG pkg-config)
if(RLMPC_PKG_CONFIG)
  add_test(NAME downstream.pkg_config
    COMMAND ${CMAKE_COMMAND} -DPKG_CONFIG=${RLMPC_PKG_CONFIG} -DPREFIX=${prefix}
            -DCXX=${CMAKE_CXX_COMPILER} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer_smoke.cpp
            -DBINARY=${CMAKE_BINARY_DIR}/downstream/pkg_config_consumer
            -DEXPECTED_VERSION=${PROJECT_VERSION}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/pkg_config_consumer.cmake)
  set_tests_properties(downstream.pkg_config PROPERTIES FIXTURES_REQUIRED rlmpc_installed)
else()
  message(STATUS "rlmpc: pkg-config not found, so downstream.pkg_config is not built "
                 "(tools/install-deps.sh installs it)")
endif()
