// Fixed-size multilayer perceptron: the network of the paper's NNMPC ("Neural Network
// Approximated MPC": 10 inputs, 128 ReLU, 1 tanh output scaled by the 12 V bound) and of the
// DDPG actor and critic. Layer sizes and activations are template parameters, e.g.
//   Mlp<float, Dense<10, 128, ReLU>, Dense<128, 1, Tanh>>
// Everything lives inside the object (no heap): the trainable parameters in one contiguous
// 64-byte aligned std::array, plus two non-trainable affine stages saved with the weights:
//   input normalisation  x_n = (x - input_offset) .* input_scale
//   output scaling       y   = output_scale .* net(x_n)
// Parameter layout (documented in docs/nn.md and docs/file-format.md): layer by layer, the
// weight matrix W (Out x In, column-major) followed by the bias b (Out).
//
// forward(x) (one sample), forward(X, tape) (a batch, keeping activations) and backward(tape, ...)
// (gradients w.r.t. parameters and raw inputs) never allocate, throw or print.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <tuple>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

#include "rlmpc/nn/activation.hpp"
#include "rlmpc/nn/dense.hpp"
#include "rlmpc/nn/flatten.hpp"

namespace rlmpc {

// Weight initialisation (biases are always 0):
//   He            W ~ N(0, 2 / In)                       (suits ReLU layers)
//   Xavier        W ~ U(-sqrt(6 / (In + Out)), +sqrt(6 / (In + Out)))   (Glorot, suits tanh)
//   PerActivation He for ReLU layers, Xavier for the others
enum class Initialization { He, Xavier, PerActivation };

namespace detail {

// SplitMix64: a tiny portable generator, so a seed gives the same network on every platform
// (std::normal_distribution is implementation-defined).
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) noexcept : state_(seed) {}
  std::uint64_t next() noexcept {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Standard normal by Box-Muller (one of the pair is dropped: simplicity over speed, set-up only).
  double normal() noexcept {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::uint64_t state_;
};

template <typename Act, typename Scalar>
inline void apply_activation(Scalar* values, int count) noexcept {
  if constexpr (!std::is_same_v<Act, Identity>) {
    for (int i = 0; i < count; ++i) values[i] = Act::apply(values[i]);
  }
}

// f applied to a small fixed-size vector held in registers: ReLU as Eigen's vectorized max
// (the same values as ReLU::apply, NaN included), the others element by element.
template <typename Act, typename Vector>
inline void activate_in_registers(Vector& z) noexcept {
  if constexpr (std::is_same_v<Act, ReLU>) {
    z = z.cwiseMax(typename Vector::Scalar(0));
  } else if constexpr (!std::is_same_v<Act, Identity>) {
    for (int i = 0; i < z.size(); ++i) z(i) = Act::apply(z(i));
  }
}

// d * ReLU'(y) = d * (y > 0 ? 1 : 0) as an Eigen functor with a packet version, so that the
// product stays in Eigen's full-width vector registers. The same product written as a scalar
// loop is vectorized by GCC at 256 bits and then re-read at 512 bits through the stack (a
// store-forwarding stall: it made the fused backward slower than the unfused one).
struct ReluDerivativeProduct {
  template <typename Scalar>
  Scalar operator()(const Scalar& d, const Scalar& y) const noexcept {
    return d * ReLU::derivative_from_output(y);
  }
  template <typename Packet>
  Packet packetOp(const Packet& d, const Packet& y) const noexcept {
    using namespace Eigen::internal;
    // All-ones bits where 0 < y (false for NaN, as in derivative_from_output), masked onto 1.
    return pmul(d, pand(pcmp_lt(pzero(y), y), pset1<Packet>(1)));
  }
};

}  // namespace detail
}  // namespace rlmpc

template <>
struct Eigen::internal::functor_traits<rlmpc::detail::ReluDerivativeProduct> {
  enum { Cost = 3 * NumTraits<float>::AddCost, PacketAccess = true };
};

