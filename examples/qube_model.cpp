// qube_model: prints the QUBE-Servo 2 model the controllers use: the continuous linearization
// A_s, B_s about the upright equilibrium, its exact ZOH discretization A, B at Ts = 0.01 s
// (17 significant digits, enough to reproduce every bit of a double), and the eigenvalues.
//
//   ./qube_model            Quanser-script inertias (the paper's convention)
//   ./qube_model --fuller   J_r also counts the pendulum mass at the arm tip
#include <cstdio>

#include <Eigen/Eigenvalues>

#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>

#include "cli.hpp"

namespace {

template <typename Matrix>
void print_matrix(const char* name, const Matrix& m) {
  std::printf("%s =\n", name);
  for (int i = 0; i < m.rows(); ++i) {
    std::printf("  [");
    for (int j = 0; j < m.cols(); ++j) std::printf(" %24.17g", m(i, j));
    std::printf(" ]\n");
  }
}

template <typename Matrix>
void print_eigenvalues(const char* name, const Matrix& m) {
  const Eigen::EigenSolver<Matrix> solver(m);
  std::printf("eig(%s) =", name);
  for (int i = 0; i < m.rows(); ++i) {
    const auto v = solver.eigenvalues()(i);
    if (v.imag() == 0) {
      std::printf("  %.6f", v.real());
    } else {
      std::printf("  %.6f%+.6fi", v.real(), v.imag());
    }
  }
  std::printf("\n");
}

int print_model(bool fuller) {
  rlmpc::QubeServo2Parameters<double> parameters;  // Table I of the paper
  if (fuller) parameters.inertia_convention = rlmpc::InertiaConvention::ArmWithPendulumMass;
  const rlmpc::QubeServo2<double> plant(parameters);
  const double sample_time = 0.01;

  std::printf("QUBE-Servo 2 rotary pendulum, x = [theta, alpha, theta_dot, alpha_dot], u = volts\n");
  std::printf("J_r = %.10g kg m^2 (%s), J_p = %.10g kg m^2\n\n", parameters.arm_inertia(),
              parameters.inertia_convention == rlmpc::InertiaConvention::QuanserScript
                  ? "m_r r^2 / 3, Quanser script"
                  : "m_r r^2 / 3 + m_p r^2",
              parameters.pendulum_inertia());

  const auto continuous = plant.linearized();
  print_matrix("A_s", continuous.A);
  print_matrix("B_s", continuous.B);
  print_eigenvalues("A_s", continuous.A);

  const auto discrete = rlmpc::discretize_zoh(continuous, sample_time);
  std::printf("\nExact zero-order hold, Ts = %.2f s:\n", sample_time);
  print_matrix("A", discrete.A);
  print_matrix("B", discrete.B);
  print_eigenvalues("A", discrete.A);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  rlmpc_examples::CommandLine cli(
      "Prints the QUBE-Servo 2 linearisation A_s, B_s, its exact ZOH discretisation A, B at "
      "Ts = 0.01 s and the eigenvalues.",
      "qube_model");
  bool fuller = false;
  cli.add_flag("--fuller", fuller, "J_r also counts the pendulum mass at the arm tip (default: Quanser script)");
  return cli.run(argc, argv, [&] { return print_model(fuller); });
}
