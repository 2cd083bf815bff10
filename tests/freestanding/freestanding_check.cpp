// The library in its freestanding configuration (core/error.hpp): compiled with -fno-exceptions
// -fno-rtti (tests/freestanding/CMakeLists.txt). What it shows:
//   no argument   a float MPC and a float network are constructed and run a 200-step closed
//                 loop, every step Ok, and no heap allocation happens, in construction or in
//                 the steps: the program's references to malloc, calloc, realloc and operator
//                 new are routed through the counting wrappers below (the linker's --wrap); an
//                 allocation ends the run. One deliberate malloc before construction proves the
//                 wrappers live (the count must see it).
//   "bad-mpc"     an Mpc constructed with R = -1: the validation that throws in the hosted build
//                 calls rlmpc_error_handler instead, with the exception type, file and line;
//   "bad-network" check_parameters on an Mlp with a NaN weight (the same, from nn/).
// The ctest entries check each mode's output (PASS_REGULAR_EXPRESSION).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>

#include <Eigen/Core>

#include <rlmpc/model/lti_model.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/nn/mlp.hpp>
#include <rlmpc/nn/parameter_check.hpp>

// The application's handler: what a board would do (0 V, report, stop), here print and exit.
void rlmpc_error_handler(const rlmpc::ErrorInfo& error) noexcept {
  std::printf("rlmpc_error_handler: %s at %s:%d in %s: %s\n", error.type, error.file, error.line, error.function,
              error.detail != nullptr ? error.detail : error.message);
  std::fflush(stdout);
  std::_Exit(3);
}

#if RLMPC_FREESTANDING_COUNT_HEAP
// The linker sends the program's own calls here (--wrap=malloc etc.); __real_* is the C
// library's. After construction (g_steps_running) any allocation is a failure of the check.
namespace {
int g_allocations = 0;
const char* g_forbidden = nullptr;  // the phase in which the heap must not be used, if any
void count_allocation(const char* what) {
  ++g_allocations;
  if (g_forbidden != nullptr) {
    std::printf("heap allocation (%s) during the %s\n", what, g_forbidden);
    std::fflush(stdout);
    std::_Exit(4);
  }
}
}  // namespace
extern "C" {
void* __real_malloc(std::size_t size);
void* __real_calloc(std::size_t count, std::size_t size);
void* __real_realloc(void* pointer, std::size_t size);
void* __wrap_malloc(std::size_t size) {
  count_allocation("malloc");
  return __real_malloc(size);
}
void* __wrap_calloc(std::size_t count, std::size_t size) {
  count_allocation("calloc");
  return __real_calloc(count, size);
}
void* __wrap_realloc(void* pointer, std::size_t size) {
  count_allocation("realloc");
  return __real_realloc(pointer, size);
}
// operator new(std::size_t), by its mangled name: the linker wraps symbols, not C++ names.
void* __real__Znwm(std::size_t size);
void* __wrap__Znwm(std::size_t size) {
  count_allocation("operator new");
  return __real__Znwm(size);
}
}
#endif