namespace rlmpc {
namespace detail {

// d *= f'(y) for small fixed-size vectors held in registers (the same arithmetic as
// multiply_activation_derivative below, which works on arrays in memory).
template <typename Act, typename Vector, typename Outputs>
inline void multiply_derivative_in_registers(Vector& d, const Outputs& y) noexcept {
  if constexpr (std::is_same_v<Act, ReLU>) {
    d = d.binaryExpr(y, ReluDerivativeProduct{});
  } else if constexpr (!std::is_same_v<Act, Identity>) {
    for (int i = 0; i < d.size(); ++i) d(i) *= Act::derivative_from_output(y(i));
  }
}

// delta[i] *= f'(y[i]).
template <typename Act, typename Scalar>
inline void multiply_activation_derivative(Scalar* delta, const Scalar* outputs, int count) noexcept {
  if constexpr (!std::is_same_v<Act, Identity>) {
    for (int i = 0; i < count; ++i) delta[i] *= Act::derivative_from_output(outputs[i]);
  }
}

// The register-blocked product of the wide batch layers (issue 20):
//   C (M x N) = A (M x K) B,   A column-major with contiguous columns, B(k, n) = b[k SK + n SN],
// in blocks of kProductRows x kProductCols that stay in vector registers over all K (one column
// segment of A loaded per k, each B element broadcast into kProductRows / packet FMAs), handed to
// store(row, col, block) when complete: the caller adds the bias and activates in registers
// (forward) or just stores (weight gradient). No packing, no temporaries: the 11-128-128-1
// critic's batch-64 forward + backward runs 1.33x faster than through Eigen's GEMM, at 75 % of
// the FMA peak (docs/benchmarks.md, session 13).
template <typename Scalar>
inline constexpr int kProductPacket = Eigen::internal::packet_traits<Scalar>::size;
template <typename Scalar>
inline constexpr int kProductRows = 2 * kProductPacket<Scalar>;
// 16 accumulators with 32 vector registers (AVX-512), 8 with 16 (AVX2, SSE).
template <typename Scalar>
inline constexpr int kProductCols = EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS >= 32 ? 8 : 4;

template <typename Scalar, int M, int N>
constexpr bool fits_register_blocks() {
  return M % kProductRows<Scalar> == 0 && N % kProductCols<Scalar> == 0;
}

// register_blocked_product's inner loop is written in Eigen's packets with pmadd, not as
// `acc.col(c) += column * b`: that expression is a multiply and an add, which g++ contracts
// into an FMA but clang (its default -ffp-contract=on contracts within one source expression
// only) does not, so the aarch64 build ran two instructions per multiply-add, and qemu-user two
// emulated operations; and at clang -O1 (the sanitizer build) the expression's evaluators
// stayed out of line. Where Eigen has no SIMD the packet is the scalar and pmadd is a * b + c,
// as before.
template <typename Scalar, int M, int N, int K, int SK, int SN, typename Store>
RLMPC_FLATTEN inline void register_blocked_product(const Scalar* a, const Scalar* b, const Store& store) noexcept {
  using Packet = typename Eigen::internal::packet_traits<Scalar>::type;
  constexpr int kP = kProductPacket<Scalar>;
  constexpr int kR = kProductRows<Scalar>;
  constexpr int kC = kProductCols<Scalar>;
  static_assert(kR == 2 * kP, "register_blocked_product: a block is two packets tall");
  static_assert(fits_register_blocks<Scalar, M, N>(), "register_blocked_product: sizes must fit the blocks");
  for (int r = 0; r < M; r += kR) {
    for (int n = 0; n < N; n += kC) {
      Packet top[kC];
      Packet bottom[kC];
      for (int c = 0; c < kC; ++c) top[c] = bottom[c] = Eigen::internal::pset1<Packet>(Scalar(0));
      for (int k = 0; k < K; ++k) {
        const Packet column_top = Eigen::internal::ploadu<Packet>(a + k * M + r);
        const Packet column_bottom = Eigen::internal::ploadu<Packet>(a + k * M + r + kP);
        for (int c = 0; c < kC; ++c) {
          const Packet factor = Eigen::internal::pset1<Packet>(b[k * SK + (n + c) * SN]);
          top[c] = Eigen::internal::pmadd(column_top, factor, top[c]);
          bottom[c] = Eigen::internal::pmadd(column_bottom, factor, bottom[c]);
        }
      }
      Eigen::Matrix<Scalar, kR, kC> acc;
      for (int c = 0; c < kC; ++c) {
        Eigen::internal::pstoreu(acc.data() + c * kR, top[c]);
        Eigen::internal::pstoreu(acc.data() + c * kR + kP, bottom[c]);
      }
      store(r, n, acc);
    }
  }
}

}  // namespace detail

template <typename Scalar, typename... Layers>
class Mlp {
  static_assert(std::is_floating_point_v<Scalar>, "Mlp Scalar must be float or double");
  static_assert(sizeof...(Layers) >= 1, "Mlp needs at least one layer");

 public:
  using ScalarType = Scalar;
  // The same architecture in another precision (e.g. Rebind<double> as a reference in tests).
  template <typename NewScalar>
  using Rebind = Mlp<NewScalar, Layers...>;
  using LayerTuple = std::tuple<Layers...>;
  template <int L>
  using Layer = std::tuple_element_t<L, LayerTuple>;

  static constexpr int kLayerCount = static_cast<int>(sizeof...(Layers));
  static constexpr std::array<int, kLayerCount> kLayerInputs{Layers::kInputs...};
  static constexpr std::array<int, kLayerCount> kLayerOutputs{Layers::kOutputs...};
  static constexpr std::array<std::uint32_t, kLayerCount> kLayerActivationCodes{
      Layers::ActivationType::kCode...};
  static constexpr int kInputs = kLayerInputs.front();
  static constexpr int kOutputs = kLayerOutputs.back();
  static constexpr int kParameterCount = (Layers::kParameterCount + ...);
  static constexpr int kMaxWidth = std::max({Layers::kOutputs...});

 private:
  static constexpr bool chained() {
    for (int l = 0; l + 1 < kLayerCount; ++l) {
      if (kLayerOutputs[l] != kLayerInputs[l + 1]) return false;
    }
    return true;
  }
  static_assert(chained(), "Mlp: each layer's In must equal the previous layer's Out");

  static constexpr std::array<int, kLayerCount + 1> parameter_offsets() {
    std::array<int, kLayerCount + 1> offsets{};
    constexpr std::array<int, kLayerCount> counts{Layers::kParameterCount...};
    for (int l = 0; l < kLayerCount; ++l) offsets[l + 1] = offsets[l] + counts[l];
    return offsets;
  }

 public:
  // Offset of layer L's W in parameters(); its b starts at kLayerOffsets[L] + In * Out.
  static constexpr std::array<int, kLayerCount + 1> kLayerOffsets = parameter_offsets();

  using Input = Eigen::Matrix<Scalar, kInputs, 1>;
  using Output = Eigen::Matrix<Scalar, kOutputs, 1>;
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using ParameterMap = Eigen::Map<VectorX, Eigen::Aligned64>;
  using ConstParameterMap = Eigen::Map<const VectorX, Eigen::Aligned64>;
  template <int L>
  using WeightMap = Eigen::Map<Eigen::Matrix<Scalar, Layer<L>::kOutputs, Layer<L>::kInputs>>;
  template <int L>
  using ConstWeightMap =
      Eigen::Map<const Eigen::Matrix<Scalar, Layer<L>::kOutputs, Layer<L>::kInputs>>;
  template <int L>
  using BiasMap = Eigen::Map<Eigen::Matrix<Scalar, Layer<L>::kOutputs, 1>>;
  template <int L>
  using ConstBiasMap = Eigen::Map<const Eigen::Matrix<Scalar, Layer<L>::kOutputs, 1>>;

