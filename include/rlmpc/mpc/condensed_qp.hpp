// Condensing of the linear MPC of the paper (equations (1)-(4)) into a dense QP in the stacked
// inputs U = [u(0); ...; u(N-1)] plus one slack eps (when state bounds exist):
//   X = [x(1); ...; x(N)] = Phi x0 + Gamma U,  Phi = [A; A^2; ...; A^N],
//   Gamma(i, j) = A^(i-j) B for j <= i (block row i is x(i+1)), zero otherwise;
//   J = (X - R)' W (X - R) + U' Rbar U + rho_1 eps + rho_2 eps^2 + const
//     = 1/2 z' H z + f' z + const,   z = [U; eps],
//   H = 2 [Gamma' W Gamma + Rbar, 0; 0, rho_2],   f = [2 Gamma' W (Phi x0 - R); rho_1],
// with W = blkdiag(W_1..W_N) per the cost alignment (mpc_settings.hpp). Soft state bounds on
// component c at step i = 1..N become two one-sided rows per (i, c):
//   e_c' Gamma_i U - eps <= x_max - e_c' A^i x0,    e_c' Gamma_i U + eps >= x_min - e_c' A^i x0.
// Everything but the x0/R dependent parts is built once here; per step only f and the row
// offsets are formed (linear_term, row_bounds), allocation-free.
//
// The unconstrained plan is also precomputed as a map: with eps = 0 (its bound eps >= 0 is
// always active when no state row is, because rho_1 > 0 pushes eps below 0),
//   U* = -H_UU^{-1} f_U = K_x x0 + K_r R,   X_c* = e_c'(Phi x0 + Gamma U*) = Phi_c x0 + Gamma_c U*,
// stacked as P = [U*; X_c*]. If P satisfies every input and state bound, it is the QP's solution
// (strict convexity) and no solver call is needed: the MPC's fast path. What is stored is a
// compile-time choice (core/storage_layout.hpp). The default (host) layout stores the maps of
// the whole plan, [K; Gamma_c K] (S_x = Phi_c + Gamma_c K_x, S_r = Gamma_c K_r, ...), so the
// fast path is two contiguous mat-vecs, and the reference's part of f, -2 Gamma' W. The compact
// layout (RLMPC_COMPACT_STORAGE, the Cortex-M build) stores only the inputs' maps K (they carry
// the inversion of H_UU, whose float rounding is best left to the set-up); X_c* is then the
// prediction of the constrained states from U* (complete_plan). Reference columns of K_r are
// component-major (block c = the N steps of referenced component c), so a component whose
// reference is identically zero in a window is skipped.
//
// Memory (issue 19: the paper's float MPC on a microcontroller with 256 KiB of RAM): every
// member has a compile-time size (no heap, at construction either), Gamma is not stored (its
// blocks are the Markov parameters A^d B, N NX x NU; with the compact layout the reference's
// part of f is formed from them as a convolution, reference_linear_term), and the construction
// works in place in the members with small fixed-size temporaries (detail/in_place_cholesky.hpp).
//
// Input-rate terms (mpc_settings.hpp), du(i) = u(i) - u(i-1) with u(-1) = u_prev: the weight S
// adds 2 D' (I_N (x) S) D to H_UU (D the block bidiagonal difference operator) and -2 S u_prev
// to f's first block; the plan gains a column map for u_prev. With S = 0 none of this is formed,
// so the QP is the one without rate terms, bit for bit. With RateBounds, N NU two-sided rows
// follow the soft rows (row kSoftRows + i NU + j: du_j(i) in [du_min_j, du_max_j]; for i = 0 the
// bounds are offset by u_prev). An input reference U_ref (cost (u(i) - u_ref(i))' R (...), used
// by the offset-free MPC) adds -2 R u_ref(i) to block i of f and a map to the plan.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/core/storage_layout.hpp"
#include "rlmpc/detail/in_place_cholesky.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/model/lti_model.hpp"
#include "rlmpc/mpc/mpc_settings.hpp"

namespace rlmpc {

template <int NX, int NU, int N, typename Scalar = double, int NS = 1, bool RateBounds = false>
class CondensedQp {
  static_assert(NX >= 1 && NU >= 1 && N >= 1, "CondensedQp: sizes must be positive");
  static_assert(NS >= 0, "CondensedQp: NS must be >= 0");

 public:
  static constexpr int kSlacks = NS > 0 ? 1 : 0;
  static constexpr int kInputVariables = N * NU;
  static constexpr int kVariables = kInputVariables + kSlacks;
  static constexpr int kSoftRows = 2 * N * NS;  // rows 2 (i-1) NS + 2 s + {0: upper, 1: lower}
  static constexpr int kRateRows = RateBounds ? N * NU : 0;  // rows kSoftRows + i NU + j
  static constexpr int kRows = kSoftRows + kRateRows;
  static constexpr int kPredictions = kInputVariables + N * NS;  // [U*; X_c*]
  static constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();
  // Rows of the stored plan maps (core/storage_layout.hpp): the inputs' N NU with the compact
  // layout (complete_plan forms X_c*), all of [U*; X_c*] with the default one.
  static constexpr int kPlanRows = kCompactStorage ? kInputVariables : kPredictions;

