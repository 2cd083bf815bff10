# The library's layering (docs/architecture.md, "Layers"): no header includes a higher layer.
add_test(NAME architecture.layers
  COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake)
# The check itself fails on a tree with one upward include (mpc/ -> control/).
add_test(NAME architecture.layers_detects_an_upward_include
  COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/violation
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake)
set_tests_properties(architecture.layers_detects_an_upward_include PROPERTIES
  PASS_REGULAR_EXPRESSION "mpc/upward.hpp \\(layer 3, mpc\\) includes control/ \\(layer 5\\)")
set_tests_properties(architecture.layers architecture.layers_detects_an_upward_include
  PROPERTIES LABELS architecture)