  // Per-sample activations of a batch of Batch samples, written by forward(X, tape) and read by
  // backward. Large (for the 11-128-128-1 critic, batch 64, double: ~135 KiB): create it once
  // (as a member or with std::make_unique), never as a temporary in a loop. Holds mutable
  // scratch for backward, so one tape must not be used by two threads at once.
  template <int Batch>
  class Tape {
    static_assert(Batch > 0, "Tape batch size must be positive");
    friend class Mlp;

    static constexpr std::array<int, kLayerCount + 2> slot_offsets() {
      std::array<int, kLayerCount + 2> offsets{};
      offsets[1] = kInputs * Batch;
      for (int l = 0; l < kLayerCount; ++l) offsets[l + 2] = offsets[l + 1] + kLayerOutputs[l] * Batch;
      return offsets;
    }
    // Slot 0: normalised input; slot l + 1: output of layer l (after its activation).
    static constexpr std::array<int, kLayerCount + 2> kSlotOffsets = slot_offsets();
    static constexpr int kValueCount = kSlotOffsets.back() + kOutputs * Batch;

   public:
    static constexpr int kBatch = Batch;
    using OutputBatch = Eigen::Matrix<Scalar, kOutputs, Batch>;

    // Scaled network outputs (kOutputs x Batch) of the last forward pass.
    [[nodiscard]] Eigen::Map<const OutputBatch> output() const noexcept {
      return Eigen::Map<const OutputBatch>(values_.data() + kSlotOffsets.back());
    }
    // Normalised inputs (kInputs x Batch) of the last forward pass.
    [[nodiscard]] Eigen::Map<const Eigen::Matrix<Scalar, kInputs, Batch>> normalized_input() const noexcept {
      return Eigen::Map<const Eigen::Matrix<Scalar, kInputs, Batch>>(values_.data());
    }
    // Output of layer L after its activation, before output scaling (Out_L x Batch).
    template <int L>
    [[nodiscard]] Eigen::Map<const Eigen::Matrix<Scalar, Layer<L>::kOutputs, Batch>> layer_output() const noexcept {
      return Eigen::Map<const Eigen::Matrix<Scalar, Layer<L>::kOutputs, Batch>>(values_.data() +
                                                                               kSlotOffsets[L + 1]);
    }

   private:
    template <int Rows>
    Eigen::Map<Eigen::Matrix<Scalar, Rows, Batch>> slot(int index) noexcept {
      return Eigen::Map<Eigen::Matrix<Scalar, Rows, Batch>>(values_.data() + kSlotOffsets[index]);
    }
    template <int Rows>
    Eigen::Map<const Eigen::Matrix<Scalar, Rows, Batch>> slot(int index) const noexcept {
      return Eigen::Map<const Eigen::Matrix<Scalar, Rows, Batch>>(values_.data() + kSlotOffsets[index]);
    }
    template <int Rows>
    Eigen::Map<Eigen::Matrix<Scalar, Rows, Batch>> delta(int which) const noexcept {
      return Eigen::Map<Eigen::Matrix<Scalar, Rows, Batch>>(delta_.data() + which * kMaxWidth * Batch);
    }

    alignas(64) std::array<Scalar, kValueCount> values_{};
    alignas(64) mutable std::array<Scalar, 2 * kMaxWidth * Batch> delta_{};
  };

  // Parameters are zero, input_offset 0, input_scale 1, output_scale 1: call initialize().
  Mlp() noexcept {
    parameters_.fill(Scalar(0));
    input_offset_.setZero();
    input_scale_.setOnes();
    output_scale_.setOnes();
  }

  // All trainable parameters (kParameterCount), layout above.
  [[nodiscard]] ParameterMap parameters() noexcept { return ParameterMap(parameters_.data(), kParameterCount); }
  [[nodiscard]] ConstParameterMap parameters() const noexcept {
    return ConstParameterMap(parameters_.data(), kParameterCount);
  }
  [[nodiscard]] Scalar* parameter_data() noexcept { return parameters_.data(); }
  [[nodiscard]] const Scalar* parameter_data() const noexcept { return parameters_.data(); }

  template <int L>
  [[nodiscard]] WeightMap<L> weights() noexcept {
    return WeightMap<L>(parameters_.data() + kLayerOffsets[L]);
  }
  template <int L>
  [[nodiscard]] ConstWeightMap<L> weights() const noexcept {
    return ConstWeightMap<L>(parameters_.data() + kLayerOffsets[L]);
  }
  template <int L>
  [[nodiscard]] BiasMap<L> bias() noexcept {
    return BiasMap<L>(parameters_.data() + kLayerOffsets[L] + Layer<L>::kWeightCount);
  }
  template <int L>
  [[nodiscard]] ConstBiasMap<L> bias() const noexcept {
    return ConstBiasMap<L>(parameters_.data() + kLayerOffsets[L] + Layer<L>::kWeightCount);
  }

  [[nodiscard]] Input& input_offset() noexcept { return input_offset_; }
  [[nodiscard]] const Input& input_offset() const noexcept { return input_offset_; }
  [[nodiscard]] Input& input_scale() noexcept { return input_scale_; }
  [[nodiscard]] const Input& input_scale() const noexcept { return input_scale_; }
  [[nodiscard]] Output& output_scale() noexcept { return output_scale_; }
  [[nodiscard]] const Output& output_scale() const noexcept { return output_scale_; }

  // Seeded initialisation of all weights; biases 0. Leaves the affine stages alone.
  void initialize(std::uint64_t seed, Initialization scheme = Initialization::He) noexcept {
    detail::SplitMix64 rng(seed);
    initialize_layers(rng, scheme, std::make_integer_sequence<int, kLayerCount>{});
  }

