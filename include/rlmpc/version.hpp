// The library's version. CMakeLists.txt reads its project version from these three lines, so
// the header, the CMake package (rlmpcConfigVersion.cmake) and the pkg-config file agree by
// construction. Semantic versioning: a MINOR release may add API, a PATCH release fixes only.
#pragma once

#define RLMPC_VERSION_MAJOR 0
#define RLMPC_VERSION_MINOR 2
#define RLMPC_VERSION_PATCH 0

// One integer for preprocessor comparisons: 10000 * major + 100 * minor + patch.
#define RLMPC_VERSION (RLMPC_VERSION_MAJOR * 10000 + RLMPC_VERSION_MINOR * 100 + RLMPC_VERSION_PATCH)
