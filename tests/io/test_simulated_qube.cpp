// The simulated QUBE against independent references: the bare model integrated directly, a
// time-shifted input sequence (delay), the encoder grid (quantization), the closed-form steady
// arm velocity under friction, energy conservation with the amplifier off, seeded noise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "test_policies.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/model/rk4.hpp"

namespace rlmpc {
namespace {

using Plant = SimulatedQube<double>;
using State = Plant::State;
using test::kTs;

double input_sequence(int k) { return 3.0 * std::sin(0.37 * k) + 1.5 * std::cos(0.11 * k); }

TEST(SimulatedQube, IdealPlantIsTheModelIntegratedWithRk4) {
  Plant plant;
  const State x0(0.1, 0.05, -0.2, 0.3);
  plant.reset(x0);
  const QubeServo2<double> model;
  State x = x0;
  for (int k = 0; k < 200; ++k) {
    const double u = input_sequence(k);
    EXPECT_EQ(plant.step(u), IoStatus::Ok);
    x = rk4_integrate(model, x, QubeServo2<double>::Input(u), kTs, 10);
    ASSERT_LT((plant.true_state() - x).cwiseAbs().maxCoeff(), 1e-12) << "step " << k;
  }
  const auto m = plant.read();
  EXPECT_NEAR(m.theta, x(0), 1e-12);
  EXPECT_NEAR(m.alpha, x(1), 1e-12);
  EXPECT_NEAR(m.timestamp, 200 * kTs, 1e-12);
}

TEST(SimulatedQube, OneLongIntervalEqualsManySamples) {
  Plant a, b;
  const State x0(0.0, 0.1, 0.0, 0.0);
  a.reset(x0);
  b.reset(x0);
  for (int k = 0; k < 10; ++k) a.step(2.0);
  b.write_voltage(2.0);
  b.sleep_until(10 * kTs);
  EXPECT_LT((a.true_state() - b.true_state()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SimulatedQube, QuantizationPutsReadingsOnTheEncoderGrid) {
  SimulatedQubeSettings<double> s;
  s.encoder_resolution = kQubeEncoderResolution<double>;
  const double q = s.encoder_resolution;
  EXPECT_DOUBLE_EQ(q, 2 * std::numbers::pi / 2048);
  Plant plant(s);
  plant.reset(State(0.0, std::numbers::pi - 0.3, 0.0, 0.0));  // swinging below the pivot
  int distinct_errors = 0;
  for (int k = 0; k < 300; ++k) {
    plant.step(input_sequence(k));
    const auto m = plant.read();
    const State& x = plant.true_state();
    for (double reading : {m.theta, m.alpha}) {
      const double counts = reading / q;
      ASSERT_NEAR(counts, std::round(counts), 1e-6);
    }
    ASSERT_LE(std::abs(m.theta - x(0)), q / 2 + 1e-12);
    ASSERT_LE(std::abs(m.alpha - x(1)), q / 2 + 1e-12);
    if (m.alpha != x(1)) ++distinct_errors;
  }
  EXPECT_GT(distinct_errors, 250);  // the grid is really applied
}

TEST(SimulatedQube, ActuationDelayShiftsTheInputByWholeSamples) {
  for (int delay : {1, 3}) {
    SimulatedQubeSettings<double> delayed_settings;
    delayed_settings.actuation_delay = delay;
    Plant delayed(delayed_settings);
    Plant reference;  // fed u_{k - delay}, 0 before
    const State x0(0.0, 0.02, 0.0, 0.0);
    delayed.reset(x0);
    reference.reset(x0);
    for (int k = 0; k < 100; ++k) {
      const double u = input_sequence(k);
      delayed.write_voltage(u);
      // the voltage written d samples ago is the one acting now
      ASSERT_NEAR(delayed.applied_voltage(), k >= delay ? input_sequence(k - delay) : 0.0, 1e-12);
      delayed.sleep_until((k + 1) * kTs);
      reference.step(k >= delay ? input_sequence(k - delay) : 0.0);
      ASSERT_LT((delayed.true_state() - reference.true_state()).cwiseAbs().maxCoeff(), 1e-12)
          << "delay " << delay << " step " << k;
    }
  }
}

TEST(SimulatedQube, AmplifierSaturatesAtItsLimit) {
  Plant plant;
  plant.write_voltage(20.0);
  EXPECT_EQ(plant.applied_voltage(), 15.0);
  plant.write_voltage(-30.0);
  EXPECT_EQ(plant.applied_voltage(), -15.0);
  plant.write_voltage(4.0);
  EXPECT_EQ(plant.applied_voltage(), 4.0);
  EXPECT_EQ(plant.write_voltage(std::nan("")), IoStatus::DeviceError);
  EXPECT_EQ(plant.applied_voltage(), 0.0);
  SimulatedQubeSettings<double> s;
  s.amplifier_limit = 10;
  Plant limited(s);
  limited.write_voltage(12.0);
  EXPECT_EQ(limited.applied_voltage(), 10.0);
}

// With the pendulum hanging (alpha = pi) and a constant voltage the arm settles where motor
// torque equals friction: k_m / R_m (V - k_m v) = (b_r + b_extra) v + tau_c tanh(v / v_s).
TEST(SimulatedQube, FrictionGivesTheClosedFormSteadyArmSpeed) {
  SimulatedQubeSettings<double> s;
  s.parameters.pendulum_damping = 0.01;  // damp the pendulum's swing quickly
  s.arm_coulomb_friction = 0.002;
  s.arm_viscous_friction = 0.0015;
  const auto& p = s.parameters;
  for (double volts : {0.3, 1.0, 3.0}) {
    Plant plant(s);
    plant.reset(State(0.0, std::numbers::pi, 0.0, 0.0));
    for (int k = 0; k < 1500; ++k) plant.step(volts);
    const auto balance = [&](double v) {
      return p.back_emf_constant / p.motor_resistance * (volts - p.back_emf_constant * v) -
             (p.arm_damping + s.arm_viscous_friction) * v -
             s.arm_coulomb_friction * std::tanh(v / s.friction_smoothing_velocity);
    };
    double lo = 0, hi = 1000;  // balance(lo) > 0 > balance(hi)
    for (int i = 0; i < 200; ++i) (balance((lo + hi) / 2) > 0 ? lo : hi) = (lo + hi) / 2;
    EXPECT_NEAR(plant.true_state()(2), lo, 1e-6 * std::max(1.0, lo)) << volts << " V";
    EXPECT_NEAR(plant.true_state()(3), 0.0, 1e-6);
  }
}

TEST(SimulatedQube, DisabledAmplifierProducesNoTorque) {
  SimulatedQubeSettings<double> s;
  s.parameters.arm_damping = 0;
  s.parameters.pendulum_damping = 0;
  const State x0(0.0, 2.5, 1.0, 0.0);
  Plant off(s), on(s);
  off.reset(x0);
  on.reset(x0);
  off.disable_amplifier();
  EXPECT_FALSE(off.drive_active());
  const double e0 = off.model().energy(x0);
  for (int k = 0; k < 200; ++k) {
    off.step(10.0);  // commanded, but the amplifier is off
    on.step(0.0);    // 0 V through an enabled amplifier: back-emf brakes the arm
  }
  EXPECT_NEAR(off.model().energy(off.true_state()), e0, 1e-7 * std::abs(e0));
  EXPECT_LT(on.model().energy(on.true_state()), e0 - 1e-4);
}

TEST(SimulatedQube, NoiseIsSeededAndHasTheConfiguredSpread) {
  SimulatedQubeSettings<double> s;
  s.measurement_noise = 0.01;
  s.seed = 42;
  Plant a(s), b(s);
  s.seed = 43;
  Plant c(s);
  std::vector<double> errors;
  bool differs = false;
  for (int k = 0; k < 4000; ++k) {
    const auto ma = a.read();
    const auto mb = b.read();
    const auto mc = c.read();
    ASSERT_EQ(ma.theta, mb.theta);
    ASSERT_EQ(ma.alpha, mb.alpha);
    differs = differs || ma.theta != mc.theta;
    errors.push_back(ma.theta);
    errors.push_back(ma.alpha);
    a.sleep_until((k + 1) * kTs);
    b.sleep_until((k + 1) * kTs);
    c.sleep_until((k + 1) * kTs);
  }
  EXPECT_TRUE(differs);
  double sum = 0, sum2 = 0;
  for (double e : errors) {
    sum += e;
    sum2 += e * e;
  }
  const double n = static_cast<double>(errors.size());
  EXPECT_NEAR(sum / n, 0.0, 5 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 0.01 * 0.05);  // 8000 samples: std error ~0.8 %
  // reseed restarts the noise sequence: a plant at rest (x = 0 is an equilibrium) reads the
  // same noisy angles as a fresh plant with that seed.
  s.seed = 42;
  Plant fresh(s);
  a.reseed(42);
  EXPECT_EQ(a.read().theta, fresh.read().theta);
}

TEST(SimulatedQube, ResetRestoresARunnablePlant) {
  Plant plant;
  plant.disable_amplifier();
  plant.write_voltage(3.0);
  plant.sleep_until(0.5);
  const State x0(0.2, -0.1, 0.0, 0.5);
  plant.reset(x0);
  EXPECT_EQ(plant.true_state(), x0);
  EXPECT_EQ(plant.applied_voltage(), 0.0);
  EXPECT_TRUE(plant.amplifier_enabled());
  EXPECT_DOUBLE_EQ(plant.now(), 0.5);  // plant time runs on; states restart
}

TEST(SimulatedQube, RejectsBadSettings) {
  SimulatedQubeSettings<double> s;
  s.actuation_delay = -1;
  EXPECT_THROW(Plant{s}, std::invalid_argument);
  s = {};
  s.actuation_delay = Plant::kMaxDelay + 1;
  EXPECT_THROW(Plant{s}, std::invalid_argument);
  s = {};
  s.sample_time = 0;
  EXPECT_THROW(Plant{s}, std::invalid_argument);
  s = {};
  s.arm_coulomb_friction = -1;
  EXPECT_THROW(Plant{s}, std::invalid_argument);
}

TEST(LabProfile, DiffersFromNominalAsDocumented) {
  const auto nominal = nominal_profile<double>();
  const auto lab = lab_profile<double>();
  EXPECT_DOUBLE_EQ(lab.parameters.pendulum_mass / nominal.parameters.pendulum_mass, 1.05);
  EXPECT_DOUBLE_EQ(lab.parameters.arm_mass / nominal.parameters.arm_mass, 1.04);
  EXPECT_DOUBLE_EQ(lab.parameters.motor_resistance / nominal.parameters.motor_resistance, 1.08);
  EXPECT_EQ(lab.actuation_delay, 1);
  EXPECT_EQ(lab.encoder_resolution, kQubeEncoderResolution<double>);
  EXPECT_GT(lab.arm_coulomb_friction, 0.0);
  EXPECT_EQ(nominal.actuation_delay, 0);
  EXPECT_EQ(nominal.encoder_resolution, 0.0);
}

TEST(LabProfile, VaryParametersStaysWithinTheSpreadAndIsSeeded) {
  const QubeServo2Parameters<double> p;
  const auto a = vary_parameters(p, 0.1, 7);
  const auto b = vary_parameters(p, 0.1, 7);
  const auto c = vary_parameters(p, 0.1, 8);
  EXPECT_EQ(a.pendulum_mass, b.pendulum_mass);
  EXPECT_NE(a.pendulum_mass, c.pendulum_mass);
  for (auto [varied, original] : {std::pair{a.motor_resistance, p.motor_resistance},
                                  std::pair{a.arm_mass, p.arm_mass}, std::pair{a.pendulum_length, p.pendulum_length},
                                  std::pair{a.pendulum_damping, p.pendulum_damping}}) {
    EXPECT_LE(std::abs(varied / original - 1), 0.1 + 1e-12);
    EXPECT_NE(varied, original);
  }
}

}  // namespace
}  // namespace rlmpc