  // One sample: y = output_scale .* net((x - input_offset) .* input_scale).
  [[nodiscard]] Output forward(const Input& x) const noexcept {
    const Input normalized = (x - input_offset_).cwiseProduct(input_scale_);
    return forward_layer<0>(normalized);
  }

  // A batch (one sample per column), keeping every layer's activations in the tape for backward.
  // X: any Eigen expression of size kInputs x Batch.
  template <int Batch, typename Derived>
  void forward(const Eigen::MatrixBase<Derived>& x, Tape<Batch>& tape) const noexcept {
    static_assert(Derived::RowsAtCompileTime == kInputs && Derived::ColsAtCompileTime == Batch,
                  "Mlp::forward: the input batch must be kInputs x Batch");
    auto normalized = tape.template slot<kInputs>(0);
    if constexpr (narrow_layer<0>()) {
      // The first layer's per-sample kernel normalises each raw column as it reads it (a
      // separate pass over the kInputs x Batch input does not vectorize for odd kInputs).
      const auto& raw = x.derived();
      narrow_forward<0>(
          [&](int j) {
            const Input a = (raw.col(j) - input_offset_).cwiseProduct(input_scale_);
            normalized.col(j) = a;
            return a;
          },
          tape);
      forward_batch_after<0>(tape);
    } else {
      normalized.noalias() =
          ((x.derived().colwise() - input_offset_).array().colwise() * input_scale_.array()).matrix();
      forward_batch_layer<0>(tape);
    }
    auto out = tape.template slot<kOutputs>(kLayerCount + 1);
    out.noalias() = (tape.template slot<kOutputs>(kLayerCount).array().colwise() * output_scale_.array()).matrix();
  }

  // Backpropagates dLoss/dy (kOutputs x Batch, w.r.t. the SCALED outputs of the tape's forward
  // pass) and writes:
  //   parameter_gradient (size kParameterCount, same layout as parameters()): dLoss/dparameters
  //     summed over the batch (overwritten, not accumulated);
  //   *input_gradient (if not null): dLoss/dx w.r.t. the RAW inputs, per sample.
  // parameter_gradient is any contiguous writable Eigen vector (Map, Map<..., Aligned64>, VectorX).
  template <int Batch, typename GradDerived, typename ParameterGradient>
  void backward(const Tape<Batch>& tape, const Eigen::MatrixBase<GradDerived>& output_gradient,
                ParameterGradient&& parameter_gradient,
                std::type_identity_t<Eigen::Matrix<Scalar, kInputs, Batch>>* input_gradient) const noexcept {
    static_assert(GradDerived::RowsAtCompileTime == kOutputs && GradDerived::ColsAtCompileTime == Batch,
                  "Mlp::backward: the output gradient must be kOutputs x Batch");
    eigen_assert(parameter_gradient.size() == kParameterCount && parameter_gradient.innerStride() == 1);
    Scalar* gradient = parameter_gradient.data();
    constexpr int kLast = kLayerCount - 1;
    auto delta = tape.template delta<Layer<kLast>::kOutputs>(kLast % 2);
    delta.noalias() = (output_gradient.derived().array().colwise() * output_scale_.array()).matrix();
    backward_layer<kLast, true, 0, kInputs>(tape, gradient, input_gradient);
  }

  // dLoss/dx w.r.t. the raw inputs First .. First + Rows - 1 only, per sample, without the
  // parameter gradient (about a third of backward's work saved): e.g. dQ/da of a critic whose
  // input is [s; a], for the deterministic policy gradient. output_gradient as in backward.
  template <int First, int Rows, int Batch, typename GradDerived>
  void backward_inputs(const Tape<Batch>& tape, const Eigen::MatrixBase<GradDerived>& output_gradient,
                       Eigen::Matrix<Scalar, Rows, Batch>& input_gradient) const noexcept {
    static_assert(First >= 0 && Rows > 0 && First + Rows <= kInputs, "Mlp::backward_inputs: rows out of range");
    static_assert(GradDerived::RowsAtCompileTime == kOutputs && GradDerived::ColsAtCompileTime == Batch,
                  "Mlp::backward_inputs: the output gradient must be kOutputs x Batch");
    constexpr int kLast = kLayerCount - 1;
    auto delta = tape.template delta<Layer<kLast>::kOutputs>(kLast % 2);
    delta.noalias() = (output_gradient.derived().array().colwise() * output_scale_.array()).matrix();
    backward_layer<kLast, false, First, Rows>(tape, nullptr, &input_gradient);
  }

  friend bool operator==(const Mlp& a, const Mlp& b) noexcept {
    return a.parameters_ == b.parameters_ && a.input_offset_ == b.input_offset_ &&
           a.input_scale_ == b.input_scale_ && a.output_scale_ == b.output_scale_;
  }

 private:
  template <int L, typename Rng>
  void initialize_layer(Rng& rng, Initialization scheme) noexcept {
    using LayerL = Layer<L>;
    const bool he = scheme == Initialization::He ||
                    (scheme == Initialization::PerActivation &&
                     std::is_same_v<typename LayerL::ActivationType, ReLU>);
    Scalar* w = parameters_.data() + kLayerOffsets[L];
    const double in = LayerL::kInputs;
    const double out = LayerL::kOutputs;
    const double he_std = std::sqrt(2.0 / in);
    const double xavier_limit = std::sqrt(6.0 / (in + out));
    for (int i = 0; i < LayerL::kWeightCount; ++i) {
      w[i] = static_cast<Scalar>(he ? he_std * rng.normal() : xavier_limit * (2.0 * rng.uniform() - 1.0));
    }
    std::fill(w + LayerL::kWeightCount, w + LayerL::kParameterCount, Scalar(0));
  }
  template <typename Rng, int... L>
  void initialize_layers(Rng& rng, Initialization scheme, std::integer_sequence<int, L...>) noexcept {
    (initialize_layer<L>(rng, scheme), ...);
  }

