// The common QUBE instantiations of the project's own tests, examples and benchmarks, compiled
// once per flag set (cmake/rlmpc_project_options.cmake) instead of in every executable that
// uses them: the RLMPC_EXTERN_TEMPLATES opt-in of include/rlmpc/instantiate_templates.hpp,
// applied to this project itself.
#include "rlmpc/instantiate_templates.hpp"
