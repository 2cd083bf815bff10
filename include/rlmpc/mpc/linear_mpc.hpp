// Condensed linear MPC of the paper ("Model Predictive Control and Suboptimal Performance",
// equations (1)-(5)): at every control step minimise the quadratic tracking cost over the
// horizon N subject to the linear model, hard input bounds and soft state bounds, apply u(0).
// The QP (mpc/condensed_qp.hpp) is built once. A step first forms the unconstrained plan
// [U*; X_c*] from precomputed maps; if it meets every bound it is the solution (fast path, no
// solver call). Otherwise it forms the QP's linear term and row offsets, warm-starts the dense
// active-set solver (qp/active_set_solver.hpp) from the previous working set shifted by one
// step, and returns u(0) with diagnostics. Satisfies the
// Policy concept (core/policy.hpp). See docs/mpc.md.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/model/lti_model.hpp"
#include "rlmpc/model/stabilizability.hpp"
#include "rlmpc/mpc/condensed_qp.hpp"
#include "rlmpc/mpc/mpc_settings.hpp"
#include "rlmpc/qp/active_set_solver.hpp"

namespace rlmpc {

enum class MpcStatus : std::uint8_t {
  Optimal,         // the QP was solved; u(0) is its first move
  IterationLimit,  // the QP hit the iteration cap: u(0) of the best feasible plan at hand,
                   // the solver's last iterate clipped to the input bounds or the previous
                   // plan shifted by one step, each with the least slack that makes it
                   // feasible, whichever costs less (MpcStep::shifted_plan says which)
  InvalidInput,    // NaN/Inf or an implausible entry (beyond MpcSettings::state_limit /
                   // reference_limit) in the state or the reference window
  SolverFailure,   // the QP reported infeasible, not positive definite, or a numerical
                   // breakdown (QpStatus::NumericalFailure: overflow in the plan or the solve)
};

[[nodiscard]] constexpr const char* to_string(MpcStatus status) {
  switch (status) {
    case MpcStatus::Optimal: return "optimal";
    case MpcStatus::IterationLimit: return "iteration limit";
    case MpcStatus::InvalidInput: return "invalid input";
    case MpcStatus::SolverFailure: return "solver failure";
  }
  return "unknown";
}

[[nodiscard]] constexpr PolicyStatus to_policy_status(MpcStatus status) {
  switch (status) {
    case MpcStatus::Optimal: return PolicyStatus::Ok;
    case MpcStatus::IterationLimit: return PolicyStatus::IterationLimit;
    case MpcStatus::InvalidInput: return PolicyStatus::InvalidInput;
    case MpcStatus::SolverFailure: return PolicyStatus::SolverFailure;
  }
  return PolicyStatus::SolverFailure;
}

// Diagnostics of one control step. u is zero unless status is Optimal or IterationLimit.
template <typename Scalar, int NU>
struct MpcStep {
  Eigen::Matrix<Scalar, NU, 1> u = Eigen::Matrix<Scalar, NU, 1>::Zero();
  MpcStatus status = MpcStatus::InvalidInput;
  QpStatus qp_status = QpStatus::InvalidInput;
  int iterations = 0;          // QP working-set changes
  int active_bounds = 0;       // active input bounds (and slack bound) at the solution
  int active_constraints = 0;  // active soft state rows
  Scalar slack = Scalar(0);    // eps: how far the predicted states exceed their bounds
  Scalar objective = Scalar(0);  // 1/2 z'Hz + f'z (the cost J up to a constant); 0 on the
                                 // fast path, which does not form f
  bool unconstrained = false;    // fast path: the unconstrained plan was feasible, no QP solve
  bool shifted_plan = false;     // IterationLimit: u is from the previous plan shifted (else
                                 // from the clipped last iterate)
};

// RateBounds: the QP carries the N NU rows of the input-rate bounds (mpc_settings.hpp); a
// compile-time choice so that the default Mpc's QP, solver sizes and results stay exactly those
// without rate terms (docs/mpc.md, "Input-rate terms").
template <int NX, int NU, int N, typename ScalarType = double, int NS = 1, bool RateBounds = false>
class Mpc {
 public:
  using Scalar = ScalarType;
  using Problem = CondensedQp<NX, NU, N, Scalar, NS, RateBounds>;
  using Solver = ActiveSetSolver<Problem::kVariables, Problem::kRows, Scalar>;
  using Model = DiscreteLtiModel<NX, NU, Scalar>;
  using Settings = MpcSettings<NX, NU, Scalar, NS>;
  using State = Eigen::Matrix<Scalar, NX, 1>;
  using Input = Eigen::Matrix<Scalar, NU, 1>;
  using ReferenceWindow = Eigen::Matrix<Scalar, NX, N + 1>;
  using Trajectory = Eigen::Matrix<Scalar, NX, N + 1>;
  using Vector = typename Problem::Vector;
  using RowVector = typename Problem::RowVector;
  using Step = MpcStep<Scalar, NU>;
  using InputSequence = typename Problem::InputVector;  // [u(0); ...; u(N-1)]
  using SoftBounds = typename Problem::SoftBounds;
  static constexpr int kStates = NX;
  static constexpr int kInputs = NU;
  static constexpr int kHorizon = N;
  static constexpr int kVariables = Problem::kVariables;
  static constexpr int kRows = Problem::kRows;
  static constexpr int kBounds = Problem::kVariables;