  // Layers with at most this many inputs (the first layers of the actor and the critic: 10 and
  // 11) run their batch products sample by sample with register-resident accumulators instead of
  // Eigen's blocked GEMM, which packs both operands on every call: measured 3x faster for the
  // forward product and 2.4x for the weight gradient at 128 x 10 x 64 (docs/nn.md); wider
  // layers (128 x 128) go through the GEMM, which is faster there.
  static constexpr int kNarrowInputs = 32;

  // True where Eigen has no SIMD packets for Scalar (a Cortex-M's FPU, or EIGEN_DONT_VECTORIZE):
  // each accumulator of the kernels below is then one scalar register, and the blocks sized for
  // vector registers would spill to the stack, a load and a store around every multiply-add
  // (measured on the Cortex-M7: 6.4 instructions per multiply-add in a DDPG update,
  // docs/embedded.md). Those builds size the blocks in bytes of scalar registers instead: 16 per
  // sample in the forward (4 floats, 8 accumulation chains with two samples per block, enough
  // to cover the FPU's multiply-add latency), 8 per input in the weight gradient; of the sizes
  // tried (8 to 64 bytes) the fewest instructions per DDPG update on the Cortex-M7 (1.82 M at
  // batch 64 against 4.41 M with the vector sizes; the FPv5 has 32 single-precision registers).
  static constexpr bool kScalarKernels = Eigen::internal::packet_traits<Scalar>::size == 1;

  // Rows of layer L computed per pass of the single-sample kernels: up to 512 bytes of outputs
  // (8 AVX-512 registers; 16 bytes of scalar registers without SIMD, kScalarKernels) stay in
  // registers while all kIn inputs are added in, instead of going through memory once per input;
  // 0 when the width does not split into such chunks.
  template <int L>
  static constexpr int chunk_rows() {
    constexpr int kOut = Layer<L>::kOutputs;
    constexpr int kMaxRows = (kScalarKernels ? 16 : 512) / static_cast<int>(sizeof(Scalar));
    if constexpr (kOut <= kMaxRows) {
      return kOut;
    } else {
      return kOut % kMaxRows == 0 ? kMaxRows : 0;
    }
  }

  // Rows r .. r + Rows - 1 of z = W a + b for the N samples in the columns of a (N = 1: the
  // single-sample forward), accumulated column by column of W. Each chunk of W that is loaded
  // feeds N products: the batch forward takes samples in pairs (kBlockSamples), which halves the
  // loads per FMA and keeps two independent accumulation chains in flight.
  template <int L, int Rows, int N = 1, typename InBlock>
  RLMPC_FLATTEN Eigen::Matrix<Scalar, Rows, N> affine_rows(const InBlock& a, int r) const noexcept {
    constexpr int kIn = Layer<L>::kInputs;
    constexpr int kOut = Layer<L>::kOutputs;
    using Chunk = Eigen::Map<const Eigen::Matrix<Scalar, Rows, 1>>;
    const Scalar* w = parameters_.data() + kLayerOffsets[L];
    Eigen::Matrix<Scalar, Rows, N> acc;
    for (int s = 0; s < N; ++s) acc.col(s) = Chunk(w + kIn * kOut + r);
    for (int j = 0; j < kIn; ++j) {
      for (int s = 0; s < N; ++s) acc.col(s) += Chunk(w + j * kOut + r) * a(j, s);
    }
    return acc;
  }

  // z = W a + b for one sample, written to vectorize along the output dimension.
  template <int L, typename InVec>
  Eigen::Matrix<Scalar, Layer<L>::kOutputs, 1> affine(const InVec& a) const noexcept {
    constexpr int kIn = Layer<L>::kInputs;
    constexpr int kOut = Layer<L>::kOutputs;
    constexpr int kRows = chunk_rows<L>();
    Eigen::Matrix<Scalar, kOut, 1> z;
    const Scalar* w = parameters_.data() + kLayerOffsets[L];
    if constexpr (kOut == 1) {
      // A single output row is contiguous: a vectorized dot product (tree-reduced).
      z(0) = Eigen::Map<const Eigen::Matrix<Scalar, kIn, 1>>(w).dot(a) + w[kIn];
    } else if constexpr (kRows > 0) {
      for (int r = 0; r < kOut; r += kRows) z.template segment<kRows>(r) = affine_rows<L, kRows>(a, r);
    } else {
      // Column by column: kOut-wide FMAs.
      z = Eigen::Map<const Eigen::Matrix<Scalar, kOut, 1>>(w + kIn * kOut);
      for (int j = 0; j < kIn; ++j) z += Eigen::Map<const Eigen::Matrix<Scalar, kOut, 1>>(w + j * kOut) * a(j);
    }
    return z;
  }

