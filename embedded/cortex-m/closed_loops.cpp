// The paper's float controllers in closed loop with the QUBE-Servo 2, the same source for the
// Cortex-M7 (QEMU mps2-an500) and the host: every step prints the input as its exact float bit
// pattern and in decimal, the status, and on the target the guest instructions the step took
// (tools/test-cortex-m.sh runs both builds and compares them step by step; docs/embedded.md).
//
// Controllers (each compiled in when its RLMPC_MCU_<NAME> macro is 1; all of them by default):
//   MPC        Mpc<4, 1, 50, float>, the paper's settings (qube_paper_mpc_settings)
//   DRMPC      Drmpc<4, 1, 50, 10, float>, the same settings, C = 6 points
//   NNMPC      the shipped 10-128-1 network, compiled in (examples/weights/nnmpc_qube_float.hpp)
//   WARMSTART  Warm Start RL at its start: the actor is the NNMPC network (equal 12 V bounds,
//              so warm_start_actor's copy is exact), inference only
//   RLPLUSMPC  RL + MPC: the NNMPC plus an actor with fixed weights (seeded initialisation,
//              last layer x 0.1, 3 V bound), saturated at 15 V, inference only
// The plant: the nonlinear QUBE model (RK4, 10 sub-steps, double) from x = 0. References:
// the MPCs a square wave of +-1.8 rad, period 2 s (after each of its steps the predicted
// overshoot meets the soft |x1| <= 2 rad bound: constrained QP steps, about 10 % of the loop);
// the networks sin(t) (inside their training data; the square's corners are not).
#include <algorithm>
#include <cstdint>

#include <Eigen/Core>

#include <rlmpc/control/nnmpc.hpp>
#include <rlmpc/control/rl_plus_mpc.hpp>
#include <rlmpc/control/warm_start_rl.hpp>
#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/rk4.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/drmpc.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/reference/horizon_window.hpp>
#include <rlmpc/reference/reference_signal.hpp>

#include "board.hpp"
#include "line.hpp"
#include "measure.hpp"
#include "weights/nnmpc_qube_float.hpp"

#if !defined(RLMPC_MCU_MPC) && !defined(RLMPC_MCU_DRMPC) && !defined(RLMPC_MCU_NNMPC) && !defined(RLMPC_MCU_NONE) && \
    !defined(RLMPC_MCU_WARMSTART) && !defined(RLMPC_MCU_RLPLUSMPC)
#define RLMPC_MCU_MPC 1
#define RLMPC_MCU_DRMPC 1
#define RLMPC_MCU_NNMPC 1
#define RLMPC_MCU_WARMSTART 1
#define RLMPC_MCU_RLPLUSMPC 1
#endif

