// Experience replay with static memory: a ring of transitions (s, a, r, s', done) whose storage
// is inside the object, and uniform seeded sampling of a compile-time batch into preallocated
// matrices. Paper: "RLMPC Design", Algorithm 1 ("Store transition (s_k, a_k, r_k, s_{k+1}) in
// replay buffer") and DDPG's minibatch of M transitions (Lillicrap et al. 2015).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "rlmpc/rl/random.hpp"

namespace rlmpc {

// One environment step. `done` marks a terminal s' (the episode ended there, e.g. on a soft
// constraint violation), so that no value is bootstrapped from it; an episode cut by its time
// limit is not terminal.
template <typename Scalar, int StateDim, int ActionDim>
struct Transition {
  Eigen::Matrix<Scalar, StateDim, 1> state = Eigen::Matrix<Scalar, StateDim, 1>::Zero();
  Eigen::Matrix<Scalar, ActionDim, 1> action = Eigen::Matrix<Scalar, ActionDim, 1>::Zero();
  Scalar reward = Scalar(0);
  Eigen::Matrix<Scalar, StateDim, 1> next_state = Eigen::Matrix<Scalar, StateDim, 1>::Zero();
  bool done = false;
};

// A sampled minibatch: column j of each matrix belongs to transition indices[j].
// `not_done` holds 1 - done, the factor of the bootstrapped term of the TD target.
template <typename Scalar, int StateDim, int ActionDim, int Batch>
struct TransitionBatch {
  Eigen::Matrix<Scalar, StateDim, Batch> states;
  Eigen::Matrix<Scalar, ActionDim, Batch> actions;
  Eigen::Matrix<Scalar, 1, Batch> rewards;
  Eigen::Matrix<Scalar, StateDim, Batch> next_states;
  Eigen::Matrix<Scalar, 1, Batch> not_done;
  std::array<int, Batch> indices{};
};

// Ring buffer of at most Capacity transitions. Once full, each push overwrites the oldest one.
// Each transition is one contiguous record [s, a, r, s', done] of kRecordSize scalars so that
// sampling touches two cache lines per transition. The storage is a plain array member, so a
// large buffer must live on the heap: create it (or the learner that holds it) once at set-up,
// e.g. with std::make_unique. push() and sample() never allocate or throw.
template <typename Scalar, int StateDim, int ActionDim, int Capacity>
class ReplayBuffer {
  static_assert(StateDim > 0 && ActionDim > 0, "state and action dimensions must be positive");
  static_assert(Capacity > 0, "the capacity must be positive");

 public:
  static constexpr int kStateDim = StateDim;
  static constexpr int kActionDim = ActionDim;
  static constexpr int kCapacity = Capacity;
  static constexpr int kRecordSize = 2 * StateDim + ActionDim + 2;

  using State = Eigen::Matrix<Scalar, StateDim, 1>;
  using Action = Eigen::Matrix<Scalar, ActionDim, 1>;
  using Item = Transition<Scalar, StateDim, ActionDim>;
  template <int Batch>
  using Sample = TransitionBatch<Scalar, StateDim, ActionDim, Batch>;

  // Appends a transition; overwrites the oldest one when full. A transition with a NaN/Inf
  // state, action, reward or next state is refused (false, nothing stored): one such record
  // would poison every minibatch that samples it.
  template <typename S, typename A, typename S2>
  bool push(const Eigen::MatrixBase<S>& state, const Eigen::MatrixBase<A>& action, Scalar reward,
            const Eigen::MatrixBase<S2>& next_state, bool done) noexcept {
    if (!state.allFinite() || !action.allFinite() || !std::isfinite(reward) || !next_state.allFinite()) {
      ++refused_;
      return false;
    }
    Scalar* r = record(head_);
    Eigen::Map<State>(r + kStateOffset) = state;
    Eigen::Map<Action>(r + kActionOffset) = action;
    r[kRewardOffset] = reward;
    Eigen::Map<State>(r + kNextStateOffset) = next_state;
    r[kDoneOffset] = done ? Scalar(1) : Scalar(0);
    head_ = head_ + 1 == Capacity ? 0 : head_ + 1;
    if (size_ < Capacity) ++size_;
    ++pushed_;
    return true;
  }
  bool push(const Item& t) noexcept { return push(t.state, t.action, t.reward, t.next_state, t.done); }

