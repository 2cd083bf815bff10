// A downstream program: uses the umbrella header and checks one number it can compute itself,
// so a broken install (missing header, wrong include path) fails to build or to run.
#include <rlmpc/rlmpc.hpp>

#include <cmath>
#include <cstdio>

int main() {
  const rlmpc::QubeServo2<double> plant{};
  const auto linear = plant.linearized();
  const auto discrete = rlmpc::discretize_zoh(linear, 0.01);
  // A(0,2) of the ZOH discretization of a system whose first row is [0 0 1 0] is about Ts.
  const double a02 = discrete.A(0, 2);
  std::printf("A(0,2) = %.6f\n", a02);
  return (std::abs(a02 - 0.01) < 1e-3) ? 0 : 1;
}
