// Named plant profiles for SimulatedQube: "nominal" (the controller's own model, exact
// measurements) and "lab", the documented mismatch between the paper's model and a real
// QUBE-Servo 2 used as the "real world" of the RLMPC experiments (paper: "Results", RLMPC;
// the J_ac figures it produces are in docs/io.md). Plus random parameter variation.
#pragma once

#include <cstdint>
#include <random>

#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/model/qube_servo2.hpp"

namespace rlmpc {

// The ideal plant: Table I parameters, no extra friction, exact angles, no delay.
template <typename Scalar = double>
[[nodiscard]] SimulatedQubeSettings<Scalar> nominal_profile() {
  return SimulatedQubeSettings<Scalar>{};
}

// The "lab" profile (docs/io.md, "The lab profile"): a plausible rig that differs from Table I
//   pendulum mass  +5 %   (the encoder shaft and set screw are not in m_p)
//   arm mass       +4 %   (the pendulum's magnetic mount on the arm)
//   motor R_m      +8 %   (winding warmed up after a few minutes of running)
//   k_m            -3 %   (manufacturing spread of the motor)
//   arm friction   b_r x 1.5 (viscous) and 0.6 mN m Coulomb (a 0.12 V dead zone)
//   pendulum b_p   x 2
//   encoders       2048 counts per turn, and one sample (10 ms) of actuation delay.
// No measurement noise: the QUBE's optical encoders are exact up to their count. Tuned with
// the paper's nominal MPC (Q = diag(5, 5, 0, 0), R = 0.5, N = 50): J_ac on sin(t), 7-14 s,
// rises about 7.6-fold while |alpha| < 0.1 and |theta| < 1.47 on 0.5..1.4 sin(t) (the
// soft constraints are 0.4 and 1.5). Coulomb friction dominates the loss: with the MPC's
// integrator-free tracking it leaves a stick-slip error around each reversal of the arm.
template <typename Scalar = double>
[[nodiscard]] SimulatedQubeSettings<Scalar> lab_profile(std::uint64_t seed = 0x5eedULL) {
  SimulatedQubeSettings<Scalar> s;
  auto& p = s.parameters;
  p.pendulum_mass *= Scalar(1.05);
  p.arm_mass *= Scalar(1.04);
  p.motor_resistance *= Scalar(1.08);
  p.back_emf_constant *= Scalar(0.97);
  p.torque_constant *= Scalar(0.97);
  p.pendulum_damping *= Scalar(2);
  s.arm_viscous_friction = p.arm_damping / 2;  // b_r x 1.5
  s.arm_coulomb_friction = Scalar(0.0006);
  s.encoder_resolution = kQubeEncoderResolution<Scalar>;
  s.actuation_delay = 1;
  s.seed = seed;
  return s;
}

// The "heavy" profile: a second real world that nobody tuned on (issue 18), harsher than "lab"
// in the three ways a rig drifts: the lab profile with
//   pendulum mass  +15 %  (instead of +5 %: a heavier pendulum or an added tip mass)
//   arm friction   b_r x 2 (viscous, instead of x 1.5) and 0.9 mN m Coulomb (1.5 x the lab's)
//   actuation      two samples (20 ms) of delay instead of one.
// The recovery shield of the RLMPC trainer predicts one sample of delay (it supports 0 or 1):
// on this plant it is one sample short, as a designer who measured the lab rig would be.
template <typename Scalar = double>
[[nodiscard]] SimulatedQubeSettings<Scalar> heavy_lab_profile(std::uint64_t seed = 0x5eedULL) {
  SimulatedQubeSettings<Scalar> s = lab_profile<Scalar>(seed);
  const QubeServo2Parameters<Scalar> nominal{};
  s.parameters.pendulum_mass = nominal.pendulum_mass * Scalar(1.15);
  s.arm_viscous_friction = nominal.arm_damping;  // b_r x 2
  s.arm_coulomb_friction = Scalar(0.0009);
  s.actuation_delay = 2;
  return s;
}

// Multiplies every physical parameter of `nominal` by an independent factor drawn uniformly
// from [1 - spread, 1 + spread] (seeded): a family of plausible plants around one model.
template <typename Scalar>
[[nodiscard]] QubeServo2Parameters<Scalar> vary_parameters(const QubeServo2Parameters<Scalar>& nominal,
                                                           Scalar spread, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> factor(1.0 - static_cast<double>(spread),
                                                1.0 + static_cast<double>(spread));
  auto draw = [&] { return static_cast<Scalar>(factor(rng)); };
  QubeServo2Parameters<Scalar> p = nominal;
  p.motor_resistance *= draw();
  p.torque_constant *= draw();
  p.back_emf_constant *= draw();
  p.arm_mass *= draw();
  p.arm_length *= draw();
  p.arm_damping *= draw();
  p.pendulum_mass *= draw();
  p.pendulum_length *= draw();
  p.pendulum_damping *= draw();
  return p;
}

}  // namespace rlmpc