  // The transition in slot `index` (0 <= index < size()). Slots are filled in push order and
  // reused cyclically: the newest transition sits in slot (total_pushed() - 1) % Capacity.
  [[nodiscard]] Item at(int index) const noexcept {
    const Scalar* r = record(index);
    Item t;
    t.state = Eigen::Map<const State>(r + kStateOffset);
    t.action = Eigen::Map<const Action>(r + kActionOffset);
    t.reward = r[kRewardOffset];
    t.next_state = Eigen::Map<const State>(r + kNextStateOffset);
    t.done = r[kDoneOffset] != Scalar(0);
    return t;
  }

  // Draws Batch slots uniformly with replacement from [0, size()) and gathers them into `out`.
  // Expects size() > 0 (returns false and leaves `out` untouched otherwise).
  template <int Batch>
  bool sample(RandomEngine& rng, Sample<Batch>& out) const noexcept {
    if (size_ == 0) return false;
    // Draw every index first and prefetch its record, so that the cache misses of a large
    // buffer overlap instead of being paid one after the other.
    const UniformBelow draw(static_cast<std::uint64_t>(size_));  // rng.below(size_), divisions hoisted
    for (int j = 0; j < Batch; ++j) {
      const int index = static_cast<int>(draw(rng));
      out.indices[static_cast<std::size_t>(j)] = index;
      prefetch(record(index));
    }
    for (int j = 0; j < Batch; ++j) {
      const Scalar* r = record(out.indices[static_cast<std::size_t>(j)]);
      out.states.col(j) = Eigen::Map<const State>(r + kStateOffset);
      out.actions.col(j) = Eigen::Map<const Action>(r + kActionOffset);
      out.rewards(j) = r[kRewardOffset];
      out.next_states.col(j) = Eigen::Map<const State>(r + kNextStateOffset);
      out.not_done(j) = Scalar(1) - r[kDoneOffset];
    }
    return true;
  }

  [[nodiscard]] int size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] bool full() const noexcept { return size_ == Capacity; }
  [[nodiscard]] static constexpr int capacity() noexcept { return Capacity; }
  // Transitions pushed since construction or clear(), including overwritten ones.
  [[nodiscard]] std::int64_t total_pushed() const noexcept { return pushed_; }
  // Non-finite transitions refused by push() since construction or clear().
  [[nodiscard]] std::int64_t refused() const noexcept { return refused_; }

  // Forgets every transition (the memory is kept).
  void clear() noexcept {
    head_ = 0;
    size_ = 0;
    pushed_ = 0;
    refused_ = 0;
  }

 private:
  static constexpr int kStateOffset = 0;
  static constexpr int kActionOffset = StateDim;
  static constexpr int kRewardOffset = StateDim + ActionDim;
  static constexpr int kNextStateOffset = StateDim + ActionDim + 1;
  static constexpr int kDoneOffset = 2 * StateDim + ActionDim + 1;

  static void prefetch([[maybe_unused]] const Scalar* r) noexcept {
#if defined(__GNUC__) || defined(__clang__)
    constexpr int kLine = 64 / static_cast<int>(sizeof(Scalar));
    for (int k = 0; k < kRecordSize; k += kLine) __builtin_prefetch(r + k);
    __builtin_prefetch(r + kRecordSize - 1);
#endif
  }

  [[nodiscard]] Scalar* record(int index) noexcept {
    return storage_.data() + static_cast<std::size_t>(index) * kRecordSize;
  }
  [[nodiscard]] const Scalar* record(int index) const noexcept {
    return storage_.data() + static_cast<std::size_t>(index) * kRecordSize;
  }

  std::array<Scalar, static_cast<std::size_t>(Capacity) * kRecordSize> storage_{};
  int head_ = 0;
  int size_ = 0;
  std::int64_t pushed_ = 0;
  std::int64_t refused_ = 0;
};

}  // namespace rlmpc