  // The pre-activations of the single output of layer L + 1 (the last layer) for the N samples
  // in the columns of a, the inputs of hidden layer L: each chunk of rows is computed, activated
  // and multiplied into the last layer's weight row while it is in registers. With a Scalar*
  // `hidden`, the hidden activations are also stored there (kOut values per sample, one sample
  // after the other): the batch forward keeps them for backward. The single-sample forward
  // passes nullptr, so that the stores are compiled out (and the result is a plain std::array,
  // returned in registers, as a 1 x 1 Eigen matrix would not be).
  template <int L, int N = 1, typename InBlock, typename HiddenOut = std::nullptr_t>
  RLMPC_FLATTEN std::array<Scalar, N> hidden_to_single_output(const InBlock& a, HiddenOut hidden = nullptr) const noexcept {
    constexpr int kOut = Layer<L>::kOutputs;
    constexpr int kRows = chunk_rows<L>();
    const Scalar* v = parameters_.data() + kLayerOffsets[L + 1];  // 1 x kOut, then the bias
    const Eigen::Map<const Eigen::Matrix<Scalar, kOut, 1>> v_row(v);
    std::array<Scalar, N> y;
    y.fill(v[kOut]);
    for (int r = 0; r < kOut; r += kRows) {
      Eigen::Matrix<Scalar, kRows, N> h = affine_rows<L, kRows, N>(a, r);
      detail::activate_in_registers<typename Layer<L>::ActivationType>(h);
      for (int s = 0; s < N; ++s) {
        if constexpr (!std::is_null_pointer_v<HiddenOut>) {
          Eigen::Map<Eigen::Matrix<Scalar, kRows, 1>>(hidden + s * kOut + r) = h.col(s);
        }
        y[s] += h.col(s).cwiseProduct(v_row.template segment<kRows>(r)).sum();
      }
    }
    return y;
  }

  // True if layer L is the hidden layer before a single-output last layer that fits the
  // chunked kernel (the NNMPC's and the actor's 10-128-1): hidden_to_single_output applies.
  template <int L>
  static constexpr bool feeds_single_output() {
    if constexpr (L + 2 == kLayerCount) {
      return Layer<L + 1>::kOutputs == 1 && chunk_rows<L>() > 0;
    } else {
      return false;
    }
  }

  template <int L, typename InVec>
  Output forward_layer(const InVec& a) const noexcept {
    if constexpr (feeds_single_output<L>()) {
      // A hidden layer followed by a single-output last layer (the NNMPC and the actor).
      Output y;
      y(0) = hidden_to_single_output<L>(a)[0];
      detail::apply_activation<typename Layer<L + 1>::ActivationType>(y.data(), 1);
      return y.cwiseProduct(output_scale_);
    } else {
      auto z = affine<L>(a);
      detail::apply_activation<typename Layer<L>::ActivationType>(z.data(), Layer<L>::kOutputs);
      if constexpr (L + 1 == kLayerCount) {
        return z.cwiseProduct(output_scale_);
      } else {
        return forward_layer<L + 1>(z);
      }
    }
  }

  // True if the batch forward of layer L runs sample by sample (narrow_forward).
  template <int L>
  static constexpr bool narrow_layer() {
    return Layer<L>::kInputs <= kNarrowInputs && chunk_rows<L>() > 0;
  }

  template <int L, int Batch>
  void forward_batch_layer(Tape<Batch>& tape) const noexcept {
    using LayerL = Layer<L>;
    if constexpr (narrow_layer<L>()) {
      const auto in = tape.template slot<LayerL::kInputs>(L);
      narrow_forward<L>([&](int j) { return Eigen::Matrix<Scalar, LayerL::kInputs, 1>(in.col(j)); }, tape);
    } else {
      auto out = tape.template slot<LayerL::kOutputs>(L + 1);
      const auto in = tape.template slot<LayerL::kInputs>(L);
      if constexpr (LayerL::kOutputs == 1) {
        // A single output after a wide layer (the two-hidden-layer critic): one vectorized dot
        // product per sample (affine), instead of Eigen's matrix-vector product for this shape.
        for (int j = 0; j < Batch; ++j) out.col(j) = affine<L>(in.col(j));
      } else if constexpr (detail::fits_register_blocks<Scalar, LayerL::kOutputs, Batch>()) {
        // W in through the register-blocked product, the bias and the activation applied to
        // each block while it is in registers (one pass over the output instead of three).
        constexpr int kR = detail::kProductRows<Scalar>;
        constexpr int kC = detail::kProductCols<Scalar>;
        const auto b = bias<L>();
        detail::register_blocked_product<Scalar, LayerL::kOutputs, Batch, LayerL::kInputs, 1, LayerL::kInputs>(
            parameters_.data() + kLayerOffsets[L], in.data(), [&](int r, int n, Eigen::Matrix<Scalar, kR, kC>& z) {
              z.colwise() += b.template segment<kR>(r);
              detail::activate_in_registers<typename LayerL::ActivationType>(z);
              out.template block<kR, kC>(r, n) = z;
            });
      } else {
        out.noalias() = weights<L>() * in;
        out.colwise() += bias<L>();
        detail::apply_activation<typename LayerL::ActivationType>(out.data(), LayerL::kOutputs * Batch);
      }
      if constexpr (LayerL::kOutputs == 1) {
        detail::apply_activation<typename LayerL::ActivationType>(out.data(), Batch);
      }
    }
    forward_batch_after<L>(tape);
  }

  // The layers after layer L, or after L + 1 when narrow_forward computed that one too.
  template <int L, int Batch>
  void forward_batch_after(Tape<Batch>& tape) const noexcept {
    constexpr int kNext = narrow_layer<L>() && feeds_single_output<L>() ? L + 2 : L + 1;
    if constexpr (kNext < kLayerCount) forward_batch_layer<kNext>(tape);
  }

  // Samples per block of the batch forward's narrow kernel (affine_rows).
  static constexpr int kBlockSamples = 2;

  // The batch forward of narrow layer L, in blocks of kBlockSamples samples with the
  // single-sample kernels: bias, products and activation in registers, one store per output.
  // input(j) returns sample j's input column. When a single-output last layer follows, its
  // output is computed in the same pass while the hidden values are in registers (instead of a
  // 1 x kOut x Batch product that reads them back) and written to its tape slot (activated,
  // before output scaling).
  template <int L, int Batch, typename InputColumn>
  RLMPC_FLATTEN void narrow_forward(const InputColumn& input, Tape<Batch>& tape) const noexcept {
    constexpr int kFullBlocks = Batch / kBlockSamples * kBlockSamples;
    int j = 0;
    for (; j < kFullBlocks; j += kBlockSamples) narrow_forward_block<L, kBlockSamples>(input, tape, j);
    if constexpr (kFullBlocks < Batch) {
      for (; j < Batch; ++j) narrow_forward_block<L, 1>(input, tape, j);
    }
    if constexpr (feeds_single_output<L>()) {
      // The output layer's activation over the whole row at once (vectorized; per sample, the
      // rational tanh ran as scalar code).
      detail::apply_activation<typename Layer<L + 1>::ActivationType>(tape.template slot<1>(L + 2).data(), Batch);
    }
  }

