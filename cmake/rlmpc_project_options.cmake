# Options for the project's OWN targets (tests, examples, benchmarks). Never applied to the
# rlmpc INTERFACE target, so users of the library get none of these flags.
include_guard(GLOBAL)

# rlmpc_project_target(<target> [OPTIMIZED])
#   Warnings as errors; OPTIMIZED adds -O3 (and -march=native when RLMPC_NATIVE) for examples and
#   benchmarks whose figures are reported in docs/.
function(rlmpc_project_target target)
  cmake_parse_arguments(ARG "OPTIMIZED" "" "" ${ARGN})
  target_link_libraries(${target} PRIVATE rlmpc::rlmpc)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  if(RLMPC_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
    # GCC 12 reports false (maybe-)uninitialized warnings inside its own avx512fintrin.h
    # (_mm512_undefined_pd, GCC bug 105593, fixed in GCC 13) whenever Eigen uses AVX-512.
    # The sanitizer preset builds without -march=native and so keeps both warnings as errors.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
      target_compile_options(${target} PRIVATE -Wno-uninitialized -Wno-maybe-uninitialized)
    endif()
  endif()
  if(ARG_OPTIMIZED)
    target_compile_options(${target} PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)
  endif()
endfunction()
