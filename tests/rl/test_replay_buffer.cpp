// ReplayBuffer: ring wrap-around, record layout, gathering into a batch, uniform sampling
// (chi-square with a fixed seed) and reproducibility.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "rlmpc/rl/replay_buffer.hpp"

namespace rlmpc {
namespace {

using Buffer = ReplayBuffer<float, 3, 2, 5>;

// Transition number k has entries that encode k, so any slot can be checked independently.
Buffer::Item make_transition(int k) {
  Buffer::Item t;
  t.state << 10.0f * k, 10.0f * k + 1, 10.0f * k + 2;
  t.action << -1.0f * k, -1.0f * k - 0.5f;
  t.reward = 0.25f * k;
  t.next_state << 10.0f * k + 3, 10.0f * k + 4, 10.0f * k + 5;
  t.done = k % 3 == 0;
  return t;
}

void expect_equal(const Buffer::Item& a, const Buffer::Item& b) {
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.reward, b.reward);
  EXPECT_EQ(a.next_state, b.next_state);
  EXPECT_EQ(a.done, b.done);
}

TEST(ReplayBuffer, FillsInOrderThenOverwritesTheOldest) {
  Buffer buffer;
  EXPECT_TRUE(buffer.empty());
  EXPECT_EQ(Buffer::kRecordSize, 3 + 2 + 1 + 3 + 1);
  for (int k = 0; k < 3; ++k) buffer.push(make_transition(k));
  EXPECT_EQ(buffer.size(), 3);
  EXPECT_FALSE(buffer.full());
  for (int k = 0; k < 3; ++k) expect_equal(buffer.at(k), make_transition(k));

  // 12 pushes into 5 slots: slot i holds the newest k with k % 5 == i, i.e. k = 10, 11, 7, 8, 9.
  for (int k = 3; k < 12; ++k) buffer.push(make_transition(k));
  EXPECT_EQ(buffer.size(), 5);
  EXPECT_TRUE(buffer.full());
  EXPECT_EQ(buffer.total_pushed(), 12);
  const int expected[5] = {10, 11, 7, 8, 9};
  for (int i = 0; i < 5; ++i) expect_equal(buffer.at(i), make_transition(expected[i]));

  buffer.clear();
  EXPECT_TRUE(buffer.empty());
  EXPECT_EQ(buffer.total_pushed(), 0);
}

TEST(ReplayBuffer, SampleGathersTheRecordsItNames) {
  Buffer buffer;
  Buffer::Sample<4> batch;
  RandomEngine rng(1);
  EXPECT_FALSE(buffer.sample(rng, batch));  // empty: nothing to draw
  for (int k = 0; k < 8; ++k) buffer.push(make_transition(k));
  ASSERT_TRUE(buffer.sample(rng, batch));
  for (int j = 0; j < 4; ++j) {
    const int index = batch.indices[static_cast<std::size_t>(j)];
    ASSERT_GE(index, 0);
    ASSERT_LT(index, buffer.size());
    const auto t = buffer.at(index);
    EXPECT_EQ(batch.states.col(j), t.state);
    EXPECT_EQ(batch.actions.col(j), t.action);
    EXPECT_EQ(batch.rewards(j), t.reward);
    EXPECT_EQ(batch.next_states.col(j), t.next_state);
    EXPECT_EQ(batch.not_done(j), t.done ? 0.0f : 1.0f);
  }
}

TEST(ReplayBuffer, SamplesOnlyFilledSlots) {
  ReplayBuffer<double, 1, 1, 100> buffer;
  for (int k = 0; k < 3; ++k) {
    buffer.push(Eigen::Matrix<double, 1, 1>(k), Eigen::Matrix<double, 1, 1>(0), 0.0,
                Eigen::Matrix<double, 1, 1>(0), false);
  }
  ReplayBuffer<double, 1, 1, 100>::Sample<64> batch;
  RandomEngine rng(3);
  for (int rep = 0; rep < 20; ++rep) {
    ASSERT_TRUE(buffer.sample(rng, batch));
    for (const int index : batch.indices) EXPECT_LT(index, 3);
    EXPECT_TRUE((batch.states.array() >= 0).all() && (batch.states.array() <= 2).all());
  }
}

TEST(ReplayBuffer, SamplingIsUniformByChiSquare) {
  // A wrapped-around buffer of 50 slots, 1000 batches of 64: 64000 draws, 1280 expected per
  // slot. chi-square with 49 degrees of freedom: the 0.999 quantile is 85.35.
  constexpr int kSlots = 50;
  auto buffer = std::make_unique<ReplayBuffer<float, 2, 1, kSlots>>();
  for (int k = 0; k < 3 * kSlots + 7; ++k) {
    buffer->push(Eigen::Vector2f(static_cast<float>(k), 0.0f), Eigen::Matrix<float, 1, 1>(0.0f),
                 0.0f, Eigen::Vector2f::Zero(), false);
  }
  ReplayBuffer<float, 2, 1, kSlots>::Sample<64> batch;
  RandomEngine rng(12345);
  std::vector<int> counts(kSlots, 0);
  constexpr int kBatches = 1000;
  for (int b = 0; b < kBatches; ++b) {
    ASSERT_TRUE(buffer->sample(rng, batch));
    for (const int index : batch.indices) ++counts[static_cast<std::size_t>(index)];
  }
  const double expected = 64.0 * kBatches / kSlots;
  double chi2 = 0;
  for (const int c : counts) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 85.35);
}

TEST(ReplayBuffer, SameSeedSameBatches) {
  Buffer buffer;
  for (int k = 0; k < 5; ++k) buffer.push(make_transition(k));
  RandomEngine a(77), b(77);
  Buffer::Sample<16> x, y;
  for (int rep = 0; rep < 5; ++rep) {
    ASSERT_TRUE(buffer.sample(a, x));
    ASSERT_TRUE(buffer.sample(b, y));
    EXPECT_EQ(x.indices, y.indices);
    EXPECT_EQ(x.states, y.states);
  }
}

TEST(ReplayBuffer, LargeCapacityLivesOnTheHeap) {
  // 10^5 transitions of the RLMPC layout (s in R^10, a in R^1): 2.2 million floats.
  auto buffer = std::make_unique<ReplayBuffer<float, 10, 1, 100000>>();
  EXPECT_GE(sizeof(*buffer), sizeof(float) * 100000u * 23u);
  Transition<float, 10, 1> t;
  t.state.setConstant(1.0f);
  t.reward = -3.0f;
  for (int k = 0; k < 100001; ++k) buffer->push(t);
  EXPECT_EQ(buffer->size(), 100000);
  EXPECT_EQ(buffer->at(0).reward, -3.0f);
}

}  // namespace
}  // namespace rlmpc
