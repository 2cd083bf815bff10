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
    Eigen::Map<Array> p(params.data());
    const Eigen::Map<const Array> g(gradient.data());
    Eigen::Map<Array> m(m_.data());
    Eigen::Map<Array> v(v_.data());
    const Scalar b1 = settings.beta1;
    const Scalar b2 = settings.beta2;
    beta1_power_ *= b1;
    beta2_power_ *= b2;
    ++steps_;
    // lr * mhat / (sqrt(vhat) + eps) = step_size * m / (sqrt(v) + eps * sqrt(1 - b2^t)),
    // the rearrangement Kingma & Ba give in section 2 (exact in real arithmetic).
    const Scalar correction2 = std::sqrt(Scalar(1) - beta2_power_);
    const Scalar step_size = settings.learning_rate * correction2 / (Scalar(1) - beta1_power_);
    const Scalar eps = settings.epsilon * correction2;
    m = b1 * m + (Scalar(1) - b1) * g;
    v = b2 * v + (Scalar(1) - b2) * g.square();
    p -= step_size * m / (v.sqrt() + eps);
  }

  [[nodiscard]] long steps() const noexcept { return steps_; }
  [[nodiscard]] Eigen::Map<const Array> first_moment() const noexcept { return Eigen::Map<const Array>(m_.data()); }
  [[nodiscard]] Eigen::Map<const Array> second_moment() const noexcept { return Eigen::Map<const Array>(v_.data()); }

 private:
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
