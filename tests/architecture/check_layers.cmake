# ctest -P script: every #include "rlmpc/<module>/..." in a header under INCLUDE_DIR/rlmpc must
# point to the header's own module or to a lower layer (docs/architecture.md, "Layers"). A
# header outside any listed module, or a module missing from the table, fails too, so a new
# folder has to be placed in the table before it can be used.
#   cmake -DINCLUDE_DIR=<dir> -P check_layers.cmake
# Layer table, lowest first; modules in one layer may include each other.
set(level 0)
foreach(group
    "detail"               # 0: message formatting
    "core,model,reference" # 1: the shared contracts (Policy), the plant model, reference windows
    "qp,nn"                # 2: the QP solver, the fixed-size networks
    "mpc,rl,eval"          # 3: linear MPC / DRMPC, DDPG, closed-loop evaluation and J_ac
    "io"                   # 4: the hardware I/O concept, simulated plant, fixed-rate loop
    "control")             # 5: NNMPC, the RLMPC architectures, supervisor, trainer
  string(REPLACE "," ";" modules "${group}")
  foreach(module IN LISTS modules)
    set(layer_of_${module} ${level})
  endforeach()
  math(EXPR level "${level} + 1")
endforeach()

get_filename_component(INCLUDE_DIR "${INCLUDE_DIR}" ABSOLUTE)
file(GLOB headers RELATIVE ${INCLUDE_DIR}/rlmpc ${INCLUDE_DIR}/rlmpc/*/*.hpp)
set(violations "")
foreach(header IN LISTS headers)
  string(REGEX MATCH "^[^/]+" module "${header}")
  if(NOT DEFINED layer_of_${module})
    string(APPEND violations "\n  ${header}: module '${module}' has no layer in check_layers.cmake")
    continue()
  endif()
  file(STRINGS ${INCLUDE_DIR}/rlmpc/${header} includes REGEX "^#include [\"<]rlmpc/[a-z_]+/")
  foreach(line IN LISTS includes)
    string(REGEX REPLACE "^#include [\"<]rlmpc/([a-z_]+)/.*" "\\1" target "${line}")
    if(NOT DEFINED layer_of_${target})
      string(APPEND violations "\n  ${header}: includes unknown module '${target}'")
    elseif(layer_of_${target} GREATER layer_of_${module})
      string(APPEND violations
             "\n  ${header} (layer ${layer_of_${module}}, ${module}) includes ${target}/ (layer ${layer_of_${target}})")
    endif()
  endforeach()
endforeach()
list(LENGTH headers count)
if(violations)
  message(FATAL_ERROR "include from a lower layer to a higher one:${violations}")
endif()
message(STATUS "${count} headers, every include points to its own or a lower layer")
