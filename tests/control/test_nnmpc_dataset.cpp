// NNMPC training data (control/nnmpc_dataset.hpp): seeded determinism, labels equal to a
// separate cold-started DRMPC's act_from_points, features equal to the state and the reference
// sampled at t + 10 j Ts, rollouts that really are closed loops of the plant, ranges, settings.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "nnmpc_fixture.hpp"
#include "rlmpc/control/nnmpc_dataset.hpp"

namespace rlmpc {
namespace {

using Generator = NnmpcDatasetGenerator<test::PaperDrmpc>;
using Dataset = Generator::Dataset;
using Settings = Generator::Settings;

Settings short_settings(std::uint64_t seed = 42) {
  Settings s;
  s.seed = seed;
  s.rollout_steps = 60;
  return s;
}

std::unique_ptr<Generator> make_generator(const Settings& s) {
  return std::make_unique<Generator>(*test::paper_drmpc(), s);
}

TEST(NnmpcDataset, SameSeedSameDataDifferentSeedDifferentData) {
  const auto model = test::nnmpc_plant_model();
  auto driver = test::paper_drmpc();
  auto make = [&](std::uint64_t seed) {
    auto g = make_generator(short_settings(seed));
    Dataset d;
    g->add_random_samples(200, d);
    g->add_rollouts(model, *driver, 3, d);
    return d;
  };
  const Dataset a = make(42);
  const Dataset b = make(42);
  const Dataset c = make(43);
  ASSERT_EQ(a.size(), 200 + 3 * 60);
  EXPECT_TRUE(a == b);
  EXPECT_FALSE(a == c);
}

TEST(NnmpcDataset, LabelsEqualAColdStartedDrmpc) {
  const auto model = test::nnmpc_plant_model();
  auto driver = test::paper_drmpc();
  auto g = make_generator(short_settings());
  Dataset d;
  g->add_random_samples(150, d);
  g->add_rollouts(model, *driver, 2, d);
  auto reference = test::paper_drmpc();
  for (int i = 0; i < d.size(); ++i) {
    const Eigen::Vector4d x = d.features().col(i).head<4>();
    const test::PaperDrmpc::Points points = d.features().col(i).tail<6>();
    reference->reset();
    const auto a = reference->act_from_points(x, points);
    ASSERT_EQ(a.status, PolicyStatus::Ok);
    EXPECT_NEAR(d.labels()(i), a.u(0), 1e-9) << "sample " << i;
  }
}

TEST(NnmpcDataset, RandomSamplesLieInTheBoxAndPointsSampleTheReference) {
  Settings s = short_settings();
  auto g = make_generator(s);
  Dataset d;
  const auto report = g->add_random_samples(500, d);
  EXPECT_EQ(report.added, 500);
  EXPECT_EQ(report.label_failures, 0);
  const double bound = std::max(s.amplitude_max, s.step_level_max);
  for (int i = 0; i < d.size(); ++i) {
    for (int j = 0; j < 4; ++j) ASSERT_LE(std::abs(d.features()(j, i)), s.state_half_range(j));
    for (int j = 4; j < 10; ++j) ASSERT_LE(std::abs(d.features()(j, i)), bound + 1e-12);
    ASSERT_LE(std::abs(d.labels()(i)), 12.0 + 1e-9);
  }
  // The points are the reference at t + 10 j Ts (the downsampler's grid), for every kind.
  for (int trial = 0; trial < 60; ++trial) {
    const auto r = g->random_reference();
    const double t = 0.37 * trial;
    test::PaperDrmpc::Points p;
    g->reference_points(r, t, p);
    for (int j = 0; j < 6; ++j) ASSERT_DOUBLE_EQ(p(j), r.value(t + 0.1 * j));
  }
}

TEST(NnmpcDataset, ReferenceFamilyHasTheConfiguredMixAndRanges) {
  Settings s = short_settings();
  auto g = make_generator(s);
  const int n = 3000;
  int sines = 0;
  int squares = 0;
  for (int i = 0; i < n; ++i) {
    const auto r = g->random_reference();
    if (r.kind == NnmpcReferenceKind::Sine) {
      ++sines;
      ASSERT_GE(std::abs(r.sine.amplitude), s.amplitude_min);
      ASSERT_LE(std::abs(r.sine.amplitude), s.amplitude_max);
      ASSERT_GE(r.sine.angular_frequency, s.frequency_min);
      ASSERT_LE(r.sine.angular_frequency, s.frequency_max);
    } else if (r.kind == NnmpcReferenceKind::Square) {
      ++squares;
      ASSERT_GE(r.square.period, 2 * std::numbers::pi / s.frequency_max - 1e-12);
      ASSERT_LE(r.square.period, 2 * std::numbers::pi / s.frequency_min + 1e-12);
    } else {
      ASSERT_LE(std::abs(r.step_after), s.step_level_max);
    }
  }
  // Binomial counts: 4 standard deviations.
  auto near = [&](int count, double p) { return std::abs(count - n * p) <= 4 * std::sqrt(n * p * (1 - p)); };
  EXPECT_TRUE(near(sines, s.sine_fraction)) << sines;
  EXPECT_TRUE(near(squares, s.square_fraction)) << squares;
}

TEST(NnmpcDataset, NoiselessRolloutsFollowThePlantUnderTheLabels) {
  Settings s = short_settings();
  s.label_noise_std.setZero();
  s.zero_start_fraction = 1.0;
  const auto model = test::nnmpc_plant_model();
  auto driver = test::paper_drmpc();
  auto g = make_generator(s);
  Dataset d;
  const auto report = g->add_rollouts(model, *driver, 3, d);
  ASSERT_EQ(report.added, 3 * s.rollout_steps);
  EXPECT_EQ(report.rollouts_aborted, 0);
  for (int r = 0; r < 3; ++r) {
    const int first = r * s.rollout_steps;
    EXPECT_EQ(d.features().col(first).head<4>().norm(), 0.0);  // zero start
    for (int k = 0; k + 1 < s.rollout_steps; ++k) {
      const Eigen::Vector4d x = d.features().col(first + k).head<4>();
      Eigen::Matrix<double, 1, 1> u;
      u(0) = d.labels()(first + k);  // the driver is a DRMPC too: its move is the label
      const Eigen::Vector4d next = model.next(x, u);
      ASSERT_LE((d.features().col(first + k + 1).head<4>() - next).norm(), 1e-8) << r << " " << k;
    }
  }
}

TEST(NnmpcDataset, InvalidSettingsThrow) {
  Settings s = short_settings();
  s.sine_fraction = 0.9;
  s.square_fraction = 0.2;
  EXPECT_THROW(make_generator(s), std::invalid_argument);
  s = short_settings();
  s.amplitude_min = 2;
  EXPECT_THROW(make_generator(s), std::invalid_argument);
  s = short_settings();
  s.frequency_min = 0;
  EXPECT_THROW(make_generator(s), std::invalid_argument);
  s = short_settings();
  s.rollout_steps = 0;
  EXPECT_THROW(make_generator(s), std::invalid_argument);
  s = short_settings();
  s.label_noise_std(1) = -1;
  EXPECT_THROW(make_generator(s), std::invalid_argument);
}

TEST(NnmpcDataset, AppendConcatenates) {
  auto g = make_generator(short_settings());
  Dataset a;
  Dataset b;
  g->add_random_samples(10, a);
  g->add_random_samples(7, b);
  Dataset c = a;
  c.append(b);
  ASSERT_EQ(c.size(), 17);
  EXPECT_EQ(c.features().rightCols(7), b.features());
  EXPECT_EQ(c.labels().leftCols(10), a.labels());
}

}  // namespace
}  // namespace rlmpc