  // Condenses the problem and factorizes H inside the solver. Throws std::invalid_argument on
  // invalid settings (see CondensedQp) or a model that is not stabilisable (unless
  // settings.require_stabilizable is false; model/stabilizability.hpp), and
  // std::runtime_error if the solver rejects H or A.
  Mpc(const Model& model, const Settings& settings);

  // One control step: u(0) of the MPC for the state x and the reference window (column i =
  // reference at t_k + i Ts). Never allocates or throws.
  Step step(const State& x, const ReferenceWindow& window) noexcept;

  // The same step for a caller that forms the reference's contributions itself (Drmpc folds
  // its regeneration into them): `plan_reference` = [K_r R; Gamma_c K_r R] (the reference's
  // part of the plan [U*; X_c*], see CondensedQp), `f_reference` = the reference part of f_U
  // (CondensedQp::reference_linear_term) of the same R: the solver takes the plan
  // as the QP's unconstrained minimum (terms of two different R solve another QP). Both must be
  // finite, x plausible; the caller checks its own reference against settings().reference_limit.
  Step step_with_reference_terms(const State& x, const typename Problem::Prediction& plan_reference,
                                 const typename Problem::InputVector& f_reference) noexcept;

  // The step of the offset-free MPC (mpc/offset_free_mpc.hpp), in deviation variables
  // x~ = x - x_shift, u~ = u - u_shift: the MPC for the state x~ and the window, with the input
  // bounds shifted to [u_min - u_shift, u_max - u_shift], the soft bounds of component c to
  // [x_min - x_shift(c), x_max - x_shift(c)], and, if `input_reference` is given, the input
  // cost (u~(i) - u_ref(i))' R (...) instead of u~(i)' R u~(i). Returns u~(0); last_input() is
  // in the same deviation variables (the caller sets it). All inputs must be finite, x~ and the
  // window plausible. Never allocates or throws.
  Step step_deviation(const State& x, const ReferenceWindow& window, const Input& u_shift,
                      const State& x_shift, const InputSequence* input_reference) noexcept;

  // u(-1) of the rate terms: the u of the last Ok step, 0 after any other step or reset() (what
  // the loop applies then). A caller that applies something else (a supervisor's recovery, RL +
  // MPC's residual) sets it before the next step.
  [[nodiscard]] const Input& last_input() const noexcept { return last_input_; }
  void set_last_input(const Input& u) noexcept { last_input_ = u; }

  // The Policy entry point: step() reduced to u and a PolicyStatus.
  PolicyAction<Scalar, NU> act(const State& x, const ReferenceWindow& window) noexcept {
    const Step s = step(x, window);
    return {s.u, to_policy_status(s.status)};
  }

  // The validity range (MpcSettings::state_limit, reference_limit; docs/mpc.md
  // "Plausibility"): false for NaN/Inf or an entry beyond its limit. O(NX) and O(NX (N + 1)).
  [[nodiscard]] bool plausible_state(const State& x) const noexcept {
    return (x.array().abs() <= problem_.settings().state_limit.array()).all();
  }
  [[nodiscard]] bool plausible_window(const ReferenceWindow& window) const noexcept {
    // One branch-free pass, column by column against the NX limits (finite, checked at
    // construction: NaN fails the comparison, +-inf exceeds them; a comparison's all() would be
    // a scalar loop with an exit per entry).
    const Scalar* w = window.data();
    const State& limit = problem_.settings().reference_limit;
    unsigned bad = 0;
    for (int c = 0; c <= N; ++c) {
      for (int i = 0; i < NX; ++i) bad |= static_cast<unsigned>(!(std::abs(w[c * NX + i]) <= limit(i)));
    }
    return bad == 0;
  }

