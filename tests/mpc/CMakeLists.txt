# One executable, one translation unit (unity build, tests/CMakeLists.txt): the files share the
# paper's Mpc<4, 1, 50> and Drmpc instantiations.
rlmpc_add_test(mpc_tests
  SOURCES test_condensed_qp.cpp test_linear_mpc.cpp test_mpc_float.cpp test_drmpc.cpp test_drmpc_float.cpp
          test_mpc_hostile.cpp test_rate_terms.cpp test_offset_free.cpp
  LABELS mpc)
