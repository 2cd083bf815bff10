// FLOP counts (and, for the MPC step, byte counts) of the benchmarked work, derived from the problem and network sizes (never
// literals), and the counters that set a time against the FMA peak measured in the same process
// (fma_peak.hpp). A FLOP floor is "the work at the peak": count / peak. Multiply-adds count 2,
// comparisons 1; element-wise work that is O(parameters) or O(outputs) and not multiply-add
// bound (activations, Adam, soft target updates, copies) is left out, so each floor is a lower
// bound of the time.
#pragma once

#include <benchmark/benchmark.h>

#include <cstddef>

#include "fma_peak.hpp"
#include "rlmpc/core/storage_layout.hpp"
#include "rlmpc/qp/active_set_solver.hpp"

namespace rlmpc_bench {

// ---- networks (rlmpc::Mlp: kLayerInputs / kLayerOutputs) ----

// One sample through every dense layer: sum_l 2 in_l out_l.
template <typename Net>
constexpr double forward_flops() {
  double f = 0.0;
  for (std::size_t l = 0; l < Net::kLayerInputs.size(); ++l) {
    f += 2.0 * Net::kLayerInputs[l] * Net::kLayerOutputs[l];
  }
  return f;
}

// One sample backward: the weight gradients (one forward's worth, if parameter_gradient), the
// deltas through layers 1..L-1 (sum_{l>=1} 2 in_l out_l) and, of the first layer's input
// gradient, `first_layer_input_rows` rows (0: none, Net::kInputs: all; dQ/da: the action rows).
template <typename Net>
constexpr double backward_flops(bool parameter_gradient, int first_layer_input_rows) {
  double f = parameter_gradient ? forward_flops<Net>() : 0.0;
  for (std::size_t l = 1; l < Net::kLayerInputs.size(); ++l) {
    f += 2.0 * Net::kLayerInputs[l] * Net::kLayerOutputs[l];
  }
  return f + 2.0 * first_layer_input_rows * Net::kLayerOutputs[0];
}

// One Ddpg::update() (rl/ddpg.hpp) on a batch, per sample:
//   TD targets:   forward(actor') + critics forward(critic')
//   critic steps: critics [forward(critic) + backward(critic, parameters, no input gradient)]
//   actor step:   forward(actor) + forward(critic) + backward(critic, no parameters, action rows)
//                 + backward(actor, parameters, no input gradient),
// the actor step taken on `actor_steps` of the updates (1 for DDPG, 1 / policy_delay for TD3).
// Batch 64, actor 10-128-1, critic 11-128-128-1: 218368 per sample, 14.0 MFLOP per update.
template <typename Actor, typename Critic>
constexpr double ddpg_update_flops(int batch, int critics = 1, double actor_steps = 1.0) {
  const double targets = forward_flops<Actor>() + critics * forward_flops<Critic>();
  const double critic_steps = critics * (forward_flops<Critic>() + backward_flops<Critic>(true, 0));
  const double actor_step = forward_flops<Actor>() + forward_flops<Critic>() +
                            backward_flops<Critic>(false, Actor::kOutputs) + backward_flops<Actor>(true, 0);
  return batch * (targets + critic_steps + actor_steps * actor_step);
}

// ---- the MPC step (mpc/linear_mpc.hpp, mpc/condensed_qp.hpp, qp/active_set_solver.hpp) ----
// P = kPredictions = N NU + N NS (the plan [U*; X_c*]), r = referenced state components whose
// window is nonzero (the reference map's columns actually used: N per component), items = NV + NC.

// Fast path (the storage layout of rlmpc/core/storage_layout.hpp): default, the whole plan
// from its stored maps, [U*; X_c*] = M_x x0 + M_r R (2 P NX + 2 P N r); compact, the plan's
// inputs U* = K_x x0 + K_r R (2 NU_N NX + 2 NU_N N r, NU_N = N NU) and its constrained states
// X_c* = Phi_c x0 + Gamma_c U* (2 N NS NX + 2 N NS NU_N; CondensedQp's complete_plan). Then the
// feasibility scan of the plan against both bounds (2 P comparisons).
template <typename MpcT>
constexpr double mpc_fast_path_flops(int nonzero_references) {
  using P = typename MpcT::Problem;
  constexpr int kP = P::kPredictions;
  if constexpr (!rlmpc::kCompactStorage) {
    return 2.0 * kP * MpcT::kStates + 2.0 * kP * MpcT::kHorizon * nonzero_references + 2.0 * kP;
  }
  constexpr int kNu = P::kInputVariables;
  constexpr int kXc = kP - kNu;  // N NS
  return 2.0 * kNu * MpcT::kStates + 2.0 * kNu * MpcT::kHorizon * nonzero_references +
         2.0 * kXc * MpcT::kStates + 2.0 * kXc * kNu + 2.0 * kP;
}

// One working-set change with q constraints in the working set: the two triangular solves with
// R (q x q; R' d1 = w and R r = d1: q^2 multiply-adds, 2 q^2 flops), and over all items one column
// update of the constraint values (2 items) and the scaled violation scan (4 items).
template <typename MpcT>
constexpr double mpc_working_set_change_flops(int q) {
  constexpr int kItems = MpcT::kVariables + MpcT::kRows;
  return 2.0 * q * q + 6.0 * kItems;
}

// A step that calls the solver: the fast path's work (done first, found infeasible), the linear
// term f (2 NU_N NX for the state part; the reference part: default layout, the stored
// -2 Gamma' W, 2 NU_N N r; compact, w_i = W_i r_i, 2 N NX r, and the convolution with the
// Markov parameters, N (N + 1) NX NU), the row bounds (2 N NS NX + 2 NC), the solver's
// initial mat-vec [z0; A z0] = -G(:, bounds) f (2 (NV + NC) NV), the first scan (4 items) and
// `iterations` working-set changes at the final working-set size q (an upper bound of the
// sizes on the way when the warm start grows, a lower one when it shrinks).
template <typename MpcT>
constexpr double mpc_solver_step_flops(int nonzero_references, int iterations, int q) {
  using P = typename MpcT::Problem;
  constexpr int kNv = MpcT::kVariables;
  constexpr int kNc = MpcT::kRows;
  const double f = 2.0 * P::kInputVariables * MpcT::kStates +
                   (!rlmpc::kCompactStorage ? 2.0 * P::kInputVariables * MpcT::kHorizon * nonzero_references
                    : nonzero_references > 0
                        ? 2.0 * MpcT::kHorizon * MpcT::kStates * nonzero_references +
                              1.0 * MpcT::kHorizon * (MpcT::kHorizon + 1) * MpcT::kStates * MpcT::kInputs
                        : 0.0);
  const double rows = 2.0 * (kNc / 2) * MpcT::kStates + 2.0 * kNc;  // N NS = NC / 2 offsets
  const double solve = 2.0 * (kNv + kNc) * kNv + 4.0 * (kNv + kNc);
  return mpc_fast_path_flops<MpcT>(nonzero_references) + f + rows + solve +
         iterations * mpc_working_set_change_flops<MpcT>(q);
}

// ---- bytes the MPC step must read: its memory floor (stream_peak.hpp) ----
// The stored operators a step reads, each once, sizeof(Scalar) per entry; vectors of O(NV + NC)
// and the working set's q x q factor are left out, so each count is a lower bound of the step's
// memory traffic (docs/qp.md, "The memory floor"). From one step to the next these operators
// do not stay in a first-level cache (over 100 kB for the paper's MPC), so the floor is the count
// over the second-level read bandwidth measured in the same run.

// Fast path: default layout, the plan maps [K_x; S_x] (P x NX) and [K_r; S_r] of each referenced
// component (P x N); compact, K_x (NU_N x NX), K_r (NU_N x N each), Phi_c (N NS x NX) and
// Gamma_c (N NS x NU_N) for X_c* (as mpc_fast_path_flops).
template <typename MpcT>
constexpr double mpc_fast_path_bytes(int nonzero_references) {
  using P = typename MpcT::Problem;
  using Scalar = typename MpcT::Scalar;
  constexpr double kP = P::kPredictions;
  constexpr double kNu = P::kInputVariables;
  constexpr double kXc = kP - kNu;
  const double entries = !rlmpc::kCompactStorage
                             ? kP * MpcT::kStates + kP * MpcT::kHorizon * nonzero_references
                             : kNu * MpcT::kStates + kNu * MpcT::kHorizon * nonzero_references +
                                   kXc * MpcT::kStates + kXc * kNu;
  return entries * sizeof(Scalar);
}

// A step that calls the solver: the fast path's operators, the linear term's (the state gain
// NU_N x NX and, default layout, the stored reference part NU_N x N of each referenced
// component; compact, the Markov parameters N NX NU), the row offsets' Phi_c (N NS x NX), and
// the solver's: H (rows padded to whole packets, ActiveSetSolver), the `verification_entries` of
// A the verification reads (ActiveSetSolver::verification_entries: default layout, A's blocks of
// columns without their leading zeros; compact, A'), the q Gram columns of the working set
// (NV + NC entries each, padded in both layouts) and the working set's q_rows rows of A
// (NV each, the refinement). H^{-1} (the refinement's correction) is left out: it is skipped when
// the stationarity residual is at its rounding level, the usual case.
template <typename MpcT>
constexpr double mpc_solver_step_bytes(int nonzero_references, int q, int q_rows, double verification_entries) {
  using P = typename MpcT::Problem;
  using Scalar = typename MpcT::Scalar;
  constexpr int kNv = MpcT::kVariables;
  constexpr int kNc = MpcT::kRows;
  constexpr double kNu = P::kInputVariables;
  constexpr double kXc = P::kPredictions - P::kInputVariables;
  const double f = kNu * MpcT::kStates + (!rlmpc::kCompactStorage ? kNu * MpcT::kHorizon * nonzero_references
                                                                  : 1.0 * MpcT::kHorizon * MpcT::kStates * MpcT::kInputs);
  const double rows = kXc * MpcT::kStates;
  constexpr auto padded = [](int n) { return rlmpc::detail::packet_rows<Scalar>(n); };
  const double solver = 1.0 * padded(kNv) * kNv + verification_entries + 1.0 * q * padded(kNv + kNc) +
                        1.0 * q_rows * kNv;
  return mpc_fast_path_bytes<MpcT>(nonzero_references) + (f + rows + solver) * sizeof(Scalar);
}

// ---- counters ----

// "FLOP" per iteration, the peak used ("peak_GFLOPs", this process's, fma_peak.hpp) and
// "peak_share" = FLOP / (time per iteration x peak): the share of the peak the work reached
// (1 / share = the time as a multiple of its floor). The time is the one Google Benchmark
// reports (CPU time, or the manual time of a UseManualTime benchmark).
inline void flop_counters(benchmark::State& state, double flops_per_iteration, double peak_gflops) {
  state.counters["FLOP"] = flops_per_iteration;
  state.counters["peak_GFLOPs"] = peak_gflops;
  state.counters["peak_share"] = benchmark::Counter(flops_per_iteration / (peak_gflops * 1e9),
                                                    benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace rlmpc_bench
