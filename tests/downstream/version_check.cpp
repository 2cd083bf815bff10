// Compiled into the find_package consumer: the installed header's version macros must equal
// the version of the CMake package that was found (both come from include/rlmpc/version.hpp).
#include <rlmpc/version.hpp>

static_assert(RLMPC_VERSION_MAJOR == RLMPC_EXPECTED_VERSION_MAJOR &&
                  RLMPC_VERSION_MINOR == RLMPC_EXPECTED_VERSION_MINOR &&
                  RLMPC_VERSION_PATCH == RLMPC_EXPECTED_VERSION_PATCH,
              "rlmpc/version.hpp and the CMake package disagree on the version");
static_assert(RLMPC_VERSION == RLMPC_VERSION_MAJOR * 10000 + RLMPC_VERSION_MINOR * 100 + RLMPC_VERSION_PATCH);