  // Samples j .. j + N - 1 of narrow_forward.
  template <int L, int N, int Batch, typename InputColumn>
  RLMPC_FLATTEN void narrow_forward_block(const InputColumn& input, Tape<Batch>& tape, int j) const noexcept {
    constexpr int kOut = Layer<L>::kOutputs;
    constexpr int kRows = chunk_rows<L>();
    Eigen::Matrix<Scalar, Layer<L>::kInputs, N> a;
    for (int s = 0; s < N; ++s) a.col(s) = input(j + s);
    auto out = tape.template slot<kOut>(L + 1);
    if constexpr (feeds_single_output<L>()) {
      const std::array<Scalar, N> z = hidden_to_single_output<L, N>(a, out.col(j).data());
      for (int s = 0; s < N; ++s) tape.template slot<1>(L + 2)(j + s) = z[s];  // activated in narrow_forward
    } else {
      for (int r = 0; r < kOut; r += kRows) {
        Eigen::Matrix<Scalar, kRows, N> h = affine_rows<L, kRows, N>(a, r);
        detail::activate_in_registers<typename Layer<L>::ActivationType>(h);
        out.template block<kRows, N>(r, j) = h;
      }
    }
  }

  // Rows of grad_W per pass of narrow_parameter_gradient: one 64-byte vector register per
  // accumulator column (8 bytes of scalar registers without SIMD: kIn + 1 columns of 2 floats
  // or 1 double), or the whole layer if it is narrower; 0: use the GEMM.
  template <int L>
  static constexpr int narrow_gradient_rows() {
    constexpr int kOut = Layer<L>::kOutputs;
    constexpr int kRegisterRows = (kScalarKernels ? 8 : 64) / static_cast<int>(sizeof(Scalar));
    if constexpr (kOut % kRegisterRows == 0) {
      return kRegisterRows;
    } else {
      return kOut <= kRegisterRows ? kOut : 0;
    }
  }

  // True if layer L's weight gradient runs in narrow_parameter_gradient.
  template <int L>
  static constexpr bool narrow_gradient_layer() {
    return Layer<L>::kInputs <= kNarrowInputs && narrow_gradient_rows<L>() > 0;
  }

  // True for a network of one hidden layer with few inputs and a single output (the actor and
  // the one-hidden-layer critic): the hidden layer's delta v d_j .* f'(h_j) (v the output
  // layer's weight row, d_j the output's delta) is then formed in registers where it is used,
  // chunk by chunk (hidden_delta_rows), never stored.
  static constexpr bool fuses_hidden_delta() {
    if constexpr (kLayerCount == 2) {
      return kOutputs == 1 && narrow_gradient_layer<0>();
    } else {
      return false;
    }
  }

  // Rows r .. r + Rows - 1 of the hidden layer's delta for sample j (fuses_hidden_delta), from
  // the output's delta d_j: the same products as the generic W^T delta .* f'(h).
  template <int Rows, int Batch>
  Eigen::Matrix<Scalar, Rows, 1> hidden_delta_rows(const Tape<Batch>& tape, Scalar output_delta, int j,
                                                   int r) const noexcept {
    const Scalar* v = parameters_.data() + kLayerOffsets[1];
    Eigen::Matrix<Scalar, Rows, 1> d = Eigen::Map<const Eigen::Matrix<Scalar, Rows, 1>>(v + r) * output_delta;
    const auto h = tape.template slot<Layer<0>::kOutputs>(1).col(j).template segment<Rows>(r);
    detail::multiply_derivative_in_registers<typename Layer<0>::ActivationType>(d, h);
    return d;
  }

  // grad_W = delta in^T and grad_b = delta 1 of a layer with few inputs: for each chunk of
  // output rows, the kIn + 1 accumulator columns stay in registers over the whole batch.
  // delta_rows(j, r) returns rows r .. r + kRows - 1 of sample j's delta.
  template <int L, int Batch, typename DeltaRows, typename In, typename GradW, typename GradB>
  RLMPC_FLATTEN static void narrow_parameter_gradient(const DeltaRows& delta_rows, const In& in, GradW& grad_w,
                                                      GradB& grad_b) noexcept {
    constexpr int kIn = Layer<L>::kInputs;
    constexpr int kOut = Layer<L>::kOutputs;
    constexpr int kRows = narrow_gradient_rows<L>();
    for (int r = 0; r < kOut; r += kRows) {
      Eigen::Matrix<Scalar, kRows, kIn + 1> acc = Eigen::Matrix<Scalar, kRows, kIn + 1>::Zero();
      for (int j = 0; j < Batch; ++j) {
        const Eigen::Matrix<Scalar, kRows, 1> d = delta_rows(j, r);
        for (int k = 0; k < kIn; ++k) acc.col(k) += d * in(k, j);
        acc.col(kIn) += d;
      }
      grad_w.template middleRows<kRows>(r) = acc.template leftCols<kIn>();
      grad_b.template segment<kRows>(r) = acc.col(kIn);
    }
  }

