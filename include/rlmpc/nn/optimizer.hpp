// First-order optimizers for the MLP parameters: Adam (Kingma & Ba 2015, with bias correction;
// used by the paper's DDPG and by the NNMPC training) and plain SGD with optional momentum, plus
// gradient clipping by global norm. State (moments) lives inside the object: create it once.
// step() is allocation-free and noexcept.
//
// Adam, for step t = 1, 2, ... and gradient g:
//   m = b1 m + (1 - b1) g,   v = b2 v + (1 - b2) g^2,
//   p -= lr * (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps)
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "rlmpc/nn/flatten.hpp"

namespace rlmpc {

template <typename Scalar>
struct AdamSettings {
  Scalar learning_rate = Scalar(1e-3);
  Scalar beta1 = Scalar(0.9);
  Scalar beta2 = Scalar(0.999);
  Scalar epsilon = Scalar(1e-8);
};

template <typename Scalar>
struct SgdSettings {
  Scalar learning_rate = Scalar(1e-2);
  Scalar momentum = Scalar(0);  // 0: plain SGD; otherwise v = momentum v + g, p -= lr v
};

namespace detail {
template <typename Vector>
concept ContiguousVector = requires(Vector v) {
  { v.data() };
  { v.size() };
  { v.innerStride() };
};
}  // namespace detail

// Scales g in place so that ||g||_2 <= max_norm; returns the norm before clipping.
// g: any contiguous writable Eigen vector or Map.
template <typename Vector>
auto clip_gradient_norm(Vector&& gradient, typename std::remove_cvref_t<Vector>::Scalar max_norm) noexcept {
  const auto norm = gradient.norm();
  if (norm > max_norm && norm > 0) gradient *= max_norm / norm;
  return norm;
}

template <typename Scalar, int Size>
class Adam {
  static_assert(Size > 0, "Adam needs a positive compile-time parameter count");

 public:
  using Array = Eigen::Array<Scalar, Size, 1>;
  static constexpr int kSize = Size;

  AdamSettings<Scalar> settings{};

  Adam() noexcept { reset(); }
  explicit Adam(const AdamSettings<Scalar>& s) noexcept : settings(s) { reset(); }

  // Clears the moments and the step counter.
  void reset() noexcept {
    m_.fill(Scalar(0));
    v_.fill(Scalar(0));
    beta1_power_ = Scalar(1);
    beta2_power_ = Scalar(1);
    steps_ = 0;
  }

  // One update of params (size Size) with gradient (size Size); both contiguous Eigen vectors.
  template <typename Params, typename Gradient>
  void step(Params&& params, const Gradient& gradient) noexcept {
    eigen_assert(params.size() == Size && gradient.size() == Size);
    const Scalar b1 = settings.beta1;
    const Scalar b2 = settings.beta2;
    beta1_power_ *= b1;
    beta2_power_ *= b2;
    ++steps_;
    // lr * mhat / (sqrt(vhat) + eps) = step_size * m / (sqrt(v) + eps * sqrt(1 - b2^t)),
    // the rearrangement Kingma & Ba give in section 2 (exact in real arithmetic).
    const Scalar correction2 = std::sqrt(Scalar(1) - beta2_power_);
    const Coefficients c{b1, b2, settings.learning_rate * correction2 / (Scalar(1) - beta1_power_),
                         settings.epsilon * correction2};
    // One pass over the parameters in register-sized chunks (m, v and p of a chunk are updated
    // while it is in registers), then the tail: three separate array statements would stream
    // the four arrays through memory three times.
    Scalar* p = params.data();
    const Scalar* g = gradient.data();
    int i = 0;
    for (; i + kChunk <= Size; i += kChunk) update<kChunk>(c, p + i, g + i, m_.data() + i, v_.data() + i);
    if constexpr (Size % kChunk != 0) {
      update<Size % kChunk>(c, p + i, g + i, m_.data() + i, v_.data() + i);
    }
  }

  [[nodiscard]] long steps() const noexcept { return steps_; }
  [[nodiscard]] Eigen::Map<const Array> first_moment() const noexcept { return Eigen::Map<const Array>(m_.data()); }
  [[nodiscard]] Eigen::Map<const Array> second_moment() const noexcept { return Eigen::Map<const Array>(v_.data()); }

 private:
  static constexpr int kChunk = 256 / static_cast<int>(sizeof(Scalar));  // 4 AVX-512 registers

  struct Coefficients {
    Scalar beta1, beta2, step_size, epsilon;
  };

  template <int N>
  RLMPC_FLATTEN static void update(const Coefficients& c, Scalar* params, const Scalar* gradient,
                                   Scalar* first, Scalar* second) noexcept {
    using Chunk = Eigen::Array<Scalar, N, 1>;
    const Eigen::Map<const Chunk> g(gradient);
    Eigen::Map<Chunk> m(first);
    Eigen::Map<Chunk> v(second);
    Eigen::Map<Chunk> p(params);
    const Chunk m_new = c.beta1 * m + (Scalar(1) - c.beta1) * g;
    const Chunk v_new = c.beta2 * v + (Scalar(1) - c.beta2) * g.square();
    m = m_new;
    v = v_new;
    p -= c.step_size * m_new / (v_new.sqrt() + c.epsilon);
  }

  alignas(64) std::array<Scalar, Size> m_;
  alignas(64) std::array<Scalar, Size> v_;
  Scalar beta1_power_;
  Scalar beta2_power_;
  long steps_;
};

template <typename Scalar, int Size>
class Sgd {
  static_assert(Size > 0, "Sgd needs a positive compile-time parameter count");

 public:
  using Array = Eigen::Array<Scalar, Size, 1>;
  static constexpr int kSize = Size;

  SgdSettings<Scalar> settings{};

  Sgd() noexcept { reset(); }
  explicit Sgd(const SgdSettings<Scalar>& s) noexcept : settings(s) { reset(); }

  void reset() noexcept { velocity_.fill(Scalar(0)); }

  template <typename Params, typename Gradient>
  void step(Params&& params, const Gradient& gradient) noexcept {
    eigen_assert(params.size() == Size && gradient.size() == Size);
    Eigen::Map<Array> p(params.data());
    const Eigen::Map<const Array> g(gradient.data());
    if (settings.momentum == Scalar(0)) {
      p -= settings.learning_rate * g;
    } else {
      Eigen::Map<Array> v(velocity_.data());
      v = settings.momentum * v + g;
      p -= settings.learning_rate * v;
    }
  }

 private:
  alignas(64) std::array<Scalar, Size> velocity_;
};

}  // namespace rlmpc