  // Forgets the warm start (start of a new run).
  void reset() noexcept {
    has_solution_ = false;
    solution_.setZero();
    bound_multipliers_.setZero();
    row_multipliers_.setZero();
    fast_path_multipliers_ = false;
    last_state_.setZero();
    last_input_.setZero();
    bound_set_.fill(ConstraintState::Inactive);
    row_set_.fill(ConstraintState::Inactive);
    solver_.reset_working_set();
  }

  [[nodiscard]] const Problem& problem() const { return problem_; }
  [[nodiscard]] const Settings& settings() const { return problem_.settings(); }
  [[nodiscard]] const Solver& solver() const { return solver_; }
  // z = [u(0); ...; u(N-1); eps] of the last successful step, its multipliers (the solver's
  // convention H z + f + y_b + A' y_c = 0, y >= 0 at an active upper bound, <= 0 at a lower)
  // and working set; also after a fast-path step, which does not call the solver.
  [[nodiscard]] const Vector& solution() const { return solution_; }
  [[nodiscard]] const Vector& bound_multipliers() const { return bound_multipliers_; }
  [[nodiscard]] const RowVector& constraint_multipliers() const { return row_multipliers_; }
  [[nodiscard]] std::span<const ConstraintState> bound_states() const { return bound_set_; }
  [[nodiscard]] std::span<const ConstraintState> constraint_states() const { return row_set_; }
  // The last step's predicted states x(0..N) (x(0) = the measured state). Allocation-free.
  void predicted_trajectory(Trajectory& states) const {
    problem_.predict(last_state_, solution_, states);
  }

 private:
  Step invalid() noexcept {
    Step out;
    out.status = MpcStatus::InvalidInput;
    has_solution_ = false;
    last_input_.setZero();
    return out;
  }

  // The bounds in force: the settings' (step) or shifted ones (step_deviation).
  void use_settings_bounds() noexcept {
    if (!shifted_) return;
    input_lower_ = problem_.settings().input_lower;
    input_upper_ = problem_.settings().input_upper;
    state_lower_ = problem_.settings().state_lower;
    state_upper_ = problem_.settings().state_upper;
    variable_lower_ = problem_.lower_bounds();
    variable_upper_ = problem_.upper_bounds();
    shifted_ = false;
  }
  void use_shifted_bounds(const Input& u_shift, const State& x_shift) noexcept {
    input_lower_ = problem_.settings().input_lower - u_shift;
    input_upper_ = problem_.settings().input_upper - u_shift;
    for (int s = 0; s < NS; ++s) {
      const Scalar shift = x_shift(problem_.settings().constrained_states[static_cast<std::size_t>(s)]);
      state_lower_(s) = problem_.settings().state_lower(s) - shift;
      state_upper_(s) = problem_.settings().state_upper(s) - shift;
    }
    for (int i = 0; i < N; ++i) {
      variable_lower_.template segment<NU>(i * NU) = input_lower_;
      variable_upper_.template segment<NU>(i * NU) = input_upper_;
    }
    shifted_ = true;
  }

