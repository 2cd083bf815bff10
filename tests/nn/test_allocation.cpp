// Hot paths of the nn module allocate nothing: single and batch forward, backward, Adam and SGD
// steps, clipping and soft update. Every call of the C allocator is counted (tests/support/
// allocation_counter.hpp), so an Eigen temporary on the heap is caught as well as any `new`.
#include "support/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>

#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/nn/optimizer.hpp"
#include "rlmpc/nn/parameter_transfer.hpp"

namespace rlmpc {
namespace {

template <typename Net, int Batch>
void check_no_allocation() {
  using S = typename Net::ScalarType;
  auto net = std::make_unique<Net>();
  auto target = std::make_unique<Net>();
  net->initialize(1);
  target->initialize(2);
  auto tape = std::make_unique<typename Net::template Tape<Batch>>();
  auto x = std::make_unique<Eigen::Matrix<S, Net::kInputs, Batch>>();
  x->setRandom();
  auto dy = std::make_unique<Eigen::Matrix<S, Net::kOutputs, Batch>>();
  dy->setOnes();
  auto dx = std::make_unique<Eigen::Matrix<S, Net::kInputs, Batch>>();
  auto gradient = std::make_unique<std::array<S, Net::kParameterCount>>();
  auto adam = std::make_unique<Adam<S, Net::kParameterCount>>();
  auto sgd = std::make_unique<Sgd<S, Net::kParameterCount>>(SgdSettings<S>{S(0.01), S(0.9)});
  const typename Net::Input sample = Net::Input::Random();
  typename Net::Output y;
  {
    test::ScopedNoAllocation guard;
    y = net->forward(sample);
    net->forward(*x, *tape);
    Eigen::Map<Eigen::Matrix<S, Eigen::Dynamic, 1>> g(gradient->data(), Net::kParameterCount);
    net->backward(*tape, *dy, g, dx.get());
    net->backward(*tape, *dy, net->parameters(), nullptr);  // an aligned Map works too
    clip_gradient_norm(g, S(1));
    adam->step(net->parameters(), g);
    sgd->step(net->parameters(), g);
    soft_update(*target, *net, S(0.005));
    copy_parameters(*target, *net);
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_TRUE(std::isfinite(y(0)));
}

TEST(NnAllocation, PaperNetworkFloat) { check_no_allocation<Mlp<float, Dense<10, 128, ReLU>, Dense<128, 1, Tanh>>, 64>(); }
TEST(NnAllocation, PaperNetworkDouble) { check_no_allocation<Mlp<double, Dense<10, 128, ReLU>, Dense<128, 1, Tanh>>, 64>(); }
TEST(NnAllocation, CriticFloat) {
  check_no_allocation<Mlp<float, Dense<11, 128, ReLU>, Dense<128, 128, ReLU>, Dense<128, 1, Identity>>, 64>();
}
TEST(NnAllocation, CriticDouble) {
  check_no_allocation<Mlp<double, Dense<11, 128, ReLU>, Dense<128, 128, ReLU>, Dense<128, 1, Identity>>, 64>();
}

}  // namespace
}  // namespace rlmpc
