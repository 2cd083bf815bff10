# One executable, one translation unit with clang (unity build, tests/CMakeLists.txt): the files
# share the paper's Mpc<4, 1, 50> and Drmpc instantiations; with g++ two (below).
rlmpc_add_test(mpc_tests
  SOURCES test_condensed_qp.cpp test_linear_mpc.cpp test_mpc_float.cpp test_drmpc.cpp test_drmpc_float.cpp
          test_mpc_hostile.cpp test_rate_terms.cpp test_offset_free.cpp
  LABELS mpc)
# g++ only: test_offset_free.cpp (the offset-free controllers, which no other file uses) is
# compiled on its own, the rest as one unity file: 150 against 181 s of compile CPU for the one
# unity file, side by side (docs/architecture.md, "Build time", session 16).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(test_condensed_qp.cpp test_linear_mpc.cpp test_mpc_float.cpp test_drmpc.cpp
                              test_drmpc_float.cpp test_mpc_hostile.cpp test_rate_terms.cpp
                              PROPERTIES UNITY_GROUP mpc)
  set_target_properties(mpc_tests PROPERTIES UNITY_BUILD_MODE GROUP)
endif()