  // With plan_ = [U*; X_c*] formed: the fast path if it is feasible, else f, the row bounds and
  // the warm-started solver.
  // plan_ and f_ come from the same maps of the same reference (step(), step_deviation: rate and
  // input-reference parts added to both alike; step_with_reference_terms: the caller's M_r R and
  // F_r R of one R), so the solver takes its unconstrained values from the plan
  // (CondensedQp::unconstrained_values). Not only cheaper: in float, the solver's own values
  // [H^{-1}; A H^{-1}] (-f) cancel terms of |f| ~ 1e4 |z0| (the paper's QUBE QP) and were off
  // by 1.7e-2 rad in the predicted states, a thousand times the feasibility tolerance, against
  // 1.2e-4 from the plan: the float DRMPC's QPs, which took that path, ended NumericalFailure
  // (docs/reliability.md, "numerics (float)").
  template <typename FormLinearTerm>
  Step finish_step(const State& x, FormLinearTerm&& form_linear_term, bool states_formed = false) noexcept {
    Step out;
    last_state_ = x;
    if (!states_formed) problem_.complete_plan(x, plan_);  // X_c* from U*, after every input term
    // A plan that meets finite bounds everywhere is finite; only with an infinite bound does
    // the fast path need its own finiteness check (so the paper's design pays nothing for it).
    const bool feasible =
        problem_.plan_feasible(plan_, input_lower_, input_upper_, state_lower_, state_upper_,
                               last_input_) &&
        (bounds_finite_ || plan_finite());
    if (!feasible && !plan_finite()) {
      // Plausible but overflowing data (limits configured near the floating-point range): a
      // numerical breakdown, never a solution.
      out.status = MpcStatus::SolverFailure;
      out.qp_status = QpStatus::NumericalFailure;
      has_solution_ = false;
      last_input_.setZero();
      return out;
    }
    if (feasible) {
      // Unconstrained optimum with eps = 0: only the bound eps >= 0 is active, with multiplier
      // -rho_1 (stationarity in eps: 2 rho_2 0 + rho_1 + y = 0).
      solution_.template head<Problem::kInputVariables>() =
          plan_.template head<Problem::kInputVariables>();
      if constexpr (Problem::kSlacks > 0) solution_(Problem::kInputVariables) = Scalar(0);
      // The multipliers and states of every fast-path step are the same: written once after any
      // other step (a fast-path step after another skips these 150 stores).
      if (!fast_path_multipliers_) {
        bound_multipliers_.setZero();
        row_multipliers_.setZero();
        bound_set_.fill(ConstraintState::Inactive);
        row_set_.fill(ConstraintState::Inactive);
        if constexpr (Problem::kSlacks > 0) {
          bound_multipliers_(Problem::kInputVariables) = -problem_.settings().slack_linear_weight;
          bound_set_[Problem::kInputVariables] = ConstraintState::AtLower;
        }
        fast_path_multipliers_ = true;
      }
      out.u = solution_.template head<NU>();
      out.status = MpcStatus::Optimal;
      out.qp_status = QpStatus::Optimal;
      out.unconstrained = true;
      out.active_bounds = Problem::kSlacks;
      has_solution_ = true;
      last_input_ = out.u;
      return out;
    }
    form_linear_term(x, f_);
    problem_.add_rate_terms(last_input_, f_);
    problem_.row_bounds(x, state_lower_, state_upper_, last_input_, lower_rows_, upper_rows_);
    if (problem_.settings().warm_start && has_solution_) {
      shift_working_set();
    } else {
      solver_.reset_working_set();
    }
    problem_.unconstrained_values(plan_, f_, unconstrained_values_);
    const QpResult<Scalar> r = solver_.solve_from_unconstrained(
        unconstrained_values_, f_, variable_lower_, variable_upper_, lower_rows_, upper_rows_);
    out.qp_status = r.status;
    out.iterations = r.iterations;
    out.active_bounds = r.active_bounds;
    out.active_constraints = r.active_constraints;
    out.objective = r.objective;
    switch (r.status) {
      case QpStatus::Optimal: out.status = MpcStatus::Optimal; break;
      case QpStatus::IterationLimit: out.status = MpcStatus::IterationLimit; break;
      case QpStatus::InvalidInput: out.status = MpcStatus::InvalidInput; break;
      default: out.status = MpcStatus::SolverFailure; break;
    }
    if (out.status == MpcStatus::Optimal || out.status == MpcStatus::IterationLimit) {
      if (out.status == MpcStatus::Optimal) {
        solution_ = solver_.solution();
      } else {
        out.shifted_plan = feasible_fallback();
        out.objective = fallback_objective_;
      }
      bound_multipliers_ = solver_.bound_multipliers();
      row_multipliers_ = solver_.constraint_multipliers();
      fast_path_multipliers_ = false;
      const auto bounds = solver_.bound_states();
      std::copy(bounds.begin(), bounds.end(), bound_set_.begin());
      if constexpr (kRows > 0) {
        const auto rows = solver_.constraint_states();
        std::copy(rows.begin(), rows.end(), row_set_.begin());
      }
      out.u = solution_.template head<NU>().cwiseMax(input_lower_).cwiseMin(input_upper_);
      if constexpr (Problem::kSlacks > 0) out.slack = solution_(Problem::kInputVariables);
      // A capped step's working set is dual feasible: the next step warm-starts from it.
      has_solution_ = true;
    } else {
      has_solution_ = false;
    }
    // u(-1) of the next step: what the loop applies (u only on Ok, else 0 V).
    if (out.status == MpcStatus::Optimal) {
      last_input_ = out.u;
    } else {
      last_input_.setZero();
    }
    return out;
  }

