// The add_subdirectory and pkg-config consumers: every public header through the one umbrella
// include, with nothing but that path's include flags, definitions and language level. The README
// sample itself is compiled and run once, by the find_package consumer: compiling it three times
// cost two minutes of every CI run without proving anything more about the paths.
#include <cstdio>

#include <rlmpc/rlmpc.hpp>

int main() {
  const rlmpc::SineReference<double> reference{1.0, 1.0, 0.0, 0.0};
  std::printf("rlmpc %d.%d.%d, reference(0) = %g\n", RLMPC_VERSION_MAJOR, RLMPC_VERSION_MINOR,
              RLMPC_VERSION_PATCH, reference.value(0.0));
  return reference.value(0.0) == 0.0 ? 0 : 1;
}
