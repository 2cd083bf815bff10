// A downstream program, and the README's code sample: the paper's MPC for the QUBE-Servo 2,
// one control step per 10 ms tracking sin(t). Built against an installed rlmpc
// (find_package) and against the source tree (add_subdirectory) by the test suite, so a
// broken install or a README sample that no longer compiles fails a test.
#include <cmath>
#include <cstdio>

#include <rlmpc/rlmpc.hpp>

int main() {
  using Mpc = rlmpc::Mpc<4, 1, 50, double>;  // 4 states, 1 input, horizon N = 50
  const double ts = 0.01;
  const rlmpc::QubeServo2<double> plant;  // Table I parameters
  Mpc mpc(rlmpc::discretize_zoh(plant.linearized(), ts), rlmpc::qube_paper_mpc_settings<double>());

  const rlmpc::SineReference<double> reference{.amplitude = 1.0, .angular_frequency = 1.0};
  Mpc::State x = Mpc::State::Zero();
  Mpc::ReferenceWindow window;
  for (int k = 0; k < 300; ++k) {
    rlmpc::fill_horizon_window(reference, k * ts, ts, window);  // r(t_k + i Ts), i = 0..N
    const auto step = mpc.step(x, window);                     // allocation-free
    if (step.status != rlmpc::MpcStatus::Optimal) {
      std::printf("step %d: %s -> command 0 V and stop\n", k, rlmpc::to_string(step.status));
      return 1;
    }
    x = rlmpc::rk4_integrate(plant, x, step.u, ts, 10);  // the nonlinear plant
  }
  std::printf("theta(3 s) = %.3f rad, reference %.3f rad\n", x(0), reference.value(3.0));
  // The MPC tracks sin(t) closely from x = 0 (a consumer built wrongly would not).
  return std::abs(x(0) - reference.value(3.0)) < 0.1 ? 0 : 1;
}
