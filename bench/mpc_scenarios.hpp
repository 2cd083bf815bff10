// The closed-loop scenarios of the MPC benchmarks (issue 3; bench_mpc and bench_control's
// Table IV rows): the paper's plant linearized and discretized (Ts = 0.01 s), references
//   S1 sin t, S2 1.4 sin t, S3 square +-1.9 with period 2 s, S4 0.5 sin t with alpha_dot kicks of
//   +-8 rad/s each second,
// 1000-step closed loops recorded once on the linear plant and replayed (the controller reset at
// the start of each pass, so the warm starts are those of the real closed loop), every step()
// timed on its own with a steady clock (filling the reference window is outside the timed
// region); and the per-step statistics the benchmarks print, with each time set against its
// FLOP floor at this process's FMA peak (flop_count.hpp, fma_peak.hpp).
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include <rlmpc/model/qube_servo2.hpp>
#include <rlmpc/model/zoh_discretization.hpp>
#include <rlmpc/mpc/linear_mpc.hpp>
#include <rlmpc/mpc/qube_paper_settings.hpp>
#include <rlmpc/reference/horizon_window.hpp>
#include <rlmpc/reference/reference_signal.hpp>

#include "flop_count.hpp"
#include "stream_peak.hpp"

namespace rlmpc_bench {

constexpr int kScenarioSteps = 1000;

template <typename Scalar>
const rlmpc::DiscreteLtiModel<4, 1, Scalar>& paper_model() {
  static const auto m = rlmpc::discretize_zoh(rlmpc::QubeServo2<Scalar>{}.linearized(),
                                              static_cast<Scalar>(rlmpc::kQubePaperSampleTime));
  return m;
}

enum class Scenario { Sine, Sine14, Square, KickedSine };

inline double scenario_reference(Scenario s, double t) {
  switch (s) {
    case Scenario::Sine: return std::sin(t);
    case Scenario::Sine14: return 1.4 * std::sin(t);
    case Scenario::Square: return rlmpc::SquareReference<double>{1.9, 2.0, 0.0, 0.0}.value(t);
    case Scenario::KickedSine: return 0.5 * std::sin(t);
  }
  return 0.0;
}

struct ScenarioReference {
  Scenario scenario;
  [[nodiscard]] double value(double t) const { return scenario_reference(scenario, t); }
};

template <typename Window>
void fill_scenario_window(Scenario s, int k, Window& w) {
  using Scalar = typename Window::Scalar;
  const auto ts = static_cast<Scalar>(rlmpc::kQubePaperSampleTime);
  rlmpc::fill_horizon_window(ScenarioReference{s}, static_cast<Scalar>(k) * ts, ts, w);
}

// +-8 rad/s on alpha_dot every second (alternating), after the step's input is computed.
template <typename State>
void scenario_kick(Scenario s, int k, State& x) {
  if (s == Scenario::KickedSine && k > 0 && k % 100 == 0) x(3) += (k / 100) % 2 == 1 ? 8.0 : -8.0;
}

// The closed loop's states x_0..x_999 under controller c on the linear plant.
template <typename Controller>
auto record_scenario(Controller& c, Scenario s) {
  using Scalar = typename Controller::Scalar;
  using State = Eigen::Matrix<Scalar, 4, 1>;
  std::vector<State> states(kScenarioSteps);
  State x = State::Zero();
  typename Controller::ReferenceWindow w;
  c.reset();
  for (int k = 0; k < kScenarioSteps; ++k) {
    fill_scenario_window(s, k, w);
    states[static_cast<std::size_t>(k)] = x;
    const auto step = c.step(x, w);
    scenario_kick(s, k, x);
    x = paper_model<Scalar>().next(x, step.u);
  }
  return states;
}

template <typename T>
struct IsMpc : std::false_type {};
template <int NX, int NU, int N, typename S, int NS>
struct IsMpc<rlmpc::Mpc<NX, NU, N, S, NS>> : std::true_type {};

// Referenced state components whose window columns 1..N are not all zero (the columns of the
// reference maps the step multiplies).
template <typename MpcT>
int nonzero_references(const MpcT& mpc, const typename MpcT::ReferenceWindow& w) {
  int r = 0;
  for (int c = 0; c < mpc.problem().referenced_states(); ++c) {
    r += (w.row(mpc.problem().referenced_state(c)).template tail<MpcT::kHorizon>().array() != 0).any();
  }
  return r;
}

// One timed step; flops = its FLOP count (0 when the controller is not an Mpc).
struct StepSample {
  double us = 0.0;
  double flops = 0.0;
  double change_flops = 0.0;  // iterations x the floor of one working-set change
  double bytes = 0.0;         // the stored operators it reads (0 when not an Mpc)
  int iterations = 0;
  int rows = 0;         // active soft state rows at the solution
  double u0 = 0.0;      // the input applied
  bool solver = false;  // called the QP solver (not the unconstrained fast path)
  bool capped = false;  // the solver hit its cap (MpcStatus::IterationLimit)
};

template <typename Controller>
StepSample timed_step(Controller& c, const typename Controller::State& x,
                      const typename Controller::ReferenceWindow& w) {
  const auto start = std::chrono::steady_clock::now();
  const auto step = c.step(x, w);
  const auto stop = std::chrono::steady_clock::now();
  benchmark::DoNotOptimize(step);
  StepSample s;
  s.us = std::chrono::duration<double, std::micro>(stop - start).count();
  s.iterations = step.iterations;
  s.rows = step.active_constraints;
  s.u0 = static_cast<double>(step.u(0));
  s.solver = !step.unconstrained;
  if constexpr (IsMpc<Controller>::value) {
    const int r = nonzero_references(c, w);
    const int q = step.active_bounds + step.active_constraints;
    s.flops = s.solver ? mpc_solver_step_flops<Controller>(r, step.iterations, q) : mpc_fast_path_flops<Controller>(r);
    s.change_flops = step.iterations * mpc_working_set_change_flops<Controller>(q);
    s.bytes = s.solver ? mpc_solver_step_bytes<Controller>(r, q, step.active_constraints,
                                                           static_cast<double>(c.solver().verification_entries()))
                       : mpc_fast_path_bytes<Controller>(r);
    s.capped = step.status == rlmpc::MpcStatus::IterationLimit;
  }
  return s;
}

// Counters over `samples` (a 1000-step pass or more), names prefixed by `prefix`:
//   median_us, p99_us, max_us                   the per-step time
//   x_floor_median, x_floor_p99, x_floor_max    the per-step time / its own FLOP floor at the peak
//   x_memory_floor_median, x_memory_floor_p99   the per-step time / its memory floor (its bytes,
//                                               flop_count.hpp, at stream_gbytes_per_s()), and
//   memory_floor_over_floor                     the median step's memory floor / its FLOP floor
//   stream_GBps                                 the bandwidth used (stream_gbytes_per_s())
// and, when `solver_detail`, the same for the steps that called the solver (solver_*; share of
// them: solver_share), per_change_us = the solver steps' time / their working-set changes,
// per_change_x_floor = that / the floor of one change (mean over the changes), and
// per_change_slope_us = the least-squares slope of a solver step's time over its changes (the
// marginal cost of one change, without the step's fixed work) and per_change_slope_x_floor = that
// / the floor of one change. A preempted step (the machine is shared) enters every figure: read
// the max and the slope with that in mind.
// With `steps_per_pass` (samples holding whole passes of the same replayed steps, which repeat
// the same work in every pass), also each step's own time: its fastest pass, which a preemption
// does not enter unless it hits that step in every pass:
//   own_median_us, own_p99_us, own_max_us       over the steps' own times (one per step)
//   own_p99_over_median, own_max_over_median
//   solver_own_*                                the same over the steps that called the solver
inline void step_counters(benchmark::State& state, std::vector<StepSample> samples, double peak_gflops,
                          bool solver_detail, const char* prefix = "", int steps_per_pass = 0) {
  const std::string p = prefix;
  auto put = [&](const std::string& name, double v) { state.counters[p + name] = v; };
  const auto per_pass = static_cast<std::size_t>(steps_per_pass);
  if (per_pass > 0 && samples.size() >= 2 * per_pass) {
    std::vector<StepSample> own(samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(per_pass));
    const std::size_t whole = samples.size() / per_pass * per_pass;
    for (std::size_t i = per_pass; i < whole; ++i) own[i % per_pass].us = std::min(own[i % per_pass].us, samples[i].us);
    auto own_times = [&](const std::string& tag, bool solver_only) {
      std::vector<double> t;
      for (const auto& s : own) {
        if (!solver_only || s.solver) t.push_back(s.us);
      }
      if (t.empty()) return;
      std::sort(t.begin(), t.end());
      const double median = t[(t.size() - 1) / 2];
      const double p99 = t[static_cast<std::size_t>(0.99 * static_cast<double>(t.size() - 1))];
      put(tag + "own_median_us", median);
      put(tag + "own_p99_us", p99);
      put(tag + "own_max_us", t.back());
      put(tag + "own_p99_over_median", p99 / median);
      put(tag + "own_max_over_median", t.back() / median);
    };
    own_times("", false);
    if (solver_detail) own_times("solver_", true);
  }
  auto quantiles = [&](const std::string& tag, std::vector<StepSample> v) {
    if (v.empty()) return;
    auto q = [&](const std::vector<double>& x, double f) {
      return x[static_cast<std::size_t>(f * static_cast<double>(x.size() - 1))];
    };
    std::vector<double> t, x, xm, floors;
    for (const auto& s : v) {
      t.push_back(s.us);
      if (s.flops > 0) x.push_back(s.us * 1e-6 / (s.flops / (peak_gflops * 1e9)));
      if (s.bytes > 0) {
        const double memory_floor = s.bytes / (stream_gbytes_per_s() * 1e9);
        xm.push_back(s.us * 1e-6 / memory_floor);
        if (s.flops > 0) floors.push_back(memory_floor / (s.flops / (peak_gflops * 1e9)));
      }
    }
    std::sort(t.begin(), t.end());
    put(tag + "median_us", q(t, 0.5));
    put(tag + "p99_us", q(t, 0.99));
    put(tag + "max_us", t.back());
    if (!x.empty()) {
      std::sort(x.begin(), x.end());
      put(tag + "x_floor_median", q(x, 0.5));
      put(tag + "x_floor_p99", q(x, 0.99));
      put(tag + "x_floor_max", x.back());
    }
    if (!xm.empty()) {
      std::sort(xm.begin(), xm.end());
      std::sort(floors.begin(), floors.end());
      put(tag + "x_memory_floor_median", q(xm, 0.5));
      put(tag + "x_memory_floor_p99", q(xm, 0.99));
      put(tag + "memory_floor_over_floor", q(floors, 0.5));
    }
  };
  quantiles("", samples);
  if (!samples.empty() && samples.front().bytes > 0) put("stream_GBps", stream_gbytes_per_s());
  if (!solver_detail) return;
  std::vector<StepSample> solver;
  for (const auto& s : samples) {
    if (s.solver) solver.push_back(s);
  }
  put("solver_share", static_cast<double>(solver.size()) / static_cast<double>(samples.size()));
  quantiles("solver_", solver);
  double time = 0, changes = 0, change_flops = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& s : solver) {
    time += s.us;
    changes += s.iterations;
    change_flops += s.change_flops;
    sx += s.iterations;
    sy += s.us;
    sxx += static_cast<double>(s.iterations) * s.iterations;
    sxy += s.iterations * s.us;
  }
  if (changes > 0) {
    const double per_change = time / changes;
    put("per_change_us", per_change);
    if (change_flops > 0) put("per_change_x_floor", per_change * 1e-6 / (change_flops / changes / (peak_gflops * 1e9)));
    const double n = static_cast<double>(solver.size());
    const double denominator = n * sxx - sx * sx;
    if (denominator > 0) {
      const double slope = (n * sxy - sx * sy) / denominator;
      put("per_change_slope_us", slope);
      if (change_flops > 0) {
        put("per_change_slope_x_floor", slope * 1e-6 / (change_flops / changes / (peak_gflops * 1e9)));
      }
    }
  }
}

}  // namespace rlmpc_bench