  // IterationLimit: solution_ = the cheaper of two feasible plans, (a) the solver's last
  // iterate with U clipped to the input bounds and (b) the previous plan (if any) shifted by
  // one step (u(N-1) repeated), each with the least slack eps that satisfies every soft row.
  // Returns true if (b) was taken. O(NC NV + NV^2) per candidate, allocation-free.
  bool feasible_fallback() noexcept {
    candidate_ = solver_.solution();
    Scalar best = make_feasible(candidate_);
    bool shifted = false;
    if (has_solution_) {
      Vector& previous = fallback_;
      for (int i = 0; i + 1 < N; ++i) {
        previous.template segment<NU>(i * NU) = solution_.template segment<NU>((i + 1) * NU);
      }
      previous.template segment<NU>((N - 1) * NU) = solution_.template segment<NU>((N - 1) * NU);
      const Scalar cost = make_feasible(previous);
      if (cost < best) {
        best = cost;
        shifted = true;
        candidate_ = previous;
      }
    }
    solution_ = candidate_;
    fallback_objective_ = best;
    return shifted;
  }

  // Clips z's inputs to their bounds (with RateBounds: step by step also into
  // [u(i-1) + du_min, u(i-1) + du_max]; +inf if that interval and the box do not meet), sets its
  // slack to the least that meets every soft row (rows are a'U - eps <= ub or a'U + eps >= lb,
  // A's slack column is -1 / +1) and returns 1/2 z'Hz + f'z (+inf if not finite).
  Scalar make_feasible(Vector& z) const noexcept {
    for (int i = 0; i < N; ++i) {
      Input lo = input_lower_;
      Input hi = input_upper_;
      if constexpr (RateBounds) {
        const Input previous = i == 0 ? last_input_ : Input(z.template segment<NU>((i - 1) * NU));
        lo = lo.cwiseMax(previous + problem_.settings().input_rate_lower);
        hi = hi.cwiseMin(previous + problem_.settings().input_rate_upper);
        if (!(lo.array() <= hi.array()).all()) return std::numeric_limits<Scalar>::infinity();
      }
      z.template segment<NU>(i * NU) = z.template segment<NU>(i * NU).cwiseMax(lo).cwiseMin(hi);
    }
    if constexpr (Problem::kSlacks > 0) {
      constexpr int kU = Problem::kInputVariables;
      Scalar eps = Scalar(0);
      for (int r = 0; r < Problem::kSoftRows; ++r) {
        // Soft row r: Gamma_c row r / 2 times U, -+ eps (A's slack column).
        const Scalar value =
            problem_.constrained_forced_response().row(r / 2).dot(z.template head<kU>());
        eps = std::max(eps, std::max(value - upper_rows_(r), lower_rows_(r) - value));
      }
      z(kU) = eps;
    }
    const Scalar cost = Scalar(0.5) * z.dot(problem_.hessian() * z) + f_.dot(z);
    return std::isfinite(cost) ? cost : std::numeric_limits<Scalar>::infinity();
  }

  // The previous step's working set, one step later: the constraint on u(i + 1) (or on
  // x(i + 2)) becomes the guess for u(i) (x(i + 1)); the new last step starts inactive.
  void shift_working_set() noexcept {
    for (int i = 0; i + 1 < N; ++i) {
      for (int j = 0; j < NU; ++j) bound_guess_[i * NU + j] = bound_set_[(i + 1) * NU + j];
    }
    for (int j = 0; j < NU; ++j) bound_guess_[(N - 1) * NU + j] = ConstraintState::Inactive;
    if constexpr (Problem::kSlacks > 0) {
      bound_guess_[Problem::kInputVariables] = bound_set_[Problem::kInputVariables];
    }
    if constexpr (Problem::kSoftRows > 0) {
      constexpr int kSoft = Problem::kSoftRows;
      constexpr int kBlock = 2 * NS;  // rows of one prediction step
      for (int r = 0; r + kBlock < kSoft; ++r) row_guess_[r] = row_set_[r + kBlock];
      for (int r = kSoft - kBlock; r < kSoft; ++r) row_guess_[r] = ConstraintState::Inactive;
    }
    if constexpr (Problem::kRateRows > 0) {
      constexpr int kSoft = Problem::kSoftRows;
      for (int r = kSoft; r + NU < kRows; ++r) row_guess_[r] = row_set_[r + NU];
      for (int r = kRows - NU; r < kRows; ++r) row_guess_[r] = ConstraintState::Inactive;
    }
    solver_.set_working_set(std::span<const ConstraintState>(bound_guess_),
                            std::span<const ConstraintState>(row_guess_));
  }

