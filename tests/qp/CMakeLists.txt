# The random-QP generator and the KKT checker, compiled once for the qp tests that link it.
add_library(qp_test_support STATIC qp_test_support.cpp)
rlmpc_project_target(qp_test_support)
target_link_libraries(qp_test_support PUBLIC Eigen3::Eigen)

rlmpc_add_test(qp_tests
  SOURCES test_active_set_solver.cpp test_warm_start_degenerate.cpp test_random_qps.cpp
          test_maros_meszaros.cpp test_bounds_only.cpp test_qp_hostile.cpp
          test_cold_solves.cpp
  LABELS qp)
target_link_libraries(qp_tests PRIVATE qp_test_support)
