cmake_minimum_required(VERSION 3.20)
project(rlmpc_find_package_consumer LANGUAGES CXX)
find_package(rlmpc ${RLMPC_EXPECTED_VERSION} EXACT CONFIG REQUIRED)
add_executable(consumer ${RLMPC_README_SAMPLE})
target_link_libraries(consumer PRIVATE rlmpc::rlmpc)
# The header's version macros and the CMake package's version are the same version.
target_compile_definitions(consumer PRIVATE RLMPC_EXPECTED_VERSION_MAJOR=${rlmpc_VERSION_MAJOR}
                                            RLMPC_EXPECTED_VERSION_MINOR=${rlmpc_VERSION_MINOR}
                                            RLMPC_EXPECTED_VERSION_PATCH=${rlmpc_VERSION_PATCH})
target_sources(consumer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../version_check.cpp)
