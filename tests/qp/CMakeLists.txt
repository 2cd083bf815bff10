# The random-QP generator and the KKT checker (qp_test_support.cpp) are compiled as a second
# object of qp_tests, outside its unity file (dynamic-size Eigen, no clash with the tests' names).
# Not a library of their own: GNU make starts a target only once the libraries it links are
# built, and scheduled that way qp_tests (the third-largest compile) started last and ran alone
# at the end of both builds (docs/architecture.md, "Build time").
rlmpc_add_test(qp_tests
  SOURCES test_active_set_solver.cpp test_warm_start_degenerate.cpp test_random_qps.cpp
          test_maros_meszaros.cpp test_bounds_only.cpp test_qp_hostile.cpp
          test_cold_solves.cpp qp_test_support.cpp
  LABELS qp)
set_source_files_properties(qp_test_support.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# g++ only: test_bounds_only.cpp (the only qp file with an MPC, Mpc<4, 1, 50, double, 0>) is
# compiled on its own, the other test files as one unity file: 66.7 against 74.2 s of compile
# CPU for the one unity file, side by side (docs/architecture.md, "Build time", session 16).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(test_active_set_solver.cpp test_warm_start_degenerate.cpp test_random_qps.cpp
                              test_maros_meszaros.cpp test_qp_hostile.cpp test_cold_solves.cpp
                              PROPERTIES UNITY_GROUP qp)
  set_target_properties(qp_tests PROPERTIES UNITY_BUILD_MODE GROUP)
endif()