  [[nodiscard]] bool plan_finite() const noexcept {
    return plan_.array().abs().template maxCoeff<Eigen::PropagateNaN>() <= std::numeric_limits<Scalar>::max();
  }

  Problem problem_;
  bool bounds_finite_ = false;  // every input and soft state bound finite
  Vector f_ = Vector::Zero();
  RowVector lower_rows_ = RowVector::Zero();
  RowVector upper_rows_ = RowVector::Zero();
  Vector solution_ = Vector::Zero();
  Vector candidate_ = Vector::Zero();  // IterationLimit fallback scratch
  Vector fallback_ = Vector::Zero();
  Scalar fallback_objective_ = Scalar(0);
  Vector bound_multipliers_ = Vector::Zero();
  RowVector row_multipliers_ = RowVector::Zero();
  typename Problem::Prediction plan_ = Problem::Prediction::Zero();
  typename Solver::ItemValues unconstrained_values_ = Solver::ItemValues::Zero();  // [z0; A z0]
  std::array<ConstraintState, kBounds> bound_set_{};
  std::array<ConstraintState, kRows> row_set_{};
  bool fast_path_multipliers_ = false;  // the four above hold a fast-path step's values
  State last_state_ = State::Zero();
  Input last_input_ = Input::Zero();  // u(-1) of the rate terms
  // The bounds in force (settings' or shifted, see use_settings_bounds / use_shifted_bounds).
  bool shifted_ = true;
  Input input_lower_ = Input::Zero();
  Input input_upper_ = Input::Zero();
  SoftBounds state_lower_ = SoftBounds::Zero();
  SoftBounds state_upper_ = SoftBounds::Zero();
  Vector variable_lower_ = Vector::Zero();
  Vector variable_upper_ = Vector::Zero();
  std::array<ConstraintState, kBounds> bound_guess_{};
  std::array<ConstraintState, kRows> row_guess_{};
  bool has_solution_ = false;
  // Last: the fast path's vectors (plan_ above) keep their offsets from the problem's maps
  // whatever the solver's size. Where they lie relative to the maps the step reads changes its
  // speed: with the solver before them, a 408-B solver member made the fast path x1.02-1.03
  // slower, the solver not even called (docs/qp.md "Session 20").
  Solver solver_{};
};

// The entry points are defined outside the class (not implicitly inline), so that a program
// that defines RLMPC_EXTERN_TEMPLATES compiles them once, in the translation unit that includes
// rlmpc/instantiate_templates.hpp, instead of in every file that uses the common QUBE size
// (docs/architecture.md, "Build time"). The private helpers they call stay in the class: they
// are instantiated only where these are.
template <int NX, int NU, int N, typename ScalarType, int NS, bool RateBounds>
Mpc<NX, NU, N, ScalarType, NS, RateBounds>::Mpc(const Model& model, const Settings& settings)
    : problem_(model, settings) {
  if (settings.require_stabilizable) {
    if (const auto part = uncontrollable_unstable_part(model)) {
      RLMPC_THROW(std::invalid_argument, detail::message(
          "Mpc: the model (A, B) is not stabilisable: the input cannot move a part of the state "
          "of dimension ", part->dimension, " whose spectral radius ", part->spectral_radius,
          " is >= 1; set MpcSettings::require_stabilizable = false to accept it"));
    }
  }
  bounds_finite_ = problem_.settings().input_lower.allFinite() &&
                   problem_.settings().input_upper.allFinite() &&
                   problem_.settings().state_lower.allFinite() &&
                   problem_.settings().state_upper.allFinite();
  if (solver_.set_hessian(problem_.hessian()) != QpStatus::Optimal) {
    RLMPC_THROW(std::runtime_error, "Mpc: the condensed Hessian is not positive definite");
  }
  if constexpr (kRows > 0) {
    if (solver_.set_constraints(problem_.constraint_matrix()) != QpStatus::Optimal) {
      RLMPC_THROW(std::runtime_error, "Mpc: the solver rejected the constraint matrix");
    }
  }
  solver_.settings().max_iterations = settings.max_iterations;
  use_settings_bounds();
  reset();
}

template <int NX, int NU, int N, typename ScalarType, int NS, bool RateBounds>
auto Mpc<NX, NU, N, ScalarType, NS, RateBounds>::step(const State& x, const ReferenceWindow& window) noexcept
    -> Step {
  if (!plausible_state(x) || !plausible_window(window)) return invalid();
  if ((RateBounds || problem_.has_rate_weight()) && !last_input_.allFinite()) return invalid();
  use_settings_bounds();
  problem_.gather_reference(window);
  problem_.unconstrained_plan(x, plan_);
  problem_.add_rate_plan(last_input_, plan_);
  return finish_step(
      x, [this](const State& state, Vector& f) { problem_.linear_term_gathered(state, f); });
}

template <int NX, int NU, int N, typename ScalarType, int NS, bool RateBounds>
auto Mpc<NX, NU, N, ScalarType, NS, RateBounds>::step_deviation(
    const State& x, const ReferenceWindow& window, const Input& u_shift, const State& x_shift,
    const InputSequence* input_reference) noexcept -> Step {
  if (!plausible_state(x) || !plausible_window(window) || !u_shift.allFinite() ||
      !x_shift.allFinite() || !last_input_.allFinite() ||
      (input_reference != nullptr && !input_reference->allFinite())) {
    return invalid();
  }
  use_shifted_bounds(u_shift, x_shift);
  problem_.gather_reference(window);
  problem_.unconstrained_plan(x, plan_);
  problem_.add_rate_plan(last_input_, plan_);
  if (input_reference != nullptr) problem_.add_input_reference_plan(*input_reference, plan_);
  return finish_step(x, [this, input_reference](const State& state, Vector& f) {
    problem_.linear_term_gathered(state, f);
    if (input_reference != nullptr) problem_.add_input_reference_terms(*input_reference, f);
  });
}

template <int NX, int NU, int N, typename ScalarType, int NS, bool RateBounds>
auto Mpc<NX, NU, N, ScalarType, NS, RateBounds>::step_with_reference_terms(
    const State& x, const typename Problem::Prediction& plan_reference,
    const typename Problem::InputVector& f_reference) noexcept -> Step {
  if (!plausible_state(x) || !plan_reference.allFinite() || !f_reference.allFinite()) {
    return invalid();
  }
  use_settings_bounds();
  // The maps' stored rows (core/storage_layout.hpp): with the default layout the whole plan.
  constexpr int kStored = Problem::kPlanRows;
  plan_.template head<kStored>().noalias() = problem_.unconstrained_state_map() * x;
  plan_.template head<kStored>() += plan_reference.template head<kStored>();
  // Compact layout: without rate terms the caller's folded states are the plan's (S_x x +
  // Gamma_c K_r R: a few columns for the DRMPC instead of the N NS x N NU Gamma_c U*); with them
  // complete_plan forms the states from the inputs (the u_prev term changes them too).
  bool states_formed = true;
  if constexpr (Problem::kPredictions > kStored) {
    constexpr int kU = Problem::kInputVariables;
    states_formed = !problem_.has_rate_weight();
    if (states_formed) {
      plan_.template tail<Problem::kPredictions - kU>().noalias() = problem_.constrained_state_map() * x;
      plan_.template tail<Problem::kPredictions - kU>() += plan_reference.template tail<Problem::kPredictions - kU>();
    }
  }
  problem_.add_rate_plan(last_input_, plan_);
  return finish_step(
      x,
      [this, &f_reference](const State& state, Vector& f) {
        f.template head<Problem::kInputVariables>().noalias() = problem_.state_gain() * state;
        f.template head<Problem::kInputVariables>() += f_reference;
        if constexpr (Problem::kSlacks > 0) {
          f(Problem::kInputVariables) = problem_.settings().slack_linear_weight;
        }
      },
      states_formed);
}

}  // namespace rlmpc

#if defined(RLMPC_EXTERN_TEMPLATES)
// The paper's MPC for the QUBE (double); compiled in rlmpc/instantiate_templates.hpp.
extern template class rlmpc::Mpc<4, 1, 50, double, 1>;
#endif
