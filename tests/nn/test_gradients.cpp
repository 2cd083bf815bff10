// Backward pass against central finite differences, for every activation in hidden and output
// positions, single- and multi-layer networks, float and double, parameter and input gradients.
//
// Loss: L = sum_j c_j . y(x_j) with random c, so dL/dy = c. The reference is a central
// difference of L computed in double (a float network is copied into its double twin), with
// step h = 1e-6 (1 + |p|): truncation ~h^2 and rounding ~1e-16/h, about 1e-10 relative.
// Error measure: max_i |g_i - fd_i| / max(max_i |fd_i|, 1e-12).
// Bounds (observed maxima in brackets): double 5e-9 with exact activations [3e-10]; 5e-7 when
// the rational Tanh is used [5e-8] (backprop uses the exact identity 1 - y^2, which differs from
// the derivative of the approximation by < 1e-7); float 2e-6 [3e-7] (float rounding of sums).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <type_traits>

#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/nn/parameter_transfer.hpp"

namespace rlmpc {
namespace {

template <typename NetT, int BatchT, bool kUsesRationalTanh>
struct Config {
  using Net = NetT;
  static constexpr int kBatch = BatchT;
  static constexpr bool kApproxTanh = kUsesRationalTanh;
};

template <typename S>
using Deep = Mlp<S, Dense<4, 7, ReLU>, Dense<7, 5, Tanh>, Dense<5, 3, Identity>>;
template <typename S>
using TanhNet = Mlp<S, Dense<3, 9, TanhExact>, Dense<9, 1, Tanh>>;
template <typename S>
using Linear = Mlp<S, Dense<5, 2, Identity>>;
template <typename S>
// A hidden layer wider than kNarrowInputs, in register blocks (mlp.hpp register_blocked_product:
// rows a multiple of 2 packets, 40 inputs and batch 8 multiples of the block columns): the float
// config runs both products there, the double one (batch 6) its forward through Eigen's GEMM.
using Wide = Mlp<S, Dense<6, 40, ReLU>, Dense<40, 32, ReLU>, Dense<32, 1, Identity>>;
template <typename S>
using Paper = Mlp<S, Dense<10, 128, ReLU>, Dense<128, 1, Tanh>>;
template <typename S>
using ExactTanhOut = Mlp<S, Dense<4, 8, ReLU>, Dense<8, 2, TanhExact>>;

template <typename C>
class Gradients : public ::testing::Test {};

// Split over several executables (RLMPC_NN_GRADIENT_SET) to keep each one's compile time short.
#if RLMPC_NN_GRADIENT_SET == 1
using Configs = ::testing::Types<Config<Deep<double>, 3, true>, Config<Deep<float>, 3, true>,
                                 Config<Linear<double>, 2, false>, Config<Linear<float>, 2, false>>;
#elif RLMPC_NN_GRADIENT_SET == 2
using Configs = ::testing::Types<Config<TanhNet<double>, 5, true>, Config<TanhNet<float>, 5, true>,
                                 Config<ExactTanhOut<double>, 3, false>, Config<ExactTanhOut<float>, 1, false>>;
#else
using Configs = ::testing::Types<Config<Wide<double>, 6, false>, Config<Wide<float>, 8, false>,
                                 Config<Paper<double>, 4, true>, Config<Paper<float>, 4, true>>;
#endif
TYPED_TEST_SUITE(Gradients, Configs);

template <typename Net>
void randomize(Net& net, std::mt19937& rng) {
  using S = typename Net::ScalarType;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  net.initialize(rng(), Initialization::PerActivation);
  // Non-zero biases and non-trivial affine stages, so every term of the chain rule is exercised.
  for (int i = 0; i < Net::kParameterCount; ++i) net.parameters()(i) += static_cast<S>(0.1 * u(rng));
  for (int i = 0; i < Net::kInputs; ++i) {
    net.input_offset()(i) = static_cast<S>(0.3 * u(rng));
    net.input_scale()(i) = static_cast<S>(0.7 + 0.5 * u(rng));
  }
  for (int i = 0; i < Net::kOutputs; ++i) net.output_scale()(i) = static_cast<S>(2.0 + u(rng));
}

template <typename NetD, int Batch>
double loss(const NetD& net, const Eigen::Matrix<double, NetD::kInputs, Batch>& x,
            const Eigen::Matrix<double, NetD::kOutputs, Batch>& c) {
  double l = 0;
  for (int j = 0; j < Batch; ++j) l += c.col(j).dot(net.forward(x.col(j)));
  return l;
}

double relative_error(const Eigen::VectorXd& analytic, const Eigen::VectorXd& reference) {
  const double scale = std::max(reference.cwiseAbs().maxCoeff(), 1e-12);
  return (analytic - reference).cwiseAbs().maxCoeff() / scale;
}

TYPED_TEST(Gradients, MatchCentralFiniteDifferences) {
  using Net = typename TypeParam::Net;
  using S = typename Net::ScalarType;
  using NetD = typename Net::template Rebind<double>;
  constexpr int kBatch = TypeParam::kBatch;
  const double tolerance = std::is_same_v<S, float> ? 2e-6 : (TypeParam::kApproxTanh ? 5e-7 : 5e-9);

  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 3; ++trial) {
    auto net = std::make_unique<Net>();
    randomize(*net, rng);
    Eigen::Matrix<S, Net::kInputs, kBatch> x;
    Eigen::Matrix<S, Net::kOutputs, kBatch> c;
    for (int i = 0; i < x.size(); ++i) x(i) = static_cast<S>(1.5 * u(rng));
    for (int i = 0; i < c.size(); ++i) c(i) = static_cast<S>(u(rng));

    auto tape = std::make_unique<typename Net::template Tape<kBatch>>();
    net->forward(x, *tape);
    Eigen::Matrix<S, Eigen::Dynamic, 1> grad(Net::kParameterCount);
    Eigen::Matrix<S, Net::kInputs, kBatch> input_grad;
    net->backward(*tape, c, grad, &input_grad);

    // Double twin holding exactly the same (possibly float-rounded) values.
    auto ref = std::make_unique<NetD>();
    copy_parameters(*ref, *net);
    const Eigen::Matrix<double, Net::kInputs, kBatch> xd = x.template cast<double>();
    const Eigen::Matrix<double, Net::kOutputs, kBatch> cd = c.template cast<double>();

    Eigen::VectorXd fd(Net::kParameterCount);
    for (int i = 0; i < Net::kParameterCount; ++i) {
      const double p = ref->parameters()(i);
      const double h = 1e-6 * (1.0 + std::abs(p));
      ref->parameters()(i) = p + h;
      const double lp = loss<NetD, kBatch>(*ref, xd, cd);
      ref->parameters()(i) = p - h;
      const double lm = loss<NetD, kBatch>(*ref, xd, cd);
      ref->parameters()(i) = p;
      fd(i) = (lp - lm) / (2 * h);
    }
    EXPECT_LT(relative_error(grad.template cast<double>(), fd), tolerance) << "trial " << trial;

    Eigen::Matrix<double, Net::kInputs, kBatch> fd_input;
    for (int i = 0; i < xd.size(); ++i) {
      Eigen::Matrix<double, Net::kInputs, kBatch> xp = xd;
      Eigen::Matrix<double, Net::kInputs, kBatch> xm = xd;
      const double h = 1e-6 * (1.0 + std::abs(xd(i)));
      xp(i) += h;
      xm(i) -= h;
      fd_input(i) = (loss<NetD, kBatch>(*ref, xp, cd) - loss<NetD, kBatch>(*ref, xm, cd)) / (2 * h);
    }
    const Eigen::Map<const Eigen::VectorXd> fd_in_flat(fd_input.data(), fd_input.size());
    const Eigen::Matrix<double, Net::kInputs, kBatch> ig = input_grad.template cast<double>();
    const Eigen::Map<const Eigen::VectorXd> ig_flat(ig.data(), ig.size());
    EXPECT_LT(relative_error(ig_flat, fd_in_flat), tolerance) << "trial " << trial;
  }
}

TYPED_TEST(Gradients, BatchForwardMatchesSingleSampleForward) {
  using Net = typename TypeParam::Net;
  using S = typename Net::ScalarType;
  constexpr int kBatch = TypeParam::kBatch;
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto net = std::make_unique<Net>();
  randomize(*net, rng);
  Eigen::Matrix<S, Net::kInputs, kBatch> x;
  for (int i = 0; i < x.size(); ++i) x(i) = static_cast<S>(2 * u(rng));
  auto tape = std::make_unique<typename Net::template Tape<kBatch>>();
  net->forward(x, *tape);
  // Same math, different summation order (GEMM vs column updates): a few ulp of the output scale.
  const double tol = std::is_same_v<S, float> ? 1e-5 : 1e-13;
  for (int j = 0; j < kBatch; ++j) {
    const typename Net::Output y = net->forward(typename Net::Input(x.col(j)));
    for (int k = 0; k < Net::kOutputs; ++k) {
      EXPECT_NEAR(tape->output()(k, j), y(k), tol * (1 + std::abs(y(k))));
    }
  }
}

// backward_inputs (a block of input rows, no parameter gradient) gives the same rows as
// backward's full input gradient, and backward gives the same parameter gradient with or
// without the input gradient: on shapes that take the fused one-hidden-layer kernels (Paper,
// TanhNet in float) and on shapes that do not.
TYPED_TEST(Gradients, InputRowsAndParameterGradientAgreeAcrossEntryPoints) {
  using Net = typename TypeParam::Net;
  using S = typename Net::ScalarType;
  constexpr int kBatch = TypeParam::kBatch;
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto net = std::make_unique<Net>();
  randomize(*net, rng);
  Eigen::Matrix<S, Net::kInputs, kBatch> x;
  Eigen::Matrix<S, Net::kOutputs, kBatch> c;
  for (int i = 0; i < x.size(); ++i) x(i) = static_cast<S>(1.5 * u(rng));
  for (int i = 0; i < c.size(); ++i) c(i) = static_cast<S>(u(rng));
  auto tape = std::make_unique<typename Net::template Tape<kBatch>>();
  net->forward(x, *tape);
  Eigen::Matrix<S, Eigen::Dynamic, 1> with_inputs(Net::kParameterCount);
  Eigen::Matrix<S, Eigen::Dynamic, 1> without_inputs(Net::kParameterCount);
  Eigen::Matrix<S, Net::kInputs, kBatch> input_grad;
  net->backward(*tape, c, with_inputs, &input_grad);
  net->backward(*tape, c, without_inputs, static_cast<Eigen::Matrix<S, Net::kInputs, kBatch>*>(nullptr));
  // Same products; the compiler may contract a * b + c into an FMA differently at the two call
  // sites, so equal to a few ulp rather than bit for bit.
  const double tol = std::is_same_v<S, float> ? 1e-6 : 1e-14;
  EXPECT_LE((with_inputs - without_inputs).cwiseAbs().maxCoeff(), tol * with_inputs.cwiseAbs().maxCoeff());

  constexpr int kFirst = Net::kInputs / 2;
  constexpr int kRows = Net::kInputs - kFirst;
  Eigen::Matrix<S, kRows, kBatch> rows;
  net->template backward_inputs<kFirst, kRows>(*tape, c, rows);
  // Same products, possibly summed in another order (per-sample sums vs a GEMM).
  const double scale = input_grad.cwiseAbs().maxCoeff();
  for (int j = 0; j < kBatch; ++j) {
    for (int k = 0; k < kRows; ++k) {
      EXPECT_NEAR(rows(k, j), input_grad(kFirst + k, j), tol * scale) << "row " << kFirst + k << " sample " << j;
    }
  }
  Eigen::Matrix<S, 1, kBatch> last_row;
  net->template backward_inputs<Net::kInputs - 1, 1>(*tape, c, last_row);
  for (int j = 0; j < kBatch; ++j) {
    EXPECT_NEAR(last_row(0, j), input_grad(Net::kInputs - 1, j), tol * scale) << "sample " << j;
  }
}

#if RLMPC_NN_GRADIENT_SET == 1
// A NaN anywhere in a hidden layer reaches the output of both forward paths (ReLU propagates
// NaN), so the policies' finiteness check on the output sees it.
TEST(Gradients, NanHiddenWeightReachesTheOutput) {
  using Net = Paper<float>;
  auto net = std::make_unique<Net>();
  net->initialize(5);
  Net::Input x = Net::Input::Constant(0.3f);
  ASSERT_TRUE(net->forward(x).allFinite());
  net->weights<0>()(17, 3) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(std::isnan(net->forward(x)(0)));
  auto tape = std::make_unique<Net::Tape<2>>();
  net->forward(Eigen::Matrix<float, 10, 2>::Constant(0.3f), *tape);
  EXPECT_TRUE(std::isnan(tape->output()(0, 0)) && std::isnan(tape->output()(0, 1)));
}

TEST(Gradients, NoInputGradientRequestedGivesSameParameterGradient) {
  using Net = Deep<double>;
  std::mt19937 rng(7);
  Net net;
  randomize(net, rng);
  Eigen::Matrix<double, 4, 2> x = Eigen::Matrix<double, 4, 2>::Random();
  Eigen::Matrix<double, 3, 2> c = Eigen::Matrix<double, 3, 2>::Random();
  Net::Tape<2> tape;
  net.forward(x, tape);
  Eigen::VectorXd g1(Net::kParameterCount);
  Eigen::VectorXd g2(Net::kParameterCount);
  Eigen::Matrix<double, 4, 2> ig;
  net.backward(tape, c, g1, &ig);
  net.backward(tape, c, g2, nullptr);
  EXPECT_EQ(g1, g2);
}
#endif

}  // namespace
}  // namespace rlmpc
