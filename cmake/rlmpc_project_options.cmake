# Options for the project's OWN targets (tests, examples, benchmarks). Never applied to the
# rlmpc INTERFACE target, so users of the library get none of these flags.
include_guard(GLOBAL)

# rlmpc_project_target(<target> [OPTIMIZED])
#   Warnings as errors; OPTIMIZED adds -O3 (and -march=native when RLMPC_NATIVE) for examples and
#   benchmarks whose figures are reported in docs/. Other targets (the tests) build at -O2 in
#   Release: they check results, not speed, and -O2 compiles about 20 % faster than -O3 here
#   (docs/architecture.md "Build time").
#   Every target calls the common QUBE instantiations (include/rlmpc/instantiate_templates.hpp)
#   from one static library (rlmpc_instances) instead of compiling them itself, unless its
#   RLMPC_OWN_INSTANTIATIONS property is set (tests/freestanding: compiled without exceptions, it
#   must not mix with a library compiled with them).
function(rlmpc_project_target target)
  cmake_parse_arguments(ARG "OPTIMIZED;INSTANCES" "" "" ${ARGN})
  target_link_libraries(${target} PRIVATE rlmpc::rlmpc)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  set(gcc12 OFF)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    set(gcc12 ON)
  endif()
  if(RLMPC_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
    # GCC 12 reports false (maybe-)uninitialized warnings inside its own avx512fintrin.h
    # (_mm512_undefined_pd, GCC bug 105593, fixed in GCC 13) whenever Eigen uses AVX-512.
    # The sanitizer preset builds without -march=native and so keeps both warnings as errors.
    if(gcc12)
      target_compile_options(${target} PRIVATE -Wno-uninitialized -Wno-maybe-uninitialized)
    endif()
  endif()
  # GCC 12 for aarch64 (cmake/toolchains/aarch64-linux-gnu.cmake) reports a false
  # -Wuse-after-free inside Eigen 3.4's DenseStorage::resize (the free of the old buffer, inlined
  # into a VectorXd assignment in nn/supervised_training.hpp) and, with Eigen's NEON packets, the
  # same false maybe-uninitialized warnings on fixed-size temporaries as with AVX-512 above; the
  # x86 builds without -march=native keep all three as errors.
  if(gcc12 AND CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
    target_compile_options(${target} PRIVATE -Wno-use-after-free -Wno-uninitialized -Wno-maybe-uninitialized)
  endif()
  if(ARG_OPTIMIZED)
    target_compile_options(${target} PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)
    # GCC 12 at -O3 without -march=native (RLMPC_NATIVE=OFF, e.g. -march=x86-64-v2 for a portable
    # build) reports the same false maybe-uninitialized warnings on fixed-size Eigen temporaries
    # and a false "iteration 4611686018427387903 invokes undefined behavior" in Eigen's
    # matrix-vector product with a Dynamic column count (found by the portable build of
    # docs/reproducibility.md); the sanitizer and -O2 builds keep both warnings as errors.
    if(gcc12 AND NOT RLMPC_NATIVE)
      target_compile_options(${target} PRIVATE
        "$<$<NOT:$<CONFIG:Debug>>:-Wno-uninitialized;-Wno-maybe-uninitialized;-Wno-aggressive-loop-optimizations>")
    endif()
  else()
    target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O2>)
  endif()
  if(ARG_INSTANCES)
    return()
  endif()
  # One library for every target: compiled like the examples (-O3 in Release), so the tests
  # check the very code the examples and benchmarks run, and the build compiles it once
  # (it took 47 s of CPU per flag set; docs/architecture.md "Build time").
  set(instances rlmpc_instances)
  if(NOT TARGET ${instances})
    add_library(${instances} STATIC ${PROJECT_SOURCE_DIR}/cmake/rlmpc_instances.cpp)
    rlmpc_project_target(${instances} OPTIMIZED INSTANCES)
  endif()
  set(shared "$<NOT:$<BOOL:$<TARGET_PROPERTY:${target},RLMPC_OWN_INSTANTIATIONS>>>")
  target_compile_definitions(${target} PRIVATE $<${shared}:RLMPC_EXTERN_TEMPLATES>)
  target_link_libraries(${target} PRIVATE $<${shared}:${instances}>)
endfunction()