  using Model = DiscreteLtiModel<NX, NU, Scalar>;
  using Settings = MpcSettings<NX, NU, Scalar, NS>;
  using State = Eigen::Matrix<Scalar, NX, 1>;
  using ReferenceWindow = Eigen::Matrix<Scalar, NX, N + 1>;
  using Vector = Eigen::Matrix<Scalar, kVariables, 1>;
  using RowVector = Eigen::Matrix<Scalar, kRows, 1>;
  using Hessian = Eigen::Matrix<Scalar, kVariables, kVariables>;
  using ConstraintMatrix = Eigen::Matrix<Scalar, kRows, kVariables>;
  using InputVector = Eigen::Matrix<Scalar, kInputVariables, 1>;
  using Prediction = Eigen::Matrix<Scalar, kPredictions, 1>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using SoftBounds = Eigen::Matrix<Scalar, NS, 1>;
  using DynamicMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using DynamicVector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  // The plan's maps, kPlanRows rows (with the default layout stacked over their state rows,
  // [K; Gamma_c K], S_x = Phi_c + Gamma_c K_x for K_x): K_r as one kPlanRows x N block per
  // referenced component (at most NX, in the object; one block per component keeps each within
  // Eigen's fixed-size limit and a component's plan one contiguous mat-vec), K_x, K_u, K_uref.
  using ReferenceMap = Eigen::Matrix<Scalar, kPlanRows, N>;
  using StateMap = Eigen::Matrix<Scalar, kInputVariables, NX>;
  using PlanStateMap = Eigen::Matrix<Scalar, kPlanRows, NX>;
  using InputMap = Eigen::Matrix<Scalar, kPlanRows, NU>;
  using InputReferenceMap = Eigen::Matrix<Scalar, kPlanRows, kInputVariables>;
  // -2 Gamma' W for the referenced components (the reference's part of f), default layout only.
  using ReferenceGain = Eigen::Matrix<Scalar, kInputVariables, Eigen::Dynamic, 0, kInputVariables, N * NX>;
  using ReferenceSteps = Eigen::Matrix<Scalar, N, 1>;  // one component's reference, steps 1..N

  // Builds every constant matrix. Throws std::invalid_argument on non-finite data, weights that
  // are not symmetric PSD (Q, P) / PD (R), lower > upper bounds, a constrained state index out
  // of range, or rho_1 < 0, rho_2 <= 0.
  // Derives the plausibility limits left at 0 (mpc_settings.hpp) before validating.
  CondensedQp(const Model& model, const Settings& settings)
      : model_(model), settings_(with_derived_limits(settings)) {
    validate();
    build();
  }

  // The settings with every state_limit / reference_limit entry <= 0 replaced by its derived
  // default: kPlausibilityFactor times the larger soft-bound magnitude of a state whose bounds
  // are both finite (and not both 0), kDefaultPlausibleMagnitude otherwise. NaN stays NaN (and
  // is refused by validation).
  [[nodiscard]] static Settings with_derived_limits(Settings s) {
    for (int i = 0; i < NX; ++i) {
      Scalar derived = Settings::kDefaultPlausibleMagnitude;
      for (int k = 0; k < NS; ++k) {
        if (s.constrained_states[k] != i) continue;
        const Scalar lo = s.state_lower(k);
        const Scalar hi = s.state_upper(k);
        if (std::isfinite(lo) && std::isfinite(hi)) {
          const Scalar box = std::max(std::abs(lo), std::abs(hi));
          if (box > Scalar(0)) derived = Settings::kPlausibilityFactor * box;
        }
      }
      if (s.state_limit(i) <= Scalar(0)) s.state_limit(i) = derived;
      if (s.reference_limit(i) <= Scalar(0)) s.reference_limit(i) = derived;
    }
    return s;
  }