namespace {

constexpr int kSteps = 400;  // 4 s at Ts = 0.01 s: two periods of the square wave
constexpr double kTs = rlmpc::kQubePaperSampleTime;
constexpr int kN = rlmpc::kQubePaperHorizon;

using Mpc = rlmpc::Mpc<4, 1, kN, float>;
using Drmpc = rlmpc::Drmpc<4, 1, kN, 10, float>;
using Network = rlmpc::NnmpcNetwork;
using Nnmpc = rlmpc::Nnmpc<Network, 4, kN, 10, float>;
using WarmStart = rlmpc::WarmStartRl<Network, kN, 10>;
using RlPlusMpc = rlmpc::RlPlusMpc<Network, Network, kN, 10>;
using WindowF = Eigen::Matrix<float, 4, kN + 1>;
using WindowD = Eigen::Matrix<double, 4, kN + 1>;

using rlmpc_mcu::Slot;  // a controller's place in .bss, constructed in main (measure.hpp)

// What a step reports: the input, a status code (0 = Ok/Optimal), QP iterations and whether
// the QP solver ran (false: the unconstrained fast path or a network).
struct StepReport {
  float u = 0.0f;
  int status = 0;
  int qp_status = 0;  // QpStatus of an MPC step (0 = Optimal), 0 for a network
  int iterations = 0;
  bool solver = false;
};

// Per-controller instruction statistics over the loop (target only), from the ticks.
struct Work {
  std::uint32_t max_ticks = 0;
  std::uint32_t max_solver_ticks = 0;
  int solver_steps = 0;
};

std::uint32_t g_ticks[kSteps];  // one loop's step ticks, for its median

#ifdef RLMPC_MCU_PROFILE_STEP
// Markers around step RLMPC_MCU_PROFILE_STEP of every loop, for a guest profile of that step
// alone (tools/cortex_m_step_profile.py counts qemu's executed blocks between the calls of
// these two functions). Distinct stores, so that the linker cannot fold them into one.
volatile int g_profile_marker = 0;
extern "C" [[gnu::noinline, gnu::used]] void rlmpc_mcu_profile_begin() { g_profile_marker = 1; }
extern "C" [[gnu::noinline, gnu::used]] void rlmpc_mcu_profile_end() { g_profile_marker = 2; }
#endif

template <typename Reference, typename StepFn>
int run_loop(const char* name, const Reference& reference, StepFn&& step) {
  const rlmpc::QubeServo2<double> plant;
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  WindowD window_d;
  WindowF window;
  rlmpc_mcu::Line line;
  Work work;
  int failures = 0;
  for (int k = 0; k < kSteps; ++k) {
    // The reference in double, then float: the libm's sin (glibc on the host, newlib on the
    // target) may differ in the last bit of a double, which the float rounding absorbs.
    rlmpc::fill_horizon_window(reference, k * kTs, kTs, window_d);
    window = window_d.cast<float>();
    const Eigen::Vector4f xf = x.cast<float>();
    const std::uint32_t start = rlmpc_mcu::counter_now();
#ifdef RLMPC_MCU_PROFILE_STEP
    if (k == RLMPC_MCU_PROFILE_STEP) rlmpc_mcu_profile_begin();
#endif
    const StepReport r = step(xf, window);
#ifdef RLMPC_MCU_PROFILE_STEP
    if (k == RLMPC_MCU_PROFILE_STEP) rlmpc_mcu_profile_end();
#endif
    const std::uint32_t ticks = rlmpc_mcu::ticks_since(start);
    g_ticks[k] = ticks;
    work.max_ticks = std::max(work.max_ticks, ticks);
    if (r.solver) {
      ++work.solver_steps;
      work.max_solver_ticks = std::max(work.max_solver_ticks, ticks);
    }
    if (r.status != 0) ++failures;
    line.text("step ").text(name).space().integer(k).space().bits(r.u).space().fixed(r.u, 6).space();
    line.integer(r.status).space().integer(r.qp_status).space().integer(r.iterations).space().integer(r.solver ? 1 : 0).space();
    line.integer(ticks);
    for (int i = 0; i < 4; ++i) line.space().bits(xf(i));  // the state the step was given
    line.end();
    const Eigen::Matrix<double, 1, 1> u(static_cast<double>(r.u));
    x = rlmpc::rk4_integrate(plant, x, u, kTs, 10);
  }
  std::sort(g_ticks, g_ticks + kSteps);
  line.text("loop ").text(name).text(" steps ").integer(kSteps).text(" failures ").integer(failures);
  line.text(" solver_steps ").integer(work.solver_steps).text(" median_ticks ").integer(g_ticks[kSteps / 2]);
  line.text(" max_ticks ").integer(work.max_ticks).text(" max_solver_ticks ").integer(work.max_solver_ticks);
  line.text(" theta_end ").fixed(x(0), 6).end();
  return failures == 0 ? 0 : 1;
}

#ifndef RLMPC_MCU_SQUARE
#define RLMPC_MCU_SQUARE 1.8
#endif
[[maybe_unused]] const rlmpc::SquareReference<double> kSquare{RLMPC_MCU_SQUARE, 2.0, 0.0, 0.0};
[[maybe_unused]] const rlmpc::SineReference<double> kSine{1.0, 1.0, 0.0, 0.0};

[[maybe_unused]] StepReport from_mpc(const Mpc::Step& s) {
  return {s.u(0), static_cast<int>(s.status), static_cast<int>(s.qp_status), s.iterations, !s.unconstrained};
}
template <typename Action>
[[maybe_unused]] StepReport from_action(const Action& a) {
  return {a.u(0), static_cast<int>(a.status), 0, 0, false};
}

#if RLMPC_MCU_MPC
Slot<Mpc> g_mpc;
#endif
#if RLMPC_MCU_DRMPC
Slot<Drmpc> g_drmpc;
#endif
#if RLMPC_MCU_NNMPC || RLMPC_MCU_RLPLUSMPC || RLMPC_MCU_WARMSTART
Network g_network;  // the shipped weights, copied from flash at start-up
#endif
#if RLMPC_MCU_NNMPC
Slot<Nnmpc> g_nnmpc;
#endif
#if RLMPC_MCU_WARMSTART
Slot<WarmStart> g_warm_start;
#endif
#if RLMPC_MCU_RLPLUSMPC
Network g_actor;
Slot<RlPlusMpc> g_rl_plus_mpc;
#endif

}  // namespace