namespace {

using Mpc = rlmpc::Mpc<2, 1, 10, float>;
using Network = rlmpc::Mlp<float, rlmpc::Dense<2, 16, rlmpc::ReLU>, rlmpc::Dense<16, 1, rlmpc::Tanh>>;

rlmpc::DiscreteLtiModel<2, 1, float> cart() {
  rlmpc::ContinuousLtiModel<2, 1, double> continuous;
  continuous.A << 0, 1, 0, 0;
  continuous.B << 0, 1;
  const auto model = rlmpc::discretize_zoh(continuous, 0.02);
  return {model.A.cast<float>(), model.B.cast<float>()};
}

Mpc::Settings cart_settings() {
  Mpc::Settings s;
  s.state_weight = Eigen::Vector2f(10.0f, 0.0f).asDiagonal();
  s.input_weight(0, 0) = 0.01f;
  s.input_lower(0) = -2.0f;
  s.input_upper(0) = 2.0f;
  s.constrained_states = {1};
  s.state_lower(0) = -1.0f;
  s.state_upper(0) = 1.0f;
  return s;
}

// Where the objects live: static storage, as on a board (.bss), not on a small stack.
alignas(Network) unsigned char g_network_storage[sizeof(Network)];
alignas(Mpc) unsigned char g_mpc_storage[sizeof(Mpc)];
alignas(Mpc::Problem) unsigned char g_problem_storage[sizeof(Mpc::Problem)];

// The compact layout forms the plan's constrained states from its inputs (complete_plan:
// Phi_c x0 + Gamma_c U*): against the model simulated from x with those inputs, the largest
// difference relative to max(1, |x_i(s)|) over the horizon.
float plan_states_error(Mpc::Problem& problem, const rlmpc::DiscreteLtiModel<2, 1, float>& model,
                        const Eigen::Vector2f& x, const Mpc::ReferenceWindow& window) {
  problem.gather_reference(window);
  Mpc::Problem::Prediction plan;
  problem.unconstrained_plan(x, plan);
  problem.complete_plan(x, plan);
  Eigen::Vector2f state = x;
  float worst = 0.0f;
  for (int i = 0; i < Mpc::kHorizon; ++i) {
    state = model.A * state + model.B * plan.segment<1>(i);
    const float simulated = state(cart_settings().constrained_states[0]);
    const float error = std::abs(plan(Mpc::kHorizon + i) - simulated) / std::max(1.0f, std::abs(simulated));
    worst = std::max(worst, error);
  }
  return worst;
}

int closed_loop() {
#if RLMPC_FREESTANDING_COUNT_HEAP
  void* volatile probe = std::malloc(16);  // volatile: the pair is not elided
  std::free(probe);
  const int probe_allocations = g_allocations;
  g_forbidden = "construction";
#endif
  Eigen::internal::set_is_malloc_allowed(false);  // EIGEN_RUNTIME_NO_MALLOC: asserts in Debug
  Network& network = *new (g_network_storage) Network;
  network.initialize(7);
#if RLMPC_FREESTANDING_COUNT_HEAP
  const int network_allocations = g_allocations - probe_allocations;
#endif
  const auto model = cart();
  Mpc& mpc = *new (g_mpc_storage) Mpc(model, cart_settings());
  Mpc::Problem& problem = *new (g_problem_storage) Mpc::Problem(model, cart_settings());
  float plan_error = 0.0f;
  Eigen::Vector2f x = Eigen::Vector2f::Zero();
  Mpc::ReferenceWindow window = Mpc::ReferenceWindow::Zero();
  int solver_steps = 0;
  float network_sum = 0.0f;
#if RLMPC_FREESTANDING_COUNT_HEAP
  const int construction_allocations = g_allocations - probe_allocations;
  g_forbidden = "control steps";
#endif
  for (int k = 0; k < 200; ++k) {
    window.row(0).setConstant((k / 50) % 2 == 0 ? 2.0f : -2.0f);  // a square wave: |a| <= 2 and |v| <= 1 bind
    plan_error = std::max(plan_error, plan_states_error(problem, model, x, window));
    // Float rounding over 10 steps of the plan's maps: ~1e-7; a wrong map or product gives errors
    // of the states' own size.
    if (!(plan_error <= 1e-5f)) {
      std::printf("step %d: the plan's constrained states against the simulated model: relative error %g\n", k,
                  static_cast<double>(plan_error));
      return 1;
    }
    const Mpc::Step step = mpc.step(x, window);
    if (step.status != rlmpc::MpcStatus::Optimal) {
      std::printf("step %d: status %d\n", k, static_cast<int>(step.status));
      return 1;
    }
    solver_steps += step.unconstrained ? 0 : 1;
    network_sum += network.forward(x)(0);
    x = model.A * x + model.B * step.u;
  }
  if (!(std::abs(network_sum) < 200.0f) || solver_steps == 0) {
    std::printf("network sum %g, solver steps %d\n", static_cast<double>(network_sum), solver_steps);
    return 1;
  }

  Eigen::internal::set_is_malloc_allowed(true);
#if RLMPC_FREESTANDING_COUNT_HEAP
  g_forbidden = nullptr;
  std::printf("heap: probe %d (wrappers live), network %d, Mpc %d allocations while constructing, 0 during the steps\n",
              probe_allocations, network_allocations, construction_allocations - network_allocations);
#endif
  std::printf("freestanding closed loop: 200 steps Ok, %d solver steps, final position %.4f, plan's states "
              "against the model %.1e\n", solver_steps, static_cast<double>(x(0)), static_cast<double>(plan_error));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "bad-mpc") == 0) {
    Mpc::Settings s = cart_settings();
    s.input_weight(0, 0) = -1.0f;
    static Mpc mpc(cart(), s);  // must not return
    std::printf("the Mpc accepted R = -1\n");
    return 1;
  }
  if (argc > 1 && std::strcmp(argv[1], "bad-network") == 0) {
    static Network network;
    network.initialize(7);
    network.parameters()(3) = std::numeric_limits<float>::quiet_NaN();
    rlmpc::check_parameters(network, "freestanding_check");  // must not return
    std::printf("the network check accepted a NaN parameter\n");
    return 1;
  }
  return closed_loop();
}