  // The hidden layer's part of backward for fuses_hidden_delta() networks, once the output
  // layer is done (its delta in tape.delta(1)): the weight gradient (kParameters) and the input
  // gradient rows First .. First + Rows - 1 (if input_gradient is not null), each from
  // hidden_delta_rows. The input gradient goes sample by sample: kRows x Rows accumulators, one
  // horizontal sum per row and sample.
  template <bool kParameters, int First, int Rows, int Batch>
  RLMPC_FLATTEN void backward_fused_hidden_layer(const Tape<Batch>& tape, Scalar* gradient,
                                                 Eigen::Matrix<Scalar, Rows, Batch>* input_gradient) const noexcept {
    constexpr int kHidden = Layer<0>::kOutputs;
    constexpr int kRows = narrow_gradient_rows<0>();
    const auto output_delta = tape.template delta<1>(1);
    const auto delta_rows = [&](int j, int r) { return hidden_delta_rows<kRows>(tape, output_delta(0, j), j, r); };
    if constexpr (kParameters) {
      Eigen::Map<Eigen::Matrix<Scalar, kHidden, kInputs>> grad_w(gradient);
      Eigen::Map<Eigen::Matrix<Scalar, kHidden, 1>> grad_b(gradient + Layer<0>::kWeightCount);
      narrow_parameter_gradient<0, Batch>(delta_rows, tape.template slot<kInputs>(0), grad_w, grad_b);
    }
    if (input_gradient != nullptr) {
      const auto w = weights<0>().template middleCols<Rows>(First);
      for (int j = 0; j < Batch; ++j) {
        Eigen::Matrix<Scalar, kRows, Rows> acc = Eigen::Matrix<Scalar, kRows, Rows>::Zero();
        for (int r = 0; r < kHidden; r += kRows) {
          const Eigen::Matrix<Scalar, kRows, 1> d = delta_rows(j, r);
          for (int k = 0; k < Rows; ++k) acc.col(k) += w.col(k).template segment<kRows>(r).cwiseProduct(d);
        }
        input_gradient->col(j) =
            acc.colwise().sum().transpose().cwiseProduct(input_scale_.template segment<Rows>(First));
      }
    }
  }

  // On entry tape.delta(L % 2) holds dLoss/d(output of layer L). Writes the parameter gradient
  // of layers L .. 0 (if kParameters) and the raw-input gradient rows First .. First + Rows - 1
  // (if input_gradient is not null).
  template <int L, bool kParameters, int First, int Rows, int Batch>
  void backward_layer(const Tape<Batch>& tape, Scalar* gradient,
                      Eigen::Matrix<Scalar, Rows, Batch>* input_gradient) const noexcept {
    using LayerL = Layer<L>;
    constexpr int kIn = LayerL::kInputs;
    constexpr int kOut = LayerL::kOutputs;
    auto delta = tape.template delta<kOut>(L % 2);
    detail::multiply_activation_derivative<typename LayerL::ActivationType>(
        delta.data(), tape.template slot<kOut>(L + 1).data(), kOut * Batch);
    if constexpr (kParameters) {
      const auto in = tape.template slot<kIn>(L);
      Eigen::Map<Eigen::Matrix<Scalar, kOut, kIn>> grad_w(gradient + kLayerOffsets[L]);
      Eigen::Map<Eigen::Matrix<Scalar, kOut, 1>> grad_b(gradient + kLayerOffsets[L] + LayerL::kWeightCount);
      if constexpr (narrow_gradient_layer<L>()) {
        narrow_parameter_gradient<L, Batch>(
            [&](int j, int r) { return delta.col(j).template segment<narrow_gradient_rows<L>()>(r); }, in, grad_w,
            grad_b);
      } else if constexpr (detail::fits_register_blocks<Scalar, kOut, kIn>()) {
        // grad_W = delta in^T through the register-blocked product: B(j, i) = in(i, j), read
        // in place (no transposed temporary, no packing).
        constexpr int kR = detail::kProductRows<Scalar>;
        constexpr int kC = detail::kProductCols<Scalar>;
        detail::register_blocked_product<Scalar, kOut, kIn, Batch, kIn, 1>(
            delta.data(), in.data(), [&](int r, int n, const Eigen::Matrix<Scalar, kR, kC>& g) {
              grad_w.template block<kR, kC>(r, n) = g;
            });
        grad_b.noalias() = delta.rowwise().sum();
      } else {
        grad_w.noalias() = delta * in.transpose();
        grad_b.noalias() = delta.rowwise().sum();
      }
    }
    if constexpr (L == 1 && fuses_hidden_delta()) {
      backward_fused_hidden_layer<kParameters, First>(tape, gradient, input_gradient);
    } else if constexpr (L > 0) {
      auto previous = tape.template delta<kIn>((L - 1) % 2);
      previous.noalias() = weights<L>().transpose() * delta;
      backward_layer<L - 1, kParameters, First>(tape, gradient, input_gradient);
    } else {
      if (input_gradient != nullptr) {
        // A coefficient-wise product (Rows dot products per sample, Rows = 1 for dQ/da): Eigen's
        // out-of-line matrix-vector kernel, which `*` picks for a 1-row result, draws a false
        // -Waggressive-loop-optimizations error from g++ 12 in train_rlmpc once the wide layers
        // use the register-blocked product (the inlining decisions change).
        input_gradient->noalias() = weights<0>().template middleCols<Rows>(First).transpose().lazyProduct(delta);
        input_gradient->array().colwise() *= input_scale_.template segment<Rows>(First).array();
      }
    }
  }

  alignas(64) std::array<Scalar, kParameterCount> parameters_;
  Input input_offset_;
  Input input_scale_;
  Output output_scale_;
};

// True for any rlmpc::Mlp specialisation.
template <typename T>
struct IsMlp : std::false_type {};
template <typename Scalar, typename... Layers>
struct IsMlp<Mlp<Scalar, Layers...>> : std::true_type {};
template <typename T>
concept MlpNetwork = IsMlp<std::remove_cvref_t<T>>::value;

}  // namespace rlmpc