int main() {
#if defined(RLMPC_MCU_FIXED_CACHE_SIZES)
  // Eigen's matrix-matrix products (the condensing in the constructors) pick their block sizes
  // from the data cache sizes: queried with CPUID on x86, compiled-in defaults on Arm. Other
  // blocks sum in another order; the strict builds fix them to the same values on both.
  Eigen::setCpuCacheSizes(16 * 1024, 512 * 1024, 512 * 1024);
#endif
  rlmpc_mcu::counter_init();
  rlmpc_mcu::calibrate();
  int status = 0;
  rlmpc_mcu::Line line;
  rlmpc_mcu::report_stack("startup");
  // The controllers' model: the linearised QUBE, ZOH-discretised in double, then float.
  [[maybe_unused]] const auto model =
      rlmpc::discretize_zoh(rlmpc::QubeServo2<double>().linearized(), kTs).cast<float>();
  [[maybe_unused]] const auto settings = rlmpc::qube_paper_mpc_settings<float>();
#if RLMPC_MCU_MPC
  Mpc& mpc = g_mpc.emplace(model, settings);
#endif
#if RLMPC_MCU_DRMPC
  Drmpc& drmpc = g_drmpc.emplace(model, settings);
#endif
#if RLMPC_MCU_NNMPC || RLMPC_MCU_RLPLUSMPC || RLMPC_MCU_WARMSTART
  nnmpc_qube_float_weights::load(g_network);
#endif
#if RLMPC_MCU_NNMPC
  Nnmpc& nnmpc = g_nnmpc.emplace(g_network);
#endif
#if RLMPC_MCU_WARMSTART
  WarmStart& warm_start = g_warm_start.emplace(g_network);
#endif
#if RLMPC_MCU_RLPLUSMPC
  g_actor = g_network;  // the NNMPC's input normalisation, fresh layers
  g_actor.initialize(3, rlmpc::Initialization::PerActivation);
  g_actor.weights<1>() *= 0.1f;
  g_actor.output_scale().setConstant(3.0f);
  RlPlusMpc& rl_plus_mpc = g_rl_plus_mpc.emplace(g_network, g_actor);
#endif
  rlmpc_mcu::report_stack("construction");
#if RLMPC_MCU_TARGET
  rlmpc_mcu::paint_stack_below(rlmpc_mcu::stack_pointer());
#endif
#if RLMPC_MCU_MPC
  status += run_loop("mpc", kSquare, [&](const Eigen::Vector4f& x, const WindowF& w) {
    return from_mpc(mpc.step(x, w));
  });
#endif
#if RLMPC_MCU_DRMPC
  status += run_loop("drmpc", kSquare, [&](const Eigen::Vector4f& x, const WindowF& w) {
    return from_mpc(drmpc.step(x, w));
  });
#endif
#if RLMPC_MCU_NNMPC
  status += run_loop("nnmpc", kSine, [&](const Eigen::Vector4f& x, const WindowF& w) {
    return from_action(nnmpc.act(x, w));
  });
#endif
#if RLMPC_MCU_WARMSTART
  status += run_loop("warmstart", kSine, [&](const Eigen::Vector4f& x, const WindowF& w) {
    return from_action(warm_start.act(x, w));
  });
#endif
#if RLMPC_MCU_RLPLUSMPC
  status += run_loop("rlplusmpc", kSine, [&](const Eigen::Vector4f& x, const WindowF& w) {
    return from_action(rl_plus_mpc.act(x, w));
  });
#endif
  rlmpc_mcu::report_stack("loops");
  // Non-Ok steps are reported per loop, not as the exit status: the host comparison checks the
  // statuses step by step (and reports the non-Ok steps of each loop).
  line.text("done non_ok_loops ").integer(status).end();
  return 0;
}
