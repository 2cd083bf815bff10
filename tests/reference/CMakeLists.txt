rlmpc_add_test(reference_tests
  SOURCES test_downsampler.cpp test_window_extrapolator.cpp test_reference_signal.cpp
          test_reference_hostile.cpp
  LABELS reference)
