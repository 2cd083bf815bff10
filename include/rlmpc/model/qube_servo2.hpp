// The Quanser QUBE-Servo 2 rotary inverted pendulum: Table I parameters, the nonlinear
// dynamics of equations (ModelDynamic1-2) and their analytic linearization A_s, B_s about the
// upright equilibrium. Paper: "Dynamic Model". State x = [theta, alpha, theta_dot, alpha_dot]
// (arm angle, pendulum angle with alpha = 0 upright), input u = motor voltage.
//
// Inertias (Table I omits them): by default the convention of Quanser's own rotary-pendulum
// parameter script, whose damping values and A_s formula the paper's match:
//   J_r = m_r r^2 / 3           (arm, a rod about its end)
//   J_p = m_p (2 l)^2 / 3       (pendulum, a rod about its pivot), l = L_p / 2 = 0.0645 m.
// InertiaConvention::ArmWithPendulumMass adds the pendulum's mass at the arm tip, m_p r^2, to
// J_r, which is physically fuller (the pendulum pivot rides on the arm).
//
// The paper prints the centripetal term of the arm equation as -m_p l r alpha_dot^2; the
// Lagrangian gives -m_p l r alpha_dot^2 sin(alpha), used here (the energy test proves it).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "rlmpc/model/lti_model.hpp"

namespace rlmpc {

enum class InertiaConvention {
  QuanserScript,        // J_r = m_r r^2 / 3 (default; matches the paper's A_s eigenvalues)
  ArmWithPendulumMass,  // J_r = m_r r^2 / 3 + m_p r^2
};

// Physical parameters, SI units. Defaults: the paper's Table I. Every field may be changed, so
// that a "true" plant can differ from the controller's model (the paper's w^p).
template <typename Scalar = double>
struct QubeServo2Parameters {
  Scalar motor_resistance = Scalar(8.4);       // R_m [Ohm]
  Scalar torque_constant = Scalar(0.042);      // k_t [N m / A]
  Scalar back_emf_constant = Scalar(0.042);    // k_m [V s / rad]
  Scalar arm_mass = Scalar(0.095);             // m_r [kg]
  Scalar arm_length = Scalar(0.085);           // r [m]
  Scalar arm_damping = Scalar(0.001);          // b_r [N m s / rad]
  Scalar pendulum_mass = Scalar(0.024);        // m_p [kg]
  Scalar pendulum_length = Scalar(0.129);      // 2 l [m]
  Scalar pendulum_damping = Scalar(0.00005);   // b_p [N m s / rad]
  Scalar gravity = Scalar(9.81);               // g [m / s^2]
  InertiaConvention inertia_convention = InertiaConvention::QuanserScript;

  [[nodiscard]] Scalar half_pendulum_length() const { return pendulum_length / 2; }  // l
  // J_r [kg m^2], per the chosen convention.
  [[nodiscard]] Scalar arm_inertia() const {
    const Scalar rod = arm_mass * arm_length * arm_length / 3;
    return inertia_convention == InertiaConvention::QuanserScript
               ? rod
               : rod + pendulum_mass * arm_length * arm_length;
  }
  // J_p [kg m^2], pendulum about its pivot.
  [[nodiscard]] Scalar pendulum_inertia() const {
    return pendulum_mass * pendulum_length * pendulum_length / 3;
  }
};

template <typename Scalar = double>
class QubeServo2 {
 public:
  static constexpr int kStates = 4;
  static constexpr int kInputs = 1;
  using State = Eigen::Matrix<Scalar, 4, 1>;
  using Input = Eigen::Matrix<Scalar, 1, 1>;
  using Parameters = QubeServo2Parameters<Scalar>;
  using Linear = ContinuousLtiModel<4, 1, Scalar>;

  QubeServo2() = default;
  explicit QubeServo2(const Parameters& parameters) : parameters_(parameters) {}

  [[nodiscard]] const Parameters& parameters() const { return parameters_; }

  // Motor torque tau = k_m / R_m (u - k_m theta_dot) [N m]. As in the paper, k_m serves both as
  // torque and back-emf constant (k_t = k_m in Table I).
  [[nodiscard]] Scalar motor_torque(Scalar voltage, Scalar arm_velocity) const {
    const Parameters& p = parameters_;
    return p.back_emf_constant / p.motor_resistance *
           (voltage - p.back_emf_constant * arm_velocity);
  }