  [[nodiscard]] const Model& model() const { return model_; }
  [[nodiscard]] const Settings& settings() const { return settings_; }
  [[nodiscard]] const Hessian& hessian() const { return hessian_; }
  // A (kRows x kVariables), an expression over the stored Gamma_c (soft rows [Gamma_c row,
  // -+1]) and the rate rows' +-1 pattern: no copy of its own (the solver keeps A').
  [[nodiscard]] auto constraint_matrix() const {
    return ConstraintMatrix::NullaryExpr(kRows, kVariables, ConstraintEntry{this});
  }
  [[nodiscard]] const Vector& lower_bounds() const { return lower_; }
  [[nodiscard]] const Vector& upper_bounds() const { return upper_; }
  // Phi (NX N x NX) and Gamma (NX N x N NU): X = Phi x0 + Gamma U. Formed on demand from the
  // model (not stored): test and analysis helpers, they allocate.
  [[nodiscard]] DynamicMatrix free_response() const {
    DynamicMatrix phi(NX * N, NX);
    Eigen::Matrix<Scalar, NX, NX> power = model_.A;  // A^(i+1)
    for (int i = 0; i < N; ++i) {
      phi.template block<NX, NX>(i * NX, 0) = power;
      power = (model_.A * power).eval();
    }
    return phi;
  }
  [[nodiscard]] DynamicMatrix forced_response() const {
    DynamicMatrix gamma = DynamicMatrix::Zero(NX * N, kInputVariables);
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j <= i; ++j) gamma.template block<NX, NU>(i * NX, j * NU) = markov(i - j);
    }
    return gamma;
  }
  // Gamma_c (N NS x N NU): the rows of Gamma of the constrained states, row i NS + s = state
  // constrained_states[s] at step i + 1 (the soft rows' input part).
  [[nodiscard]] const Eigen::Matrix<Scalar, N * NS, kInputVariables>& constrained_forced_response() const {
    return constrained_gamma_;
  }
  // The Markov parameter A^d B (d = 0..N-1): block (i, j) of Gamma for i - j = d.
  [[nodiscard]] auto markov(int d) const { return markov_.template middleRows<NX>(d * NX); }
  // The state components whose reference enters the cost (nonzero column of some W_i):
  // referenced_state(c), c < referenced_states().
  [[nodiscard]] int referenced_states() const { return referenced_count_; }
  // (-1 for c outside [0, referenced_states()).)
  [[nodiscard]] int referenced_state(int c) const {
    return c >= 0 && c < referenced_count_ ? referenced_[static_cast<std::size_t>(c)] : -1;
  }
  // out = -2 Gamma' W (e_c (x) r): the part of f_U of referenced component c's reference r at
  // window columns 1..N (the columns of -2 Gamma' W for that component, which are not stored):
  // w_i = W_(i+1) e_c r(i), then block j of out = -2 sum_(d >= 0) (A^d B)' w_(j+d). O(N^2 NX NU).
  // (Default layout: the stored columns times r.)
  void reference_linear_term(int c, const ReferenceSteps& r, InputVector& out) const {
    if constexpr (!kCompactStorage) {
      out.noalias() = reference_gain_.template middleCols<N>(c * N) * r;
      return;
    }
    for (int i = 0; i < N; ++i) {
      weighted_reference_.template segment<NX>(i * NX) = step_weight_column(i + 1, referenced_[c]) * r(i);
    }
    convolve_weighted_reference(out);
  }
  // 2 Gamma' W Phi: f_U = state_gain() x0 + the reference's part (reference_linear_term).
  [[nodiscard]] const StateMap& state_gain() const { return state_gain_; }
  // The unconstrained plan's maps: U* = K_x x0 + K_r R (+ K_u u_prev + K_uref U_ref), with the
  // default layout over [U*; X_c*] (kPlanRows rows). K_r's block of referenced component c
  // (c < referenced_states()): its columns multiply that component's reference at steps 1..N.
  [[nodiscard]] const ReferenceMap& unconstrained_reference_map(int c) const {
    return plan_reference_[static_cast<std::size_t>(c)];
  }
  [[nodiscard]] const PlanStateMap& unconstrained_state_map() const { return plan_state_; }
  // S_x = Phi_c + Gamma_c K_x (N NS x NX): X_c* = S_x x0 + Gamma_c (K_r R + ...). For a caller
  // that folds the reference's part of X_c* itself (Drmpc: Gamma_c K_r E, a few columns).
  [[nodiscard]] const Eigen::Matrix<Scalar, N * NS, NX>& constrained_state_map() const {
    return plan_constrained_state_;
  }

  // Copies window columns 1..N of the referenced components into the internal buffer and
  // notes which are nonzero. Allocation-free.
  void gather_reference(const ReferenceWindow& window) {
    for (int c = 0; c < referenced_count_; ++c) {
      // Branch-free (one flag ORed over the row, not a short-circuit test per entry): a
      // fast-path step spent about 15 % of its time here with `nonzero = nonzero || v != 0`.
      const Scalar* row = window.data() + NX + referenced_[static_cast<std::size_t>(c)];  // column 1
      Scalar* out = reference_.data() + c * N;
      unsigned nonzero = 0;
      for (int i = 0; i < N; ++i) {
        const Scalar v = row[i * NX];
        out[i] = v;
        nonzero |= static_cast<unsigned>(v != Scalar(0));
      }
      nonzero_[static_cast<std::size_t>(c)] = nonzero != 0;
    }
  }
  // p's stored rows = K_x x0 + K_r R for the gathered reference (compact layout: the inputs;
  // complete_plan forms the states, after any add_*_plan).
  void unconstrained_plan(const State& x0, Prediction& p) const {
    p.template head<kPlanRows>().noalias() = plan_state_ * x0;
    for (int c = 0; c < referenced_count_; ++c) {
      if (nonzero_[c]) add_reference_plan(c, reference_.template segment<N>(c * N), p);
    }
  }
  // p's stored rows += the plan's part of referenced component c's reference r (steps 1..N):
  // K_r r, with the default layout [K_r; S_r] r. (p: a Prediction or a column view of it.)
  template <typename Steps, typename Plan>
  void add_reference_plan(int c, const Steps& r, Plan&& p) const {
    p.template head<kPlanRows>().noalias() += plan_reference_[static_cast<std::size_t>(c)] * r;
  }
  // p's constrained states X_c* = Phi_c x0 + Gamma_c U* from its inputs. Allocation-free.
  // (p: a Prediction, or a column view of that length.) With the default layout the maps
  // formed them already: nothing to do.
  template <typename Plan>
  void complete_plan(const State& x0, Plan&& p) const {
    if constexpr (NS > 0 && kCompactStorage) {
      auto xc = p.template tail<N * NS>();
      xc.noalias() = constrained_phi_ * x0;
      xc.noalias() += constrained_gamma_ * p.template head<kInputVariables>();
    } else {
      (void)x0;
      (void)p;
    }
  }
  // Whether the unconstrained plan satisfies every input and state bound (and, with
  // RateBounds, every rate bound from u_prev).
  [[nodiscard]] bool plan_feasible(const Prediction& p) const {
    return plan_feasible(p, settings_.input_lower, settings_.input_upper, settings_.state_lower,
                         settings_.state_upper, Input::Zero());
  }
  // The same against given (shifted) input and soft state bounds.
  [[nodiscard]] bool plan_feasible(const Prediction& p, const Input& input_lower,
                                   const Input& input_upper, const SoftBounds& state_lower,
                                   const SoftBounds& state_upper, const Input& u_prev) const {
    // +-inf bounds compare as satisfied, NaN as violated. One branch-free pass per component
    // (vectorized by the compiler; an Eigen all() of a comparison is a scalar loop, a fifth of
    // the fast path's instructions).
    const auto outside = [](const Scalar* v, int stride, Scalar lower, Scalar upper) {
      unsigned bad = 0;
      for (int i = 0; i < N; ++i) {
        const Scalar x = v[i * stride];
        bad |= static_cast<unsigned>(!(x >= lower)) | static_cast<unsigned>(!(x <= upper));
      }
      return bad != 0;
    };
    for (int j = 0; j < NU; ++j) {
      if (outside(p.data() + j, NU, input_lower(j), input_upper(j))) return false;
    }
    if constexpr (NS > 0) {
      for (int s = 0; s < NS; ++s) {
        if (outside(p.data() + kInputVariables + s, NS, state_lower(s), state_upper(s))) {
          return false;
        }
      }
    }
    if constexpr (RateBounds) {
      const Eigen::Map<const Eigen::Matrix<Scalar, NU, N>> u(p.data());
      for (int i = 0; i < N; ++i) {
        const Input du = u.col(i) - (i == 0 ? u_prev : Input(u.col(i - 1)));
        if (!(du.array() >= settings_.input_rate_lower.array()).all() ||
            !(du.array() <= settings_.input_rate_upper.array()).all()) {
          return false;
        }
      }
    } else {
      (void)u_prev;
    }
    return true;
  }

  // Whether the rate weight S is nonzero (else no rate term is formed anywhere).
  [[nodiscard]] bool has_rate_weight() const { return has_rate_weight_; }
  // The u_prev parts: f_U(0..NU-1) += -2 S u_prev and p += M_u u_prev. Allocation-free.
  void add_rate_terms(const Input& u_prev, Vector& f) const {
    if (has_rate_weight_) {
      f.template head<NU>().noalias() -= Scalar(2) * (settings_.input_rate_weight * u_prev);
    }
  }
  void add_rate_plan(const Input& u_prev, Prediction& p) const {
    if (has_rate_weight_) p.template head<kPlanRows>().noalias() += plan_input_ * u_prev;
  }
  // The input-reference parts: f_U block i += -2 R u_ref(i) and p += M_uref U_ref.
  void add_input_reference_terms(const InputVector& u_ref, Vector& f) const {
    for (int i = 0; i < N; ++i) {
      f.template segment<NU>(i * NU).noalias() -=
          Scalar(2) * (settings_.input_weight * u_ref.template segment<NU>(i * NU));
    }
  }
  void add_input_reference_plan(const InputVector& u_ref, Prediction& p) const {
    p.template head<kPlanRows>().noalias() += plan_input_reference_ * u_ref;
  }
  // K_u (kPlanRows x NU) and K_uref (kPlanRows x N NU).
  [[nodiscard]] const InputMap& unconstrained_rate_map() const { return plan_input_; }
  [[nodiscard]] const InputReferenceMap& unconstrained_input_reference_map() const {
    return plan_input_reference_;
  }
  // f from x0 and the gathered reference.
  void linear_term_gathered(const State& x0, Vector& f) const {
    auto fu = f.template head<kInputVariables>();
    fu.noalias() = state_gain_ * x0;
    if constexpr (!kCompactStorage) {
      for (int c = 0; c < referenced_count_; ++c) {
        if (nonzero_[c]) {
          fu.noalias() += reference_gain_.template middleCols<N>(c * N) * reference_.template segment<N>(c * N);
        }
      }
      if constexpr (kSlacks > 0) f(kInputVariables) = settings_.slack_linear_weight;
      return;
    }
    bool any = false;
    for (int c = 0; c < referenced_count_; ++c) any = any || nonzero_[c];
    if (any) {
      // w_i = W_(i+1) r(i+1) over the nonzero referenced components, then the convolution.
      for (int i = 0; i < N; ++i) {
        auto w = weighted_reference_.template segment<NX>(i * NX);
        w.setZero();
        for (int c = 0; c < referenced_count_; ++c) {
          if (nonzero_[c]) w += step_weight_column(i + 1, referenced_[c]) * reference_(c * N + i);
        }
      }
      convolve_weighted_reference(reference_term_);
      fu += reference_term_;
    }
    if constexpr (kSlacks > 0) f(kInputVariables) = settings_.slack_linear_weight;
  }

  // f for the state x0 and the window (column i = reference at t_k + i Ts). Allocation-free.
  void linear_term(const State& x0, const ReferenceWindow& window, Vector& f) {
    gather_reference(window);
    linear_term_gathered(x0, f);
  }

  // lbA, ubA of the soft state rows (and rate rows, with u_prev = 0) for the state x0.
  // Allocation-free.
  void row_bounds(const State& x0, RowVector& lower, RowVector& upper) {
    row_bounds(x0, settings_.state_lower, settings_.state_upper, Input::Zero(), lower, upper);
  }
  // The same with given (shifted) soft state bounds and the last applied input u_prev.
  void row_bounds(const State& x0, const SoftBounds& state_lower, const SoftBounds& state_upper,
                  const Input& u_prev, RowVector& lower, RowVector& upper) {
    if constexpr (kSoftRows > 0) {
      constrained_offset_.noalias() = constrained_phi_ * x0;
      for (int i = 0; i < N; ++i) {
        for (int s = 0; s < NS; ++s) {
          const int r = 2 * (i * NS + s);
          const Scalar offset = constrained_offset_(i * NS + s);
          lower(r) = -kInf;
          upper(r) = state_upper(s) - offset;
          lower(r + 1) = state_lower(s) - offset;
          upper(r + 1) = kInf;
        }
      }
    } else {
      (void)x0;
      (void)state_lower;
      (void)state_upper;
    }
    if constexpr (kRateRows > 0) {
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j < NU; ++j) {
          const int r = kSoftRows + i * NU + j;
          const Scalar base = i == 0 ? u_prev(j) : Scalar(0);
          lower(r) = base + settings_.input_rate_lower(j);
          upper(r) = base + settings_.input_rate_upper(j);
        }
      }
    } else {
      (void)u_prev;
    }
    if constexpr (kRows == 0) {
      (void)lower;
      (void)upper;
    }
  }

  // [z0; A z0] of the QP's unconstrained minimum z0 = -H^{-1} f in O(NC), from the unconstrained
  // plan p = [U*; X_c*] of the same x0 and reference (H is block diagonal in U and eps, so
  // z0 = [U*; eps0] with eps0 = -rho_1 / (2 rho_2) = -f_eps / H_eps,eps) and the row offsets of
  // the last row_bounds(x0): row 2 k (upper) is Gamma_c U* - eps0 = X_c*(k) - offset(k) - eps0,
  // row 2 k + 1 (lower) the same + eps0; a rate row is a difference of two inputs. For ActiveSetSolver::solve_from_unconstrained: the
  // (NV + NC) x NV product the solver would otherwise form.
  template <typename Values>
  void unconstrained_values(const Prediction& p, const Vector& f, Values& out) const {
    out.template head<kInputVariables>() = p.template head<kInputVariables>();
    if constexpr (kSlacks > 0) {
      const Scalar eps0 = -f(kInputVariables) / hessian_(kInputVariables, kInputVariables);
      out(kInputVariables) = eps0;
      for (int k = 0; k < N * NS; ++k) {
        const Scalar gamma_u = p(kInputVariables + k) - constrained_offset_(k);
        out(kVariables + 2 * k) = gamma_u - eps0;
        out(kVariables + 2 * k + 1) = gamma_u + eps0;
      }
    } else {
      (void)f;
    }
    if constexpr (kRateRows > 0) {
      // Rate rows: u(i) - u(i-1), row 0 just u(0) (u_prev is in its bounds).
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j < NU; ++j) {
          out(kVariables + kSoftRows + i * NU + j) = p(i * NU + j) - (i > 0 ? p((i - 1) * NU + j) : Scalar(0));
        }
      }
    }
  }

  // x(0..N) for x0 and the inputs z (slack ignored), by the model recursion. Allocation-free.
  void predict(const State& x0, const Vector& z, Eigen::Matrix<Scalar, NX, N + 1>& states) const {
    states.col(0) = x0;
    for (int i = 0; i < N; ++i) {
      states.col(i + 1).noalias() = model_.A * states.col(i);
      states.col(i + 1).noalias() += model_.B * z.template segment<NU>(i * NU);
    }
  }

  // The MPC cost J of equation (2) (with the alignment's x(i) terms, the terminal weight and
  // the slack penalty) evaluated directly by simulation: an independent check of the
  // condensing, 1/2 z'Hz + f'z = J(z) - J(0). Set-up/test helper.
  [[nodiscard]] Scalar cost(const State& x0, const Vector& z, const ReferenceWindow& window,
                            const Input& u_prev = Input::Zero()) const {
    Eigen::Matrix<Scalar, NX, N + 1> x;
    predict(x0, z, x);
    Scalar j = 0;
    const int first = settings_.alignment == CostAlignment::PaperEquation ? 0 : 1;
    const int last = settings_.alignment == CostAlignment::PaperEquation ? N - 1 : N;
    for (int i = first; i <= last; ++i) {
      const State e = x.col(i) - window.col(i);
      j += e.dot(settings_.state_weight * e);
    }
    const State e = x.col(N) - window.col(N);
    j += e.dot(settings_.terminal_weight * e);
    for (int i = 0; i < N; ++i) {
      const auto u = z.template segment<NU>(i * NU);
      j += u.dot(settings_.input_weight * u);
      const Input du = u - (i == 0 ? u_prev : Input(z.template segment<NU>((i - 1) * NU)));
      j += du.dot(settings_.input_rate_weight * du);
    }
    if constexpr (kSlacks > 0) {
      const Scalar eps = z(kInputVariables);
      j += settings_.slack_linear_weight * eps + settings_.slack_quadratic_weight * eps * eps;
    }
    return j;
  }

 private:
  static void require(bool ok, const char* what) {
    if (!ok) RLMPC_THROW_DETAIL(std::invalid_argument, what, detail::message("Mpc settings: ", what));
  }

  // (Small fixed-size weights: no heap.)
  template <typename Square>
  static bool symmetric(const Square& m) {
    const Scalar scale = m.cwiseAbs().maxCoeff() + Scalar(1);
    return (m - m.transpose()).cwiseAbs().maxCoeff() <=
           Scalar(64) * std::numeric_limits<Scalar>::epsilon() * scale;
  }

  template <typename Square>
  static bool positive_semidefinite(const Square& m) {
    const Eigen::LDLT<Square> ldlt(m);
    return ldlt.info() == Eigen::Success && ldlt.isPositive();
  }

  void validate() const {
    const Settings& s = settings_;
    require(model_.A.allFinite() && model_.B.allFinite(), "model matrices must be finite");
    require(s.state_weight.allFinite() && s.terminal_weight.allFinite() &&
                s.input_weight.allFinite(),
            "weights must be finite");
    require(symmetric(s.state_weight) && positive_semidefinite(s.state_weight),
            "state weight Q must be symmetric positive semidefinite");
    require(symmetric(s.terminal_weight) && positive_semidefinite(s.terminal_weight),
            "terminal weight P must be symmetric positive semidefinite");
    require(symmetric(s.input_weight) &&
                Eigen::LLT<Eigen::Matrix<Scalar, NU, NU>>(s.input_weight).info() == Eigen::Success,
            "input weight R must be symmetric positive definite");
    for (int i = 0; i < NU; ++i) {
      require(!std::isnan(s.input_lower(i)) && !std::isnan(s.input_upper(i)) &&
                  s.input_lower(i) <= s.input_upper(i) && s.input_lower(i) < kInf &&
                  s.input_upper(i) > -kInf,
              "input bounds must satisfy lower <= upper");
    }
    for (int i = 0; i < NS; ++i) {
      require(s.constrained_states[i] >= 0 && s.constrained_states[i] < NX,
              "constrained state index out of range");
      require(!std::isnan(s.state_lower(i)) && !std::isnan(s.state_upper(i)) &&
                  s.state_lower(i) <= s.state_upper(i) && s.state_lower(i) < kInf &&
                  s.state_upper(i) > -kInf,
              "state bounds must satisfy lower <= upper");
    }
    if constexpr (NS > 0) {
      require(std::isfinite(s.slack_linear_weight) && s.slack_linear_weight >= 0,
              "slack linear weight rho_1 must be finite and >= 0");
      require(std::isfinite(s.slack_quadratic_weight) && s.slack_quadratic_weight > 0,
              "slack quadratic weight rho_2 must be finite and > 0");
    }
    require(s.input_rate_weight.allFinite() && symmetric(s.input_rate_weight) &&
                positive_semidefinite(s.input_rate_weight),
            "input rate weight S (input_rate_weight) must be finite, symmetric positive "
            "semidefinite");
    for (int i = 0; i < NU; ++i) {
      require(!std::isnan(s.input_rate_lower(i)) && !std::isnan(s.input_rate_upper(i)) &&
                  s.input_rate_lower(i) <= Scalar(0) && s.input_rate_upper(i) >= Scalar(0),
              "input rate bounds must satisfy input_rate_lower <= 0 <= input_rate_upper "
              "(not NaN)");
      require(RateBounds || (s.input_rate_lower(i) == -kInf && s.input_rate_upper(i) == kInf),
              "finite input rate bounds (input_rate_lower/input_rate_upper) need the rate rows "
              "of an Mpc<NX, NU, N, Scalar, NS, true> (RateBounds)");
    }
    require(s.max_iterations >= 0, "max_iterations must be >= 0 (0: automatic)");
    require(s.state_limit.allFinite() && (s.state_limit.array() > Scalar(0)).all() &&
                s.reference_limit.allFinite() && (s.reference_limit.array() > Scalar(0)).all(),
            "plausibility limits state_limit and reference_limit must be finite (<= 0: derived)");
  }

  // W_i, i = 1..N, per the alignment convention.
  [[nodiscard]] Eigen::Matrix<Scalar, NX, NX> step_weight(int i) const {
    const bool paper = settings_.alignment == CostAlignment::PaperEquation;
    Eigen::Matrix<Scalar, NX, NX> w = Eigen::Matrix<Scalar, NX, NX>::Zero();
    if (i < N || !paper) w += settings_.state_weight;
    if (i == N) w += settings_.terminal_weight;
    return w;
  }
  // Column c of W_i (W symmetric: also its row).
  [[nodiscard]] State step_weight_column(int i, int c) const {
    const bool paper = settings_.alignment == CostAlignment::PaperEquation;
    State w = State::Zero();
    if (i < N || !paper) w += settings_.state_weight.col(c);
    if (i == N) w += settings_.terminal_weight.col(c);
    return w;
  }

  // out = -2 Gamma' w for the stacked w = [w_1; ...; w_N] in weighted_reference_: block j sums
  // (A^d B)' w_(j+1+d) over d = 0..N-1-j, one transposed mat-vec over the Markov parameters.
  void convolve_weighted_reference(InputVector& out) const {
    for (int j = 0; j < N; ++j) {
      const int steps = N - j;
      out.template segment<NU>(j * NU).noalias() =
          Scalar(-2) * (markov_.topRows(steps * NX).transpose() *
                        weighted_reference_.segment(j * NX, steps * NX));
    }
  }

  // Entry (r, j) of the constraint matrix (constraint_matrix()).
  struct ConstraintEntry {
    const CondensedQp* qp;
    Scalar operator()(Eigen::Index r, Eigen::Index j) const {
      if (r < kSoftRows) {
        if (j == kInputVariables) return (r % 2 == 0) ? Scalar(-1) : Scalar(1);
        return qp->constrained_gamma_(r / 2, j);
      }
      const Eigen::Index rate = r - kSoftRows;  // du_(rate % NU)(rate / NU)
      if (j == rate) return Scalar(1);
      if (rate >= NU && j == rate - NU) return Scalar(-1);
      return Scalar(0);
    }
  };

  void build() {
    const auto& A = model_.A;
    const auto& B = model_.B;
    // Markov parameters A^d B, d = 0..N-1 (the blocks of Gamma).
    Eigen::Matrix<Scalar, NX, NU> column = B;
    for (int d = 0; d < N; ++d) {
      markov_.template middleRows<NX>(d * NX) = column;
      column = (A * column).eval();
    }

    // Which reference components matter: nonzero columns of some W_i.
    referenced_count_ = 0;
    Eigen::Matrix<Scalar, NX, NX> any = settings_.state_weight.cwiseAbs() +
                                        settings_.terminal_weight.cwiseAbs();
    for (int c = 0; c < NX; ++c) {
      if (any.col(c).maxCoeff() > Scalar(0)) referenced_[referenced_count_++] = c;
    }

    // H_UU = 2 (Gamma' W Gamma + Rbar), f_U's maps 2 Gamma' W Phi and -2 Gamma' W (referenced
    // columns, into K_r's storage), Phi_c and Gamma_c: block row i of Gamma (x(i+1)) is
    // [A^i B, ..., B, 0], so step i adds (A^(i-j) B)' W_(i+1) (A^(i-k) B) to block (j, k).
    hessian_.setZero();
    state_gain_.setZero();
    for (auto& block : plan_reference_) block.setZero();
    reference_.setZero(N * referenced_count_);
    Eigen::Matrix<Scalar, NX, NX> power = A;  // A^(i+1)
    for (int i = 0; i < N; ++i) {
      const Eigen::Matrix<Scalar, NX, NX> w = step_weight(i + 1);
      for (int k = 0; k <= i; ++k) {
        const Eigen::Matrix<Scalar, NX, NU> wg = w * markov(i - k);
        for (int j = 0; j <= i; ++j) {
          hessian_.template block<NU, NU>(j * NU, k * NU).noalias() += markov(i - j).transpose() * wg;
        }
      }
      const Eigen::Matrix<Scalar, NX, NX> wp = w * power;
      for (int j = 0; j <= i; ++j) {
        state_gain_.template middleRows<NU>(j * NU).noalias() += markov(i - j).transpose() * wp;
        for (int c = 0; c < referenced_count_; ++c) {
          plan_reference_[static_cast<std::size_t>(c)].template block<NU, 1>(j * NU, i).noalias() =
              Scalar(-2) * (markov(i - j).transpose() * w.col(referenced_[c]));
        }
      }
      if constexpr (NS > 0) {
        for (int s = 0; s < NS; ++s) {
          const int state = settings_.constrained_states[s];
          constrained_phi_.row(i * NS + s) = power.row(state);
          constrained_gamma_.row(i * NS + s).setZero();
          for (int j = 0; j <= i; ++j) {
            constrained_gamma_.template block<1, NU>(i * NS + s, j * NU) = markov(i - j).row(state);
          }
        }
      }
      power = (A * power).eval();
    }
    auto huu = hessian_.template topLeftCorner<kInputVariables, kInputVariables>();
    huu *= Scalar(2);
    for (int i = 0; i < N; ++i) {
      huu.template block<NU, NU>(i * NU, i * NU) += Scalar(2) * settings_.input_weight;
    }
    has_rate_weight_ = (settings_.input_rate_weight.array() != Scalar(0)).any();
    if (has_rate_weight_) {
      // 2 D' (I (x) S) D: S on the diagonal blocks (2 S but for the last), -S beside them.
      const Eigen::Matrix<Scalar, NU, NU> rate = Scalar(2) * settings_.input_rate_weight;
      for (int i = 0; i < N; ++i) {
        huu.template block<NU, NU>(i * NU, i * NU) += i + 1 < N ? Scalar(2) * rate : rate;
        if (i + 1 < N) {
          huu.template block<NU, NU>(i * NU, (i + 1) * NU) -= rate;
          huu.template block<NU, NU>((i + 1) * NU, i * NU) -= rate;
        }
      }
    }
    for (int j = 0; j < kInputVariables; ++j) {  // exactly symmetric
      for (int i = j + 1; i < kInputVariables; ++i) {
        const Scalar v = Scalar(0.5) * (huu(i, j) + huu(j, i));
        huu(i, j) = v;
        huu(j, i) = v;
      }
    }
    if constexpr (kSlacks > 0) {
      hessian_(kInputVariables, kInputVariables) = Scalar(2) * settings_.slack_quadratic_weight;
    }
    state_gain_ *= Scalar(2);
    if constexpr (!kCompactStorage) {
      reference_gain_.resize(kInputVariables, N * referenced_count_);
      for (int c = 0; c < referenced_count_; ++c) {
        reference_gain_.template middleCols<N>(c * N) =
            plan_reference_[static_cast<std::size_t>(c)].template topRows<kInputVariables>();
      }
    }

    // The unconstrained plan's maps (eps = 0): K = -H_UU^{-1} (f_U's map), solved column by
    // column with the Cholesky factor of H_UU, which lives in K_uref's storage until K_uref
    // itself is formed from it: K_uref = -H_UU^{-1} (-2 Rbar) = 2 H_UU^{-1} Rbar. With the
    // default layout each map's state rows follow: Gamma_c K (add_state_rows).
    auto factor = plan_input_reference_.template topRows<kInputVariables>();
    if (!detail::cholesky_lower(huu, factor, kInputVariables, Scalar(0))) {
      RLMPC_THROW(std::invalid_argument, "Mpc settings: the condensed Hessian is not positive definite");
    }
    const auto minus_solve = [&factor](auto&& column) {
      detail::cholesky_solve_in_place<Scalar>(factor, kInputVariables, column);
      column = -column;
    };
    const auto add_state_rows = [&](auto& map) {  // mat-vecs: no GEMM workspace on the stack
      if constexpr (!kCompactStorage && NS > 0) {
        for (int c = 0; c < map.cols(); ++c) {
          map.template bottomRows<N * NS>().col(c).noalias() =
              constrained_gamma_ * map.template topRows<kInputVariables>().col(c);
        }
      } else {
        (void)map;
      }
    };
    auto kx = plan_state_.template topRows<kInputVariables>();
    kx = state_gain_;
    for (int c = 0; c < NX; ++c) minus_solve(kx.col(c));
    if constexpr (NS > 0) {
      plan_constrained_state_ = constrained_phi_;
      for (int c = 0; c < NX; ++c) {
        plan_constrained_state_.col(c).noalias() += constrained_gamma_ * kx.col(c);
      }
      if constexpr (!kCompactStorage) plan_state_.template bottomRows<N * NS>() = plan_constrained_state_;
    }
    for (int c = 0; c < referenced_count_; ++c) {
      auto& block = plan_reference_[static_cast<std::size_t>(c)];
      for (int i = 0; i < N; ++i) minus_solve(block.template topRows<kInputVariables>().col(i));
      add_state_rows(block);
    }
    // u_prev enters f_U as -2 S u_prev (first block).
    plan_input_.setZero();
    if (has_rate_weight_) {
      plan_input_.template topRows<NU>() = Scalar(-2) * settings_.input_rate_weight;
      for (int c = 0; c < NU; ++c) minus_solve(plan_input_.template topRows<kInputVariables>().col(c));
      add_state_rows(plan_input_);
    }
    detail::invert_lower_in_place<Scalar>(factor, kInputVariables);
    detail::lower_inverse_gram_in_place<Scalar>(factor, kInputVariables);  // H_UU^{-1}
    const Eigen::Matrix<Scalar, NU, NU> two_r = Scalar(2) * settings_.input_weight;
    for (int r = 0; r < kInputVariables; ++r) {
      for (int i = 0; i < N; ++i) {
        const Eigen::Matrix<Scalar, 1, NU> row = factor.template block<1, NU>(r, i * NU) * two_r;
        factor.template block<1, NU>(r, i * NU) = row;
      }
    }
    add_state_rows(plan_input_reference_);

    lower_.setZero();
    upper_.setZero();
    for (int i = 0; i < N; ++i) {
      lower_.template segment<NU>(i * NU) = settings_.input_lower;
      upper_.template segment<NU>(i * NU) = settings_.input_upper;
    }
    if constexpr (kSlacks > 0) {
      lower_(kInputVariables) = Scalar(0);
      upper_(kInputVariables) = kInf;
    }
  }

  Model model_;
  Settings settings_;
  Eigen::Matrix<Scalar, NX * N, NU> markov_;  // [B; A B; ...; A^(N-1) B]
  Hessian hessian_;
  StateMap state_gain_;
  std::array<ReferenceMap, NX> plan_reference_;  // K_r by component (default: [K_r; S_r])
  PlanStateMap plan_state_;                   // K_x (default layout: [K_x; S_x])
  Eigen::Matrix<Scalar, N * NS, NX> plan_constrained_state_;  // S_x
  InputMap plan_input_;                       // K_u: the plan's u_prev map
  InputReferenceMap plan_input_reference_;    // K_uref
  bool has_rate_weight_ = false;
  // Gathered referenced components (scratch), capacity NX components.
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1, 0, N * NX, 1> reference_;
  std::array<bool, NX> nonzero_{};
  mutable Eigen::Matrix<Scalar, N * NX, 1> weighted_reference_;  // w_i = W_i r_i (scratch)
  mutable InputVector reference_term_;                         // f_U's reference part (scratch)
  Eigen::Matrix<Scalar, N * NS, NX> constrained_phi_;            // Phi_c
  Eigen::Matrix<Scalar, N * NS, kInputVariables> constrained_gamma_;  // Gamma_c
  Eigen::Matrix<Scalar, N * NS, 1> constrained_offset_;
  struct NotStored {};
  // -2 Gamma' W, referenced columns (default layout; compact: convolve_weighted_reference).
  [[no_unique_address]] std::conditional_t<kCompactStorage, NotStored, ReferenceGain> reference_gain_;
  Vector lower_;
  Vector upper_;
  std::array<int, NX> referenced_{};
  int referenced_count_ = 0;
};

}  // namespace rlmpc
