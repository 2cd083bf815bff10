cmake_minimum_required(VERSION 3.20)
project(rlmpc_add_subdirectory_consumer LANGUAGES CXX)
# As a sub-project rlmpc builds no tests, examples or benchmarks by default.
add_subdirectory(${RLMPC_SOURCE_DIR} rlmpc)
if(TARGET model_tests OR TARGET qube_model)
  message(FATAL_ERROR "rlmpc added its tests or examples to a consumer project")
endif()
add_executable(consumer ${CMAKE_CURRENT_SOURCE_DIR}/../consumer_smoke.cpp)
target_link_libraries(consumer PRIVATE rlmpc::rlmpc)