  // Nonlinear dynamics x' = f(x, u): the two coupled equations solved for the accelerations
  //   [ M          -m_p l r cos a ] [theta_dd]   [ -J_p sin(2a) td ad - m_p l r ad^2 sin a - b_r td + tau ]
  //   [ -m_p l r cos a    J_p     ] [alpha_dd] = [ 0.5 J_p td^2 sin(2a) + m_p g l sin a - b_p ad          ]
  // with M = J_r + J_p sin^2 a. The mass matrix is positive definite for every alpha.
  [[nodiscard]] State derivative(const State& x, const Input& u) const {
    const Parameters& p = parameters_;
    const Scalar l = p.half_pendulum_length();
    const Scalar jr = p.arm_inertia();
    const Scalar jp = p.pendulum_inertia();
    const Scalar coupling = p.pendulum_mass * l * p.arm_length;  // m_p l r
    const Scalar theta_dot = x(2);
    const Scalar alpha_dot = x(3);
    const Scalar sin_a = std::sin(x(1));
    const Scalar cos_a = std::cos(x(1));
    const Scalar sin_2a = 2 * sin_a * cos_a;

    const Scalar m11 = jr + jp * sin_a * sin_a;
    const Scalar m12 = -coupling * cos_a;
    const Scalar m22 = jp;
    const Scalar rhs1 = -jp * sin_2a * theta_dot * alpha_dot -
                        coupling * alpha_dot * alpha_dot * sin_a -
                        p.arm_damping * theta_dot + motor_torque(u(0), theta_dot);
    const Scalar rhs2 = Scalar(0.5) * jp * theta_dot * theta_dot * sin_2a +
                        p.pendulum_mass * p.gravity * l * sin_a - p.pendulum_damping * alpha_dot;
    const Scalar det = m11 * m22 - m12 * m12;
    State dx;
    dx << theta_dot, alpha_dot, (m22 * rhs1 - m12 * rhs2) / det, (m11 * rhs2 - m12 * rhs1) / det;
    return dx;
  }

  // Mechanical energy of the model's Lagrangian (kinetic + potential, zero potential at the
  // pivot height): 1/2 M td^2 - m_p l r cos(a) td ad + 1/2 J_p ad^2 + m_p g l cos(a). Conserved
  // by `derivative` when b_r = b_p = 0 and tau = 0 (u = 0 and k_m = 0).
  [[nodiscard]] Scalar energy(const State& x) const {
    const Parameters& p = parameters_;
    const Scalar l = p.half_pendulum_length();
    const Scalar jp = p.pendulum_inertia();
    const Scalar sin_a = std::sin(x(1));
    const Scalar cos_a = std::cos(x(1));
    const Scalar m11 = p.arm_inertia() + jp * sin_a * sin_a;
    return Scalar(0.5) * m11 * x(2) * x(2) -
           p.pendulum_mass * l * p.arm_length * cos_a * x(2) * x(3) +
           Scalar(0.5) * jp * x(3) * x(3) + p.pendulum_mass * p.gravity * l * cos_a;
  }

  // The paper's analytic linearization about x = 0 (upright), exactly as printed, with
  // J_t = J_p J_r - m_p^2 l^2 r^2.
  [[nodiscard]] Linear linearized() const {
    const Parameters& p = parameters_;
    const Scalar l = p.half_pendulum_length();
    const Scalar r = p.arm_length;
    const Scalar mp = p.pendulum_mass;
    const Scalar jr = p.arm_inertia();
    const Scalar jp = p.pendulum_inertia();
    const Scalar km = p.back_emf_constant;
    const Scalar rm = p.motor_resistance;
    const Scalar jt = jp * jr - mp * mp * l * l * r * r;
    Linear model;
    model.A << 0, 0, 1, 0,
               0, 0, 0, 1,
               0, mp * mp * l * l * r * p.gravity / jt,
                  -jp * p.arm_damping / jt - km * km * jp / (jt * rm),
                  -mp * l * r * p.pendulum_damping / jt,
               0, jr * mp * p.gravity * l / jt,
                  -mp * l * r * p.arm_damping / jt - km * km * mp * l * r / (jt * rm),
                  -jr * p.pendulum_damping / jt;
    model.B << 0, 0, km * jp / (rm * jt), km * mp * l * r / (rm * jt);
    return model;
  }

 private:
  Parameters parameters_{};
};

}  // namespace rlmpc
