// Dense dual active-set QP solver (Goldfarb-Idnani) for the MPC's online QP (paper: "Model
// Predictive Control and Suboptimal Performance", the QP behind equations (2)-(4)):
//
//   minimize 1/2 z'Hz + f'z   subject to   lb <= z <= ub,   lbA <= A z <= ubA,
//
// with H symmetric positive definite and constant between solves (as in a linear MPC), while
// f and all bounds change every solve. Entries may be +-inf; lb == ub and lbA == ubA are
// equalities. Sizes are compile-time (NV variables, NC general rows) or Eigen::Dynamic.
//
// Method (details and the reasoning in docs/qp.md). Every constraint is written as n'z >= b
// (a lower bound has n = a, an upper bound n = -a). Goldfarb and Idnani (1983) start from the
// unconstrained minimum z0 = -H^{-1} f, keep the working set W dual feasible (multipliers
// u >= 0 with H z + f = N_W u), and repeatedly add the most violated constraint, taking a dual
// step and dropping working-set members whose multipliers would turn negative. Their
// factorization is J'N_W = [R; 0] with J J' = H^{-1}; R is the Cholesky factor of the working
// set's dual Hessian N_W' H^{-1} N_W. Because H and A are constant, set-up precomputes the
// Gram matrix G = N' H^{-1} N of ALL bounds and rows once; then every quantity of a GI
// iteration (the d1 = R^{-T} N_W' H^{-1} n_p of the entering constraint, the squared length of
// the primal step direction, the dual direction r = R^{-1} d1, and the new constraint values)
// is read from G, and a working-set change costs O(q^2) (append a column to R, or delete one
// and restore the triangle with Givens rotations) instead of the O(n^2) rotations of J.
// Bounds are unit normals: their columns of G are [H^{-1}; A H^{-1}]. G is stored by columns,
// the bounds' ones and the rows' ones [H^{-1} A'; A H^{-1} A'], (NV + NC)^2 scalars, each
// column contiguous; with the compact layout (core/storage_layout.hpp, the Cortex-M build) the
// rows' columns keep only A H^{-1} A' and read H^{-1} A' transposed from the bounds' columns
// (update_gram): (NV + NC) NV + NC^2 scalars. Where Eigen vectorizes, the columns are padded to
// whole packets, and the default layout keeps a padded copy of H^{-1} for the refinement and A by
// blocks of columns for the verification (docs/qp.md, "Session 19").
// A solve with an empty working set whose unconstrained minimum is feasible costs one
// (NV + NC) x NV mat-vec [z0; A z0] = -G(:, bounds) f plus the feasibility scan.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "rlmpc/core/error.hpp"
#include "rlmpc/core/storage_layout.hpp"
#include "rlmpc/detail/in_place_cholesky.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/detail/packet_rows.hpp"
#include "rlmpc/qp/constraint_state.hpp"
#include "rlmpc/qp/qp_settings.hpp"
#include "rlmpc/qp/qp_status.hpp"

namespace rlmpc {
namespace detail {

// Fixed-size Eigen storage when it fits Eigen's limit for fixed-size objects, otherwise heap
// storage that the solver's constructor sizes once (so large fixed problems still compile).
template <typename Scalar, int Rows, int Cols>
using QpMatrixStorage = std::conditional_t<
    (Rows != Eigen::Dynamic && Cols != Eigen::Dynamic &&
     static_cast<long long>(Rows) * Cols * static_cast<long long>(sizeof(Scalar)) <=
         EIGEN_STACK_ALLOCATION_LIMIT),
    Eigen::Matrix<Scalar, Rows, Cols>, Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>;

template <typename T, int N>
using QpArray =
    std::conditional_t<N == Eigen::Dynamic, std::vector<T>, std::array<T, (N == Eigen::Dynamic ? 0 : N)>>;

template <typename T, std::size_t N>
void qp_array_init(std::array<T, N>& a, int /*size*/, T value) {
  a.fill(value);
}
template <typename T>
void qp_array_init(std::vector<T>& a, int size, T value) {
  a.assign(static_cast<std::size_t>(size), value);
}

}  // namespace detail

template <int NV, int NC, typename Scalar = double>
class ActiveSetSolver {
  static_assert(std::is_floating_point_v<Scalar>, "ActiveSetSolver needs a floating-point Scalar");
  static_assert(NV == Eigen::Dynamic || NV >= 1, "NV must be positive or Eigen::Dynamic");
  static_assert(NC == Eigen::Dynamic || NC >= 0, "NC must be non-negative or Eigen::Dynamic");

 public:
  static constexpr bool kDynamic = NV == Eigen::Dynamic || NC == Eigen::Dynamic;
  // Bounds and rows together: item c < NV is the bound on z_c, item NV + i is row i of A.
  static constexpr int kItems = kDynamic ? Eigen::Dynamic : NV + NC;

  using Vector = Eigen::Matrix<Scalar, NV, 1>;
  using RowVector = Eigen::Matrix<Scalar, NC, 1>;
  using Hessian = Eigen::Matrix<Scalar, NV, NV>;
  using ConstraintMatrix = Eigen::Matrix<Scalar, NC, NV>;
  using Settings = QpSettings<Scalar>;
  using Result = QpResult<Scalar>;
  // Values of all items, bounds first: [z; A z].
  using ItemValues = Eigen::Matrix<Scalar, kItems, 1>;

  // Fixed sizes. All storage lives in the object (a Gram block goes to the heap, allocated
  // here, only when it exceeds Eigen's fixed-size limit, EIGEN_STACK_ALLOCATION_LIMIT); set-up
  // (set_hessian, set_constraints) then works in place, without heap or large stack temporaries.
  ActiveSetSolver()
    requires(!kDynamic)
      : ActiveSetSolver(NV, NC) {}

  // Run-time sizes (also accepted for fixed sizes if they match). Reserves all memory; throws
  // std::invalid_argument on negative sizes or a mismatch with a fixed size.
  ActiveSetSolver(int num_variables, int num_constraints)
      : n_(num_variables), m_(num_constraints) {
    if (n_ < 1 || m_ < 0) {
      RLMPC_THROW(std::invalid_argument, "ActiveSetSolver: need num_variables >= 1 and num_constraints >= 0");
    }
    if ((NV != Eigen::Dynamic && n_ != NV) || (NC != Eigen::Dynamic && m_ != NC)) {
      RLMPC_THROW(std::invalid_argument,
          detail::message("ActiveSetSolver: sizes ", n_, ", ", m_, " differ from the compile-time sizes"));
    }
    const int items = n_ + m_;
    H_.setZero(padded(n_), n_);
    At_.setZero(n_, m_);
    if constexpr (!kCompactStorage) {
      inverse_hessian_.setZero(padded(n_), n_);
      a_blocks_.setZero(padded(m_) * kBlockColumns * blocks(n_), 1);
      detail::qp_array_init(block_start_, blocks(n_), 0);
      az_.setZero(padded(m_));
    }
    gram_bounds_.setZero(padded(items), n_);
    gram_rows_.setZero(padded(row_top() + m_), m_);
    R_.setZero(n_, n_);
    inv_norm_.setOnes(items);
    g_.setZero(items);
    lo_.setZero(items);
    up_.setZero(items);
    limit_lo_.setZero(items);
    limit_up_.setZero(items);
    verify_lo_.setZero(items);
    verify_up_.setZero(items);
    below_.setZero(items);
    above_.setZero(items);
    y_.setZero(items);
    u_.setZero(n_);
    b_.setZero(n_);
    work_.setZero(n_);
    dir_.setZero(n_);
    inverse_diagonal_.setZero(n_);
    x_.setZero(n_);
    rho_.setZero(n_);
    w_.setZero(padded(n_));
    y_b_.setZero(n_);
    y_c_.setZero(m_);
    detail::qp_array_init(active_, n_, 0);
    detail::qp_array_init(sign_, n_, Scalar(1));
    detail::qp_array_init(equality_, n_, std::uint8_t{0});
    detail::qp_array_init(in_set_, items, std::uint8_t{0});
    detail::qp_array_init(bound_states_, n_, ConstraintState::Inactive);
    detail::qp_array_init(row_states_, m_, ConstraintState::Inactive);
    constraints_ready_ = (m_ == 0);
  }

  [[nodiscard]] int num_variables() const { return n_; }
  [[nodiscard]] int num_constraints() const { return m_; }

  // Set-up: factorizes H = L L' once and keeps what every later solve needs (H^{-1} inside the
  // Gram matrix). H must be finite (else InvalidInput), symmetric to 1e4 eps relative to its
  // largest entry, and numerically positive definite (else NotPositiveDefinite). Returns
  // Optimal on success. Keeps the working set, so a changed H still warm-starts.
  QpStatus set_hessian(const Hessian& H) {
    hessian_status_ = check_and_factorize(H);
    if (hessian_status_ == QpStatus::Optimal) {
      hessian() = H;
      hessian_norm_ = H.cwiseAbs().rowwise().sum().maxCoeff();
    }
    if (hessian_status_ == QpStatus::Optimal && constraints_ready_) update_gram(true);
    return hessian_status_;
  }

  // Set-up: the general rows A (NC x NV). InvalidInput if A has NaN/Inf entries.
  // Any Eigen expression of that size (e.g. the MPC's constraint_matrix(), formed entry by
  // entry into A' here, without a temporary).
  template <typename Derived>
  QpStatus set_constraints(const Eigen::MatrixBase<Derived>& A) {
    if (A.rows() != m_ || A.cols() != n_ || !A.allFinite()) {
      constraints_ready_ = (m_ == 0);
      return QpStatus::InvalidInput;
    }
    if constexpr (NC != 0) {
      At_ = A.transpose();
      if constexpr (!kCompactStorage) store_row_blocks();
      for (int i = 0; i < m_; ++i) {
        const Scalar norm = At_.col(i).norm();
        inv_norm_(n_ + i) = norm > Scalar(0) ? Scalar(1) / norm : Scalar(1);
      }
    }
    constraints_ready_ = true;
    if (hessian_status_ == QpStatus::Optimal) update_gram(false);
    return QpStatus::Optimal;
  }

  [[nodiscard]] Settings& settings() { return settings_; }
  [[nodiscard]] const Settings& settings() const { return settings_; }

  // Hot path: solves the QP for this f and these bounds, warm-started from the current working
  // set (left by the previous solve or given by set_working_set). noexcept and allocation-free.
  // Every status but InvalidInput / NotPositiveDefinite updates solution(), the multipliers and
  // the working set; those two leave them as they were. NumericalFailure (finite data whose
  // solve overflowed: a non-finite unconstrained minimum, iterate or objective) is never
  // Optimal; after it solution() is meaningless (possibly non-finite).
  Result solve(const Vector& f, const Vector& lb, const Vector& ub, const RowVector& lbA,
               const RowVector& ubA) noexcept {
    return solve_impl(f, lb, ub, lbA, ubA, nullptr);
  }

  // solve() for a caller that already has the unconstrained minimum's values,
  // unconstrained = [z0; A z0] with z0 = -H^{-1} f (to rounding; the MPC's unconstrained plan
  // gives them in O(NC)): saves the (NV + NC) x NV product that forms them. Values of another f
  // make this the solve of another QP (the refinement and the verification use f and the data,
  // so the result still satisfies the constraints, but not this f's stationarity): only for
  // values computed from this f. Non-finite values: NumericalFailure, as in solve().
  Result solve_from_unconstrained(const ItemValues& unconstrained, const Vector& f, const Vector& lb,
                                  const Vector& ub, const RowVector& lbA, const RowVector& ubA) noexcept {
    if (unconstrained.size() != n_ + m_) {
      Result result;
      result.status = QpStatus::InvalidInput;
      return result;
    }
    return solve_impl(f, lb, ub, lbA, ubA, &unconstrained);
  }

  // The cap on working-set changes in force: QpSettings::max_iterations, or for 0 (automatic)
  // kIterationsPerItem (NV + NC).
  [[nodiscard]] int iteration_cap() const noexcept {
    return settings_.max_iterations > 0 ? settings_.max_iterations
                                        : Settings::kIterationsPerItem * (n_ + m_);
  }

  // The most working-set changes one solve can make (QpResult::iterations <= this): the cap
  // plus at most NV removals of one addition plus NV of the final multiplier re-solve. Each
  // change costs at most O(NV^2 + (NV + NC) NV) flops, so this bounds the solve (docs/qp.md
  // "Worst case").
  [[nodiscard]] int max_changes() const noexcept { return iteration_cap() + 2 * n_; }
  // Upper bound of the floating-point operations of one solve (multiply-adds count 2), from the
  // sizes and the settings, q <= NV members throughout (docs/qp.md "Worst case"):
  //   per change   5 NV^2 (d1 and r: NV^2 each; a removal's Givens rotations 3 NV^2)
  //                + 2 (NV + NC) NV + 8 (NV + NC) (constraint values from G, the scan),
  //   fixed        2 (NV + NC) NV + 12 (NV + NC) (z0 and A z0, the input checks) + NV (NV^2 + 2 NV)
  //                (rebuilding a warm start of up to NV members),
  //   per verification round (verification_rounds + 1 at most)
  //                12 NV^2 + 2 NC NV + 8 (NV + NC) (refinement, z and A z, the scan, u).
  // The time of a solve is at most this over the machine's sustained rate for this code; at the
  // FMA peak it is a floor of that bound.
  [[nodiscard]] double max_solve_flops() const noexcept {
    const double nv = n_;
    const double nc = m_;
    const double items = nv + nc;
    const double change = 5 * nv * nv + 2 * items * nv + 8 * items;
    const double fixed = 2 * items * nv + 12 * items + nv * (nv * nv + 2 * nv);
    const double round = 12 * nv * nv + 2 * nc * nv + 8 * items;
    return fixed + static_cast<double>(max_changes()) * change +
           static_cast<double>(std::max(settings_.verification_rounds, 0) + 1) * round;
  }

  // The entries of A the verification reads per round (a benchmark's memory count): the default
  // layout's blocks of columns without their leading zero rows (store_row_blocks), the compact
  // layout's whole A'.
  [[nodiscard]] long verification_entries() const noexcept {
    if constexpr (kCompactStorage || NC == 0) {
      return static_cast<long>(n_) * m_;
    } else {
      long entries = 0;
      for (int b = 0; b < blocks(n_); ++b) entries += block_entries(b);
      return entries;
    }
  }

  // z* of the last solve (the last dual iterate's primal point if it was not Optimal).
  [[nodiscard]] const Vector& solution() const { return x_; }
  // Multipliers with the sign convention  H z + f + y_b + A' y_c = 0,  y >= 0 where an upper
  // bound is active, y <= 0 where a lower bound is active, 0 for inactive constraints
  // (equalities: either sign).
  [[nodiscard]] const Vector& bound_multipliers() const { return y_b_; }
  [[nodiscard]] const RowVector& constraint_multipliers() const { return y_c_; }
  // The working set after the last solve (or as set by set_working_set), NV and NC entries.
  [[nodiscard]] std::span<const ConstraintState> bound_states() const {
    return {bound_states_.data(), static_cast<std::size_t>(n_)};
  }
  [[nodiscard]] std::span<const ConstraintState> constraint_states() const {
    return {row_states_.data(), static_cast<std::size_t>(m_)};
  }

  // Explicit warm start for the next solve (e.g. the MPC's shifted active set). Members that
  // are linearly dependent, whose bound is infinite, or whose multiplier comes out negative are
  // dropped by the next solve. Returns false (and changes nothing) if the sizes are wrong.
  bool set_working_set(std::span<const ConstraintState> bounds,
                       std::span<const ConstraintState> rows) noexcept {
    if (bounds.size() != static_cast<std::size_t>(n_) || rows.size() != static_cast<std::size_t>(m_)) {
      return false;
    }
    std::copy(bounds.begin(), bounds.end(), bound_states_.begin());
    // (No rows with NC = 0: copying into a std::array of size 0 is a memmove to a null pointer,
    // which g++ 12 -O2 reports as -Wnonnull.)
    if constexpr (NC != 0) std::copy(rows.begin(), rows.end(), row_states_.begin());
    return true;
  }

  // The next solve starts cold, from the unconstrained minimum.
  void reset_working_set() noexcept {
    std::fill(bound_states_.begin(), bound_states_.end(), ConstraintState::Inactive);
    std::fill(row_states_.begin(), row_states_.end(), ConstraintState::Inactive);
  }

 private:
  // solve() and solve_from_unconstrained(): g_ = [z0; A z0] formed here or given.
  Result solve_impl(const Vector& f, const Vector& lb, const Vector& ub, const RowVector& lbA,
                    const RowVector& ubA, const ItemValues* unconstrained) noexcept {
    Result result;
    if (hessian_status_ != QpStatus::Optimal) {
      result.status = hessian_status_ == QpStatus::NotPositiveDefinite ? QpStatus::NotPositiveDefinite
                                                                       : QpStatus::InvalidInput;
      return result;
    }
    if (!constraints_ready_ || settings_.max_iterations < 0 || settings_.verification_rounds < 0 ||
        !inputs_valid(f, lb, ub, lbA, ubA)) {
      result.status = QpStatus::InvalidInput;
      return result;
    }
    const Bounds bounds{lo_, up_};

    // [z0; A z0] for the unconstrained minimum z0 = -H^{-1} f: the first NV columns of G are
    // [H^{-1}; A H^{-1}] (or the caller's values, solve_from_unconstrained).
    if (unconstrained != nullptr) {
      g_ = *unconstrained;
    } else {
      g_.noalias() = gram_bounds_.topRows(n_ + m_) * (-f);
    }
    // Finite data can still overflow here (|f| near the top of the range times H^{-1}): the
    // iteration would then compare infinities and report a meaningless status.
    if (!all_finite(g_.data(), n_ + m_)) {
      result.status = QpStatus::NumericalFailure;
      return result;
    }

    const int cap = iteration_cap();
    int iterations = build_working_set(bounds);
    QpStatus status = QpStatus::Optimal;
    bool multipliers_exact = true;  // u solves the working set's equations from scratch
    bool polished = false;
    int rounds = 0;  // verification re-entries
    // The item a verification re-entered, while it is the only change since then (it entered
    // with one change, no other has entered since): if the multipliers' re-solve then drops it
    // alone, the working set, and so the next verification, are those of the last one.
    int reentered = -1;
    bool reentering = false;  // the violation to add is a verification's
    Violation violation;
    for (;;) {
      update_constraint_values();
      violation = most_violated<false>();
      if (violation.item < 0) {
        // Optimal up to the drift of the incremental dual steps: re-solve the working set's
        // equations once from the factor (O(q^2)) and re-check before declaring optimality.
        if (!multipliers_exact && q_ > 0) {
          const int dropped = restore_dual_feasibility();
          iterations += dropped;
          multipliers_exact = true;
          if (dropped == 1 && reentered >= 0 && in_set_[reentered] == 0) {
            // No progress: the re-entry was undone (in float, a member whose multiplier the
            // incremental steps and the re-solve give opposite signs; docs/qp.md
            // "Verification"). Every further round would repeat it: the next verification
            // decides the status as after the last round.
            rounds = settings_.verification_rounds;
          }
          reentered = -1;
          continue;
        }
        // Refine, then verify against the data (docs/qp.md "Verification").
        x_ = y_.head(n_);
        if (q_ > 0) polish(f);
        polished = true;
        violation = verify();
        if (violation.item < 0) break;
        if (rounds >= settings_.verification_rounds || iterations >= cap) {
          // Still violated after the re-entries: Optimal only within the feasibility tolerance.
          // The cap, not the rounds, stopped the re-entries: IterationLimit (a dual feasible
          // iterate, resumable), as anywhere else the cap is reached.
          restore_feasibility_limits();
          violation = most_violated<false>();
          if (violation.item >= 0) {
            status = rounds < settings_.verification_rounds ? QpStatus::IterationLimit
                                                            : QpStatus::NumericalFailure;
          }
          break;
        }
        ++rounds;
        polished = false;
        // Back to the multipliers of the factor (the refinement changed u); if that drops
        // members the iterate moved: scan again.
        const int dropped = restore_dual_feasibility();
        iterations += dropped;
        if (dropped > 0) continue;
        // y_(p) holds p's value at the refined z (from the data): the entering slack.
        reentering = true;
      }
      if (iterations >= cap) {
        status = QpStatus::IterationLimit;
        break;
      }
      multipliers_exact = false;
      const int before = iterations;
      const bool entered = add_constraint(violation, bounds, iterations);
      reentered = reentering && iterations == before + 1 ? violation.item : -1;
      reentering = false;
      if (!entered) {
        status = QpStatus::Infeasible;
        update_constraint_values();
        restore_feasibility_limits();
        violation = most_violated<false>();
        break;
      }
    }
    if (!polished) x_ = y_.head(n_);
    finish(f, violation, status, iterations, result);
    // Breakdown inside the iteration (an overflowing dual step, a NaN from inf - inf): never
    // report it as a solution. O(NV), once per solve.
    if (!all_finite(x_.data(), n_) || !std::isfinite(result.objective)) result.status = QpStatus::NumericalFailure;
    return result;
  }

  // Matrices whose columns a product or the value update reads have their rows padded to whole
  // packets (zero rows): every column then starts on a packet boundary, and Eigen's fixed-size
  // products of the padded matrices take full packets without a scalar tail per column (a
  // 51 x 51 product with x 1.9x the time of a 56 x 51 one; docs/qp.md "Padded columns").
  static constexpr int padded(int rows) { return detail::packet_rows<Scalar>(rows); }
  static constexpr int kPaddedNV = padded(NV);
  static constexpr int kPaddedNC = padded(NC);
  using Square = detail::QpMatrixStorage<Scalar, NV, NV>;
  using PaddedSquare = detail::QpMatrixStorage<Scalar, kPaddedNV, NV>;
  using GramBounds = detail::QpMatrixStorage<Scalar, padded(kItems), NV>;
  // The rows' columns of G: all of them (default) or their general-row part (compact).
  static constexpr int kRowColumnTop = kCompactStorage ? 0 : NV;  // where A H^{-1} A' starts
  using GramRows = detail::QpMatrixStorage<Scalar, (NC == Eigen::Dynamic || NV == Eigen::Dynamic) ? Eigen::Dynamic : padded(kRowColumnTop + NC), NC>;
  using RowsTransposed = detail::QpMatrixStorage<Scalar, NV, NC>;
  // The default layout's copies for the refinement's H^{-1} rho (padded) and the verification's
  // A z (the compact layout reads gram_bounds_ and At_ instead: no copies in its RAM).
  // A for the verification: blocks of kBlockColumns columns, each stored from
  // its first nonzero row (rounded down to a packet) to the padded end, column-major; capacity
  // for a dense A.
  static constexpr int kBlockColumns = 4;
  static constexpr int blocks(int columns) { return (columns + kBlockColumns - 1) / kBlockColumns; }
  static constexpr int kBlocks = NV == Eigen::Dynamic ? Eigen::Dynamic : blocks(NV);
  static constexpr int kLayoutBlocks = kCompactStorage ? 0 : kBlocks;
  using RowBlocks = detail::QpMatrixStorage<Scalar, (kDynamic ? Eigen::Dynamic : kPaddedNC * kBlockColumns * kBlocks), 1>;
  using PaddedVector = Eigen::Matrix<Scalar, kPaddedNV, 1>;
  using PaddedRowVector = Eigen::Matrix<Scalar, kPaddedNC, 1>;
  template <typename T>
  using DefaultLayoutOnly = std::conditional_t<kCompactStorage, Eigen::Matrix<Scalar, 0, 0>, T>;
  using ItemVector = Eigen::Matrix<Scalar, kItems, 1>;
  using ActiveVector = Eigen::Matrix<Scalar, NV, 1>;  // at most NV independent constraints

  static constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();
  // Flags of the branch-free loops (checks, scans): an integer as wide as Scalar, so that the
  // compiler ORs comparison masks lane by lane (a narrower flag costs lane shuffles per packet).
  using Lane = std::conditional_t<sizeof(Scalar) == 8, std::uint64_t, std::uint32_t>;

  // Whether v[0..n) is finite: v - v is 0 for a finite entry and NaN for +-inf or NaN. (Eigen's
  // allFinite on a fixed-size vector is a scalar loop with an exit per entry; this is vectorized.)
  static bool all_finite(const Scalar* v, int n) noexcept {
    Lane bad = 0;
    for (int i = 0; i < n; ++i) bad |= static_cast<Lane>(!(v[i] - v[i] == Scalar(0)));
    return bad == 0;
  }

  // Lower and upper bound of item c (a bound on z or a row of A).
  // (Views of lo_ and up_, which solve() fills once per call.)
  struct Bounds {
    const ItemVector& lo;
    const ItemVector& up;
    [[nodiscard]] Scalar lower(int c) const { return lo(c); }
    [[nodiscard]] Scalar upper(int c) const { return up(c); }
  };

  struct Violation {
    int item = -1;           // most violated item outside the working set, -1 if none
    Scalar side = Scalar(1);  // +1: below its lower bound, -1: above its upper bound
  };

  // H without the padding rows of H_.
  [[nodiscard]] auto hessian() {
    if constexpr (NV == Eigen::Dynamic) return H_.topRows(n_);
    else return H_.template topRows<NV>();
  }

  template <typename Derived>
  QpStatus check_and_factorize(const Eigen::MatrixBase<Derived>& H) {
    if (H.rows() != n_ || H.cols() != n_ || !H.allFinite()) return QpStatus::InvalidInput;
    const Scalar eps = std::numeric_limits<Scalar>::epsilon();
    const Scalar scale = H.cwiseAbs().maxCoeff();
    if (!(scale > Scalar(0))) return QpStatus::NotPositiveDefinite;
    const Scalar symmetry_tolerance = Scalar(1e4) * eps * scale;
    for (int j = 0; j < n_; ++j) {
      for (int i = j + 1; i < n_; ++i) {
        if (std::abs(H(i, j) - H(j, i)) > symmetry_tolerance) return QpStatus::NotPositiveDefinite;
      }
    }
    // Cholesky H = L L' from the lower triangle; a pivot below n eps max|H| means H is not
    // positive definite in floating point. L goes to R_, the working set's factor, which every
    // solve rebuilds from scratch (build_working_set): set-up scratch, no storage of its own.
    const Scalar pivot_floor = Scalar(n_) * eps * scale;
    if (!detail::cholesky_lower(H, R_, n_, pivot_floor)) return QpStatus::NotPositiveDefinite;
    return QpStatus::Optimal;
  }

  // The Gram matrix G = M M', M = [J0; A J0] with J0 = L^{-T} (H^{-1} = J0 J0'): G(i, j) =
  // n_i' H^{-1} n_j for the unit normals of the bounds and the rows of A. Stored once:
  //   gram_bounds_ = G(:, bounds) = [H^{-1}; A H^{-1}]   (items x NV, the bounds' columns)
  //   gram_rows_   = G(:, rows) = [H^{-1} A'; A H^{-1} A'] (default), or its part
  //                  G(rows, rows) = A H^{-1} A' (NC x NC, compact layout)
  // and the rest, G(bounds, rows) = H^{-1} A', is the transpose of gram_bounds_' lower block
  // (gram(), add_gram_column). Formed in place, without temporaries: M in gram_bounds_, then
  // A H^{-1} A' from it, then each row of M times J0' = L^{-1}. H^{-1} and A H^{-1} A' are
  // copied to exact symmetry (lower triangle) so that columns and rows agree. `factored`: R_
  // already holds chol(H) (set_hessian just checked it); otherwise it is formed again from H_.
  void update_gram(bool factored) {
    if (!factored) (void)check_and_factorize(hessian());  // accepted before: cannot fail
    detail::invert_lower_in_place<Scalar>(R_, n_);
    const Square& Li = R_;  // J0 = Li'
    const int items = n_ + m_;
    // M: top J0 (upper triangular), bottom A J0: (A J0)(r, k) = sum_{a <= k} A(r, a) Li(k, a).
    for (int k = 0; k < n_; ++k) {
      for (int i = 0; i < n_; ++i) gram_bounds_(i, k) = i <= k ? Li(k, i) : Scalar(0);
    }
    if constexpr (NC != 0) {
      for (int r = 0; r < m_; ++r) {
        const Scalar* a = At_.col(r).data();
        for (int k = 0; k < n_; ++k) {
          Scalar s = Scalar(0);
          for (int i = 0; i <= k; ++i) s += a[i] * Li(k, i);
          gram_bounds_(n_ + r, k) = s;
        }
      }
      // A H^{-1} A' = (A J0)(A J0)', column by column (a row of M copied to contiguous work_).
      for (int j = 0; j < m_; ++j) {
        for (int k = 0; k < n_; ++k) work_(k) = gram_bounds_(n_ + j, k);
        for (int i = j; i < m_; ++i) {
          Scalar s = Scalar(0);
          for (int k = 0; k < n_; ++k) s += gram_bounds_(n_ + i, k) * work_(k);
          gram_rows_(row_top() + i, j) = s;
          gram_rows_(row_top() + j, i) = s;
        }
      }
    }
    // Row i of G(:, bounds) = M(i, :) J0' = M(i, :) Li: entry j sums k >= j (Li lower).
    for (int i = 0; i < items; ++i) {
      for (int k = 0; k < n_; ++k) work_(k) = gram_bounds_(i, k);
      for (int j = 0; j < n_; ++j) {
        Scalar s = Scalar(0);
        for (int k = j; k < n_; ++k) s += work_(k) * Li(k, j);
        gram_bounds_(i, j) = s;
      }
    }
    for (int j = 0; j < n_; ++j) {
      for (int i = j + 1; i < n_; ++i) gram_bounds_(j, i) = gram_bounds_(i, j);
    }
    if constexpr (!kCompactStorage && NC != 0) {  // H^{-1} A' = (A H^{-1})'
      for (int j = 0; j < m_; ++j) {
        for (int i = 0; i < n_; ++i) gram_rows_(i, j) = gram_bounds_(n_ + j, i);
      }
    }
    if constexpr (!kCompactStorage) inverse_hessian_.topRows(n_) = gram_bounds_.topRows(n_);
    work_.setZero();
    R_.setZero();
  }

  // Where the rows' columns of G hold A H^{-1} A' (default layout: below H^{-1} A').
  [[nodiscard]] int row_top() const { return kCompactStorage ? 0 : n_; }

  // G(i, c) from the stored blocks (G is symmetric: a row item's bound entries are its row of
  // gram_bounds_).
  [[nodiscard]] Scalar gram(int i, int c) const {
    if (c < n_) return gram_bounds_(i, c);
    if constexpr (!kCompactStorage) return gram_rows_(i, c - n_);
    if (i < n_) return gram_bounds_(c, i);
    return gram_rows_(i - n_, c - n_);
  }

  // Checks the data and copies all bounds into lo_ / up_ (items in one contiguous vector, so
  // that the feasibility scan and the checks here are vectorized) together with the scan's
  // per-item violation thresholds.
  bool inputs_valid(const Vector& f, const Vector& lb, const Vector& ub, const RowVector& lbA,
                    const RowVector& ubA) noexcept {
    if (f.size() != n_ || lb.size() != n_ || ub.size() != n_ || lbA.size() != m_ || ubA.size() != m_) {
      return false;
    }
    if (!all_finite(f.data(), n_)) return false;
    if constexpr (kDynamic) {
      lo_.head(n_) = lb;
      up_.head(n_) = ub;
      if constexpr (NC != 0) {
        lo_.tail(m_) = lbA;
        up_.tail(m_) = ubA;
      }
    } else {
      // Fixed-size blocks for fixed sizes: a run-time-sized copy into a small fixed vector
      // makes g++ 12 -O2 -march=native report a false -Warray-bounds (it cannot see that the
      // size check rules out the 8-wide AVX-512 packet loop) in users' -Werror builds.
      lo_.template head<NV>() = lb;
      up_.template head<NV>() = ub;
      if constexpr (NC != 0) {
        lo_.template tail<NC>() = lbA;
        up_.template tail<NC>() = ubA;
      }
    }
    // One branch-free pass (vectorized by the compiler): the checks (NaN fails every comparison,
    // so `lo <= up` also rejects it) and the scan's limits for the feasibility tolerance.
    const int items = n_ + m_;
    const Scalar* lo = lo_.data();
    const Scalar* up = up_.data();
    Lane bad = 0;
    Lane equalities = 0;
    for (int c = 0; c < items; ++c) {
      equalities |= static_cast<Lane>(lo[c] == up[c]);
      bad |= static_cast<Lane>(!(lo[c] <= up[c])) | static_cast<Lane>(!(lo[c] < kInf)) |
             static_cast<Lane>(!(up[c] > -kInf));
    }
    has_equalities_ = equalities != 0;
    fill_limits(settings_.feasibility_tolerance, limit_lo_, limit_up_);
    scan_tightened_ = false;
    return bad == 0;
  }

  // The scan's thresholds for tolerance tol: (l - a'z)/||a|| > tol (1 + |l|/||a||) is a
  // violation of a lower side, (a'z - u)/||a|| > tol (1 + |u|/||a||) of an upper side; +-inf
  // bounds give +inf thresholds. Formed once per solve (per tolerance), not in every scan.
  void fill_limits(Scalar tol, ItemVector& limit_lo, ItemVector& limit_up) const noexcept {
    const int items = n_ + m_;
    const Scalar* lo = lo_.data();
    const Scalar* up = up_.data();
    const Scalar* inv = inv_norm_.data();
    Scalar* out_lo = limit_lo.data();
    Scalar* out_up = limit_up.data();
    for (int c = 0; c < items; ++c) {
      out_lo[c] = tol * (Scalar(1) + std::abs(lo[c]) * inv[c]);
      out_up[c] = tol * (Scalar(1) + std::abs(up[c]) * inv[c]);
    }
  }

  // Appends item c on side sign (n = sign a_c, b = sign * bound) to the working set if it is
  // linearly independent of it: GI's d1 = R^{-T} N_W' H^{-1} n solves R' d1 = (G column), and
  // the squared length of the primal direction is G(c, c) - |d1|^2.
  bool append_if_independent(int c, Scalar sign, Scalar bound, bool equality) {
    const Scalar squared = fill_direction(c, sign);
    if (!independent(c, squared)) return false;
    push(c, sign, bound, equality, squared, Scalar(0));
    return true;
  }

  // work_ = d1 = R^{-T} w with w_j = sign_j * sign * G(active_j, c); returns G(c,c) - |d1|^2.
  Scalar fill_direction(int c, Scalar sign) {
    Scalar squared = gram(c, c);
    for (int i = 0; i < q_; ++i) {
      const Scalar w = sign_[i] * sign * gram(active_[i], c);
      const Scalar d = (w - R_.col(i).head(i).dot(work_.head(i))) * inverse_diagonal_(i);
      work_(i) = d;
      squared -= d * d;
    }
    return squared;
  }

  [[nodiscard]] bool independent(int c, Scalar squared) const {
    return q_ < n_ && squared > settings_.dependency_tolerance * gram(c, c);
  }

  // Appends the column [work_(0..q-1); sqrt(squared)] to R.
  void push(int c, Scalar sign, Scalar bound, bool equality, Scalar squared, Scalar multiplier) {
    for (int i = 0; i < q_; ++i) R_(i, q_) = work_(i);
    R_(q_, q_) = std::sqrt(squared);
    inverse_diagonal_(q_) = Scalar(1) / R_(q_, q_);
    active_[q_] = c;
    sign_[q_] = sign;
    b_(q_) = sign * bound;
    equality_[q_] = equality ? 1 : 0;
    u_(q_) = multiplier;
    in_set_[c] = 1;
    ++q_;
  }

  // Removes working-set member k: delete column k of R and restore the triangle with Givens
  // rotations on rows k..q-1 (R'R, the dual Hessian of the remaining set, is unchanged by them).
  void remove(int k) {
    in_set_[active_[k]] = 0;
    for (int l = k; l + 1 < q_; ++l) {
      for (int i = 0; i < l + 2; ++i) R_(i, l) = R_(i, l + 1);
      active_[l] = active_[l + 1];
      sign_[l] = sign_[l + 1];
      equality_[l] = equality_[l + 1];
      b_(l) = b_(l + 1);
      u_(l) = u_(l + 1);
    }
    --q_;
    for (int j = k; j < q_; ++j) {
      const Scalar a = R_(j, j);
      const Scalar b = R_(j + 1, j);
      if (b == Scalar(0)) continue;
      const Scalar h = std::hypot(a, b);
      const Scalar c = a / h;
      const Scalar s = b / h;
      R_(j, j) = h;
      R_(j + 1, j) = Scalar(0);
      for (int l = j + 1; l < q_; ++l) {
        const Scalar t1 = R_(j, l);
        const Scalar t2 = R_(j + 1, l);
        R_(j, l) = c * t1 + s * t2;
        R_(j + 1, l) = c * t2 - s * t1;
      }
    }
    for (int j = k; j < q_; ++j) inverse_diagonal_(j) = Scalar(1) / R_(j, j);
  }

  // Solves R'R v = rhs in place (v = rhs on entry, first q entries).
  template <typename V>
  void solve_dual_hessian(V& v) const {
    for (int i = 0; i < q_; ++i) v(i) = (v(i) - R_.col(i).head(i).dot(v.head(i))) * inverse_diagonal_(i);
    back_substitute(v);
  }
  // Solves R v = rhs in place.
  template <typename V>
  void back_substitute(V& v) const {
    for (int i = q_ - 1; i >= 0; --i) {
      v(i) *= inverse_diagonal_(i);
      v.head(i) -= v(i) * R_.col(i).head(i);
    }
  }

  // u = the working set's multipliers from scratch: N_W' z = b_W with z = z0 + H^{-1} N_W u,
  // i.e. (N_W' H^{-1} N_W) u = b_W - N_W' z0.
  void solve_multipliers() {
    for (int j = 0; j < q_; ++j) u_(j) = b_(j) - sign_[j] * g_(active_[j]);
    solve_dual_hessian(u_);
  }

  // Iterative refinement of the final working set's KKT system with the original H and A:
  //   H dz - N_W du = rho = N_W u - f - H z,   N_W' dz = e = b_W - N_W' z,
  // solved with the solver's own factors: du = S^{-1} (e - N_W' H^{-1} rho) (S = R'R) and
  // dz = H^{-1} (rho + N_W du). z = z0 + H^{-1} N_W u cancels large terms when H is poorly
  // conditioned (z0 = -H^{-1} f can be far larger than z) and S squares the conditioning of the
  // working set; the residuals, computed from the data, remove both errors. O(NV^2 + q NV).
  void polish(const Vector& f) {
    for (int step = 0; step < settings_.refinement_steps; ++step) {
      // Product first, negation after: a negated product would need a temporary for Dynamic
      // sizes (found by the allocation test in the Debug/sanitizer build).
      // H z into w_ (padded: H_'s padding rows give zeros there), then rho.
      w_.noalias() = H_ * x_;
      // (Plain loops over the NV entries: Eigen's fixed-size vectors of odd length take 2-wide
      // packets, these loops the full width plus a scalar tail.)
      Scalar* rho = rho_.data();
      const Scalar* hz = w_.data();
      const Scalar* fv = f.data();
      for (int i = 0; i < n_; ++i) rho[i] = -hz[i] - fv[i];
      for (int j = 0; j < q_; ++j) add_normal(rho_, active_[j], sign_[j] * u_(j));
      // H^{-1} rho, unless rho is within the rounding error of its own evaluation: then z is a
      // backward-stable stationary point already and H^{-1} rho would add rounding noise
      // (amplified by up to cond(H)), not a correction; the working set's residuals e are
      // still refined (docs/qp.md "Refinement").
      const bool corrected = !stationarity_at_rounding_level(f);
      if (!corrected) {
        w_.setZero();
      } else if constexpr (kCompactStorage) {
        w_.head(n_).noalias() = gram_bounds_.topRows(n_) * rho_;
      } else {
        w_.noalias() = inverse_hessian_ * rho_;
      }
      // (a'w only for a correction: a'0 would add 0.)
      for (int j = 0; j < q_; ++j) {
        const Scalar moved = corrected ? normal_dot(active_[j], w_.data()) : Scalar(0);
        work_(j) = b_(j) - sign_[j] * (normal_dot(active_[j], x_.data()) + moved);
      }
      solve_dual_hessian(work_);
      for (int j = 0; j < q_; ++j) {
        const Scalar du = work_(j);
        u_(j) += du;
        add_gram_head(active_[j], sign_[j] * du, w_.data());
      }
      Scalar* x = x_.data();
      const Scalar* w = w_.data();
      for (int i = 0; i < n_; ++i) x[i] += w[i];
    }
  }

  // Whether every |rho_i| (polish, with w_ = H z) is at most 8 eps (||H||_inf ||z||_inf + |f_i| +
  // |(N_W u)_i|), where (N_W u)_i = rho_i + (H z)_i + f_i: z is then a stationary point of the
  // data to a backward error of a few ulps (normwise in H, componentwise in f and N_W u). The
  // evaluation's worst-case rounding bound, (NV + 3) eps, would pass residuals that a refinement
  // still reduces: 8 eps keeps the scaled KKT residuals of the cold 50-variable test problems
  // within 5.7e-15 (docs/qp.md "Refinement"). One branch-free pass over NV entries.
  bool stationarity_at_rounding_level(const Vector& f) const noexcept {
    const Scalar* rho = rho_.data();
    const Scalar* hz = w_.data();
    const Scalar* fv = f.data();
    // (A run-time-sized view: vectorized, see most_violated.)
    const Scalar z_max = Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>(x_.data(), n_).cwiseAbs().maxCoeff();
    const Scalar gamma = Scalar(8) * std::numeric_limits<Scalar>::epsilon();
    const Scalar hz_bound = hessian_norm_ * z_max;
    Lane above = 0;
    for (int i = 0; i < n_; ++i) {
      const Scalar normals = std::abs(rho[i] + hz[i] + fv[i]);
      const Scalar bound = gamma * (hz_bound + std::abs(fv[i]) + normals);
      above |= static_cast<Lane>(!(std::abs(rho[i]) <= bound));
    }
    return above == 0;
  }

  // a_c' v and v += alpha a_c for item c (a unit vector for a bound, a row of A otherwise).
  // (Run-time-sized views and plain loops: full-width packets for an odd NV, see polish.)
  Scalar normal_dot(int c, const Scalar* v) const {
    if constexpr (NC != 0) {
      if (c >= n_) {
        using Map = Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>;
        return Map(At_.col(c - n_).data(), n_).dot(Map(v, n_));
      }
    }
    return v[c];
  }
  void add_normal(Vector& v, int c, Scalar alpha) const {
    if constexpr (NC != 0) {
      if (c >= n_) {
        const Scalar* a = At_.col(c - n_).data();
        Scalar* out = v.data();
        for (int i = 0; i < n_; ++i) out[i] += alpha * a[i];
        return;
      }
    }
    v(c) += alpha;
  }

  // Re-solves the multipliers and drops the most negative inequality multiplier until all are
  // >= 0 (GI needs a dual feasible start). Returns the number of members dropped.
  int restore_dual_feasibility() {
    int dropped = 0;
    for (;;) {
      solve_multipliers();
      int worst = -1;
      Scalar most_negative = Scalar(0);
      for (int j = 0; j < q_; ++j) {
        if (!equality_[j] && u_(j) < most_negative) {
          most_negative = u_(j);
          worst = j;
        }
      }
      if (worst < 0) return dropped;
      remove(worst);
      ++dropped;
    }
  }

  // The start of a solve: equalities first, then the requested working set, each kept only if
  // independent of those before it; then multipliers from scratch. Returns the members dropped.
  int build_working_set(const Bounds& bounds) {
    q_ = 0;
    std::fill(in_set_.begin(), in_set_.end(), std::uint8_t{0});
    const int items = n_ + m_;
    if (has_equalities_) {
      for (int c = 0; c < items; ++c) {
        const Scalar lo = bounds.lower(c);
        if (lo == bounds.upper(c)) append_if_independent(c, Scalar(1), lo, true);
      }
    }
    // The listed members, bounds then rows (item order), one pass over each state array.
    const auto append_listed = [&](int c, ConstraintState s) {
      if (s == ConstraintState::Inactive || in_set_[c]) return;
      const Scalar sign = s == ConstraintState::AtLower ? Scalar(1) : Scalar(-1);
      const Scalar bound = sign > 0 ? bounds.lower(c) : bounds.upper(c);
      if (std::isfinite(bound)) append_if_independent(c, sign, bound, false);
    };
    // Eight states per test: Inactive is 0, so a zero word is eight inactive items.
    static_assert(static_cast<std::uint8_t>(ConstraintState::Inactive) == 0 &&
                  sizeof(ConstraintState) == 1);
    const auto append_all = [&](const ConstraintState* states, int count, int first_item) {
      int i = 0;
      for (; i + 8 <= count; i += 8) {
        std::uint64_t word = 0;
        std::memcpy(&word, states + i, sizeof word);
        if (word == 0) continue;
        for (int k = i; k < i + 8; ++k) append_listed(first_item + k, states[k]);
      }
      for (; i < count; ++i) append_listed(first_item + i, states[i]);
    };
    append_all(bound_states_.data(), n_, 0);
    if constexpr (NC != 0) append_all(row_states_.data(), m_, n_);
    return q_ > 0 ? restore_dual_feasibility() : 0;
  }

  // y = N'z for all items at z = z0 + H^{-1} N_W u: y = g + G(:, W) (sign .* u). Up to four
  // columns per pass over y (one load and store of y per four columns, not per column): the
  // first pass takes the 1-4 columns that make the rest whole fours and reads g itself, so that y
  // is not first copied from g; ceil(q / 4) passes.
  void update_constraint_values() {
    if (q_ == 0) {
      y_ = g_;
      return;
    }
    const int first = (q_ - 1) % 4 + 1;
    switch (first) {
      case 1: add_columns<1, true>(0); break;
      case 2: add_columns<2, true>(0); break;
      case 3: add_columns<3, true>(0); break;
      default: add_columns<4, true>(0); break;
    }
    for (int j = first; j < q_; j += 4) add_columns<4, false>(j);
  }
  // Column c of G in two parts: rows 0..NV-1 (bounds) at `top` with stride `top_stride`, rows
  // NV.. (general rows) contiguous at `bottom`. A bound's column is contiguous in gram_bounds_;
  // a row's top part is its row of gram_bounds_ (stride items), its bottom a column of
  // gram_rows_.
  struct GramColumn {
    const Scalar* top;
    Eigen::Index top_stride;
    const Scalar* bottom;
  };
  [[nodiscard]] GramColumn gram_column(int c) const {
    if (c < n_) {
      const Scalar* column = gram_bounds_.col(c).data();
      return {column, 1, column + n_};
    }
    if constexpr (!kCompactStorage) {
      const Scalar* column = gram_rows_.col(c - n_).data();
      return {column, 1, column + n_};
    }
    return {gram_bounds_.data() + c, gram_bounds_.outerStride(), gram_rows_.col(c - n_).data()};
  }
  // v(0..NV-1) += alpha G(0..NV-1, c): H^{-1} n_c.
  void add_gram_head(int c, Scalar alpha, Scalar* out) const {
    const GramColumn g = gram_column(c);
    for (int i = 0; i < n_; ++i) out[i] += alpha * g.top[i * g.top_stride];
  }

  // y = from + the columns of members j..j+K-1 (from: g for the first pass, else y itself). The
  // same order of operations as K single-column updates (identical rounding). The general rows'
  // part is contiguous for every member; the bounds' part too unless a member is a row (compact
  // layout).
  template <int K, bool kFromUnconstrained>
  void add_columns(int j) {
    Scalar* y = y_.data();
    const Scalar* from = kFromUnconstrained ? g_.data() : y_.data();
    std::array<Scalar, K> a;
    std::array<GramColumn, K> g;
    for (int k = 0; k < K; ++k) {
      a[k] = sign_[j + k] * u_(j + k);
      g[k] = gram_column(active_[j + k]);
    }
    if constexpr (!kCompactStorage) {  // every column contiguous over all items
      const int items = n_ + m_;
      for (int c = 0; c < items; ++c) {
        Scalar v = from[c];
        for (int k = 0; k < K; ++k) v += a[k] * g[k].top[c];
        y[c] = v;
      }
      return;
    }
    bool contiguous = true;
    for (int k = 0; k < K; ++k) contiguous = contiguous && g[k].top_stride == 1;
    if (contiguous) {
      for (int c = 0; c < n_; ++c) {
        Scalar v = from[c];
        for (int k = 0; k < K; ++k) v += a[k] * g[k].top[c];
        y[c] = v;
      }
    } else {
      for (int c = 0; c < n_; ++c) {
        Scalar v = from[c];
        for (int k = 0; k < K; ++k) v += a[k] * g[k].top[c * g[k].top_stride];
        y[c] = v;
      }
    }
    Scalar* yb = y + n_;
    const Scalar* fb = from + n_;
    for (int c = 0; c < m_; ++c) {
      Scalar v = fb[c];
      for (int k = 0; k < K; ++k) v += a[k] * g[k].bottom[c];
      yb[c] = v;
    }
  }

  // The most violated item outside the working set at the values y_: the largest scaled
  // violation (l - a'z)/||a|| or (a'z - u)/||a|| above its threshold (fill_limits: the
  // feasibility or the verification tolerance); the first such item, its lower side first,
  // on ties. One branch-free pass over all items (vectorized by the compiler) into below_ that
  // also finds the largest excess, then a search up to the first item holding it; only if that
  // item is in the working set, the working set masked in O(q), one max and a search. The largest
  // violation without thresholds (the result's max_violation) is computed once, at the end
  // (largest_violation).
  // (The limits are chosen at compile time: through pointers the compiler cannot see that
  // they do not alias excess, and does not vectorize.)
  template <bool kVerificationLimits>
  Violation most_violated() {
    Violation v;
    const int items = n_ + m_;
    const Scalar* lo = lo_.data();
    const Scalar* up = up_.data();
    const Scalar* y = y_.data();
    const Scalar* inv = inv_norm_.data();
    const Scalar* beyond_lo = kVerificationLimits ? verify_lo_.data() : limit_lo_.data();
    const Scalar* beyond_up = kVerificationLimits ? verify_up_.data() : limit_up_.data();
    Scalar* excess = below_.data();
    // -inf / +inf bounds give -inf here, never above a threshold. lo <= up (inputs_valid), so
    // at most one side of an item is violated and the excess is the sum of the two (one is 0).
    // g++ 12 vectorizes this loop only in this form: each side selected on a comparison of its
    // own value (a select on another comparison is left as branches), and the maximum taken over
    // an integer as wide as Scalar (a narrower one costs lane shuffles; a floating-point max
    // reduction is not vectorized without -ffinite-math-only): the excess's bit pattern, since
    // an excess is +0 or positive and such values order as their bits read as signed integers.
    using Bits = std::make_signed_t<Lane>;
    Bits top = 0;
    for (int c = 0; c < items; ++c) {
      const Scalar lower = (lo[c] - y[c]) * inv[c];
      const Scalar upper = (y[c] - up[c]) * inv[c];
      const Scalar e = (lower > beyond_lo[c] ? lower : Scalar(0)) + (upper > beyond_up[c] ? upper : Scalar(0));
      excess[c] = e;
      const Bits bits = std::bit_cast<Bits>(e);
      top = bits > top ? bits : top;
    }
    // Nothing above its threshold (the last scans of every solve): no masking, max or search.
    if (top == 0) return v;
    // The first item with the largest excess (an entry's value: the search ends at it), unless it
    // is a member (members sit at their bounds, so their excess is 0 but for drift): then the
    // members are masked and the maximum taken again.
    const auto first_holding = [excess](Scalar value) {
      int c = 0;
      while (excess[c] != value) ++c;
      return c;
    };
    Scalar best = std::bit_cast<Scalar>(top);
    int c = first_holding(best);
    if (in_set_[c] != 0) {
      for (int j = 0; j < q_; ++j) excess[active_[j]] = Scalar(0);
      // (A run-time-sized view: Eigen vectorizes its max with unaligned loads; the fixed-size
      // odd-length vector's maxCoeff is a scalar loop.)
      best = Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>(excess, items).maxCoeff();
      if (!(best > Scalar(0))) return v;
      c = first_holding(best);
    }
    v.item = c;
    v.side = (lo[c] - y[c]) * inv[c] == best ? Scalar(1) : Scalar(-1);
    return v;
  }

  // The largest scaled violation outside the working set at the values y_, without thresholds
  // (0 if none): the result's max_violation, at the values of the solve's last scan.
  Scalar largest_violation() {
    const int items = n_ + m_;
    const Scalar* lo = lo_.data();
    const Scalar* up = up_.data();
    const Scalar* y = y_.data();
    const Scalar* inv = inv_norm_.data();
    Scalar* violation = below_.data();
    for (int c = 0; c < items; ++c) {
      const Scalar lower = (lo[c] - y[c]) * inv[c];
      const Scalar upper = (y[c] - up[c]) * inv[c];
      violation[c] = lower < upper ? upper : lower;
    }
    for (int j = 0; j < q_; ++j) violation[active_[j]] = -kInf;
    // (A run-time-sized view, vectorized; see most_violated.)
    return std::max(Scalar(0), Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>(violation, items).maxCoeff());
  }

  // a_blocks_ from At_ (set_constraints): block b holds columns kBlockColumns b .. of A from
  // the first row where one of them is nonzero (rounded down to a packet) to the padded end:
  // the condensed MPC's A is half zeros (the soft rows of step i depend on u(0..i-1) only), so
  // the verification's A z reads about 60 % of a dense A (docs/qp.md "Session 19").
  // (Block b follows block b - 1 in a_blocks_: its offset is the entries of those before it.)
  void store_row_blocks() {
    const int rows = padded(m_);
    Scalar* stored = a_blocks_.data();
    int offset = 0;
    for (int b = 0; b < blocks(n_); ++b) {
      int start = m_;
      for (int k = 0; k < kBlockColumns; ++k) {
        const int j = b * kBlockColumns + k;
        if (j >= n_) break;
        int first = 0;
        while (first < m_ && At_(j, first) == Scalar(0)) ++first;
        start = std::min(start, first);
      }
      start = start / detail::kPacketLanes<Scalar> * detail::kPacketLanes<Scalar>;
      block_start_[b] = start;
      const int length = rows - start;
      for (int k = 0; k < kBlockColumns; ++k) {
        const int j = b * kBlockColumns + k;
        for (int i = 0; i < length; ++i) {
          const int r = start + i;
          stored[offset + k * length + i] = (j < n_ && r < m_) ? At_(j, r) : Scalar(0);
        }
      }
      offset += block_entries(b);
    }
  }
  // The entries block b stores: kBlockColumns columns from block_start_[b] to the padded end.
  [[nodiscard]] int block_entries(int b) const { return kBlockColumns * (padded(m_) - block_start_[b]); }
  // az_ = A x_ from a_blocks_ (padded rows: zeros).
  void multiply_row_blocks() {
    az_.setZero();
    const int rows = padded(m_);
    const Scalar* p = a_blocks_.data();
    for (int b = 0; b < blocks(n_); ++b) {
      std::array<Scalar, kBlockColumns> xs{};
      for (int k = 0; k < kBlockColumns; ++k) {
        const int j = b * kBlockColumns + k;
        xs[k] = j < n_ ? x_(j) : Scalar(0);
      }
      const int start = block_start_[b];
      const int length = rows - start;
      Scalar* out = az_.data() + start;
      for (int i = 0; i < length; ++i) {
        Scalar v = out[i];
        for (int k = 0; k < kBlockColumns; ++k) v += p[k * length + i] * xs[k];
        out[i] = v;
      }
      p += block_entries(b);
    }
  }

  // y_ = [z; A z] at the refined z from the data (O(NC NV)) and the most violated item outside
  // the working set against the verification thresholds, never looser than the feasibility
  // ones. The working set's members hold by construction (refined equations).
  Violation verify() {
    y_.head(n_) = x_;
    if constexpr (NC != 0) {
      if constexpr (kCompactStorage) {
        if (m_ > 0) y_.tail(m_).noalias() = At_.transpose() * x_;
      } else if (m_ > 0) {
        multiply_row_blocks();
        std::copy(az_.data(), az_.data() + m_, y_.data() + n_);
      }
    }
    const Scalar tol = std::min(settings_.verification_tolerance, settings_.feasibility_tolerance);
    // (The defaults for double use one tolerance for both: the feasibility limits serve.)
    if (tol == settings_.feasibility_tolerance) return most_violated<false>();
    fill_limits(tol, verify_lo_, verify_up_);
    const Violation v = most_violated<true>();
    if (v.item >= 0) tighten_scan_limits();
    return v;
  }

  // After a verification found violations between its tolerance and the feasibility one: the
  // iteration's scan holds every item violated at the data beyond the verification tolerance to
  // that tolerance too (below_ holds their excess, the working set masked). Otherwise each such
  // item, too small a violation for the scan, costs a verification round of its own
  // (refinement, z and A z, the scan): the worst MPC step of the Cortex-M closed loop re-entered
  // five times, one item each (docs/qp.md "Verification"). Only items the data showed violated
  // are tightened, so the scan's error on the Gram values (docs/qp.md) cannot add others.
  void tighten_scan_limits() noexcept {
    const int items = n_ + m_;
    const Scalar* excess = below_.data();
    const Scalar* verify_lo = verify_lo_.data();
    const Scalar* verify_up = verify_up_.data();
    Scalar* limit_lo = limit_lo_.data();
    Scalar* limit_up = limit_up_.data();
    for (int c = 0; c < items; ++c) {
      const bool violated = excess[c] > Scalar(0);
      limit_lo[c] = violated ? verify_lo[c] : limit_lo[c];
      limit_up[c] = violated ? verify_up[c] : limit_up[c];
    }
    scan_tightened_ = true;
  }
  // The feasibility tolerance's limits again, for the result's primal feasibility.
  void restore_feasibility_limits() noexcept {
    if (!scan_tightened_) return;
    fill_limits(settings_.feasibility_tolerance, limit_lo_, limit_up_);
    scan_tightened_ = false;
  }

  // One GI addition of the violated item p: dual steps that drop blocking members (partial
  // steps) until p can enter with a full step. Returns false if p cannot enter: the QP is
  // infeasible (no blocking member and no primal step direction).
  bool add_constraint(const Violation& violation, const Bounds& bounds, int& iterations) {
    const int p = violation.item;
    const Scalar sign = violation.side;
    const Scalar bound = sign > 0 ? bounds.lower(p) : bounds.upper(p);
    const bool equality = bounds.lower(p) == bounds.upper(p);
    Scalar slack = sign * y_(p) - sign * bound;  // < 0
    Scalar entering = Scalar(0);                 // multiplier of p
    for (;;) {
      const Scalar squared = fill_direction(p, sign);
      for (int j = 0; j < q_; ++j) dir_(j) = work_(j);  // (q is small: no Eigen head of run-time length)
      back_substitute(dir_);  // r = R^{-1} d1: how u_W changes per unit of p's multiplier
      Scalar t_dual = kInf;
      int blocking = -1;
      for (int j = 0; j < q_; ++j) {
        if (equality_[j] || !(dir_(j) > settings_.dual_tolerance)) continue;
        const Scalar ratio = u_(j) / dir_(j);
        if (ratio < t_dual) {
          t_dual = ratio;
          blocking = j;
        }
      }
      const Scalar t_primal = independent(p, squared) ? -slack / squared : kInf;
      const Scalar t = std::min(t_dual, t_primal);
      if (!(t < kInf)) return false;
      for (int j = 0; j < q_; ++j) u_(j) -= t * dir_(j);
      entering += t;
      ++iterations;
      if (t_primal <= t_dual) {
        push(p, sign, bound, equality, squared, entering);
        return true;
      }
      if (t_primal < kInf) slack += t * squared;  // no primal step when p is dependent
      remove(blocking);
    }
  }

  void finish(const Vector& f, const Violation& violation, QpStatus status, int iterations,
              Result& result) {
    y_b_.setZero();
    y_c_.setZero();
    std::fill(bound_states_.begin(), bound_states_.end(), ConstraintState::Inactive);
    std::fill(row_states_.begin(), row_states_.end(), ConstraintState::Inactive);
    // H z + f = N_W u and N_W' z = b_W, so z'Hz = -f'z + u'b_W.
    const Scalar linear = f.dot(x_);
    Scalar curvature = -linear;
    for (int j = 0; j < q_; ++j) {
      const int c = active_[j];
      const Scalar y = -sign_[j] * u_(j);
      const ConstraintState s =
          (equality_[j] || sign_[j] > 0) ? ConstraintState::AtLower : ConstraintState::AtUpper;
      curvature += u_(j) * b_(j);
      if (c < n_) {
        y_b_(c) = y;
        bound_states_[c] = s;
        ++result.active_bounds;
      } else {
        y_c_(c - n_) = y;
        row_states_[c - n_] = s;
        ++result.active_constraints;
      }
    }
    result.status = status;
    result.iterations = iterations;
    result.objective = Scalar(0.5) * curvature + linear;
    result.max_violation = largest_violation();
    result.primal_feasible = violation.item < 0;
  }

  int n_;
  int m_;
  Settings settings_{};
  QpStatus hessian_status_ = QpStatus::InvalidInput;
  bool constraints_ready_ = false;
  bool has_equalities_ = false;  // some lo == up this solve (inputs_valid)
  bool scan_tightened_ = false;  // limit_lo_ / limit_up_ hold verification limits for some items
  Scalar hessian_norm_ = Scalar(0);  // ||H||_inf (stationarity_at_rounding_level)

  PaddedSquare H_;     // H (padding rows zero)
  RowsTransposed At_;  // A', so that a row of A (normal_dot, add_normal) is contiguous
  // Default layout: H^{-1} with padded columns for the refinement, and A by blocks of columns
  // without their leading zero rows for the verification (store_row_blocks; empty with the
  // compact layout).
  DefaultLayoutOnly<PaddedSquare> inverse_hessian_;
  DefaultLayoutOnly<RowBlocks> a_blocks_;
  detail::QpArray<int, kLayoutBlocks> block_start_{};  // first stored row of each block
  DefaultLayoutOnly<PaddedRowVector> az_;  // verify: A z (padded)
  GramBounds gram_bounds_;  // G(:, bounds) = [H^{-1}; A H^{-1}] (update_gram)
  GramRows gram_rows_;      // G(:, rows) = [H^{-1} A'; A H^{-1} A'] (compact: A H^{-1} A' only)
  Square R_;   // upper triangular, R'R = N_W' H^{-1} N_W, q x q used (set-up: chol(H) scratch)
  ItemVector inv_norm_;  // 1 / ||a_c|| (1 for bounds and zero rows)
  ItemVector g_;         // N' z0
  ItemVector lo_;        // lower bounds of all items (this solve)
  ItemVector up_;        // upper bounds of all items (this solve)
  ItemVector limit_lo_;  // the scan's thresholds (fill_limits) at the feasibility tolerance, this
                         // solve, tightened for items a verification found violated
  ItemVector limit_up_;
  ItemVector verify_lo_;  // fill_limits at the verification tolerance, when it is tighter
  ItemVector verify_up_;
  ItemVector below_;     // scan scratch: thresholded violations; scaled violations of the
  ItemVector above_;     // lower / upper sides (largest_violation)
  ItemVector y_;         // N' z at the current iterate
  ActiveVector u_;       // working-set multipliers (GI sign: >= 0 for inequalities)
  ActiveVector b_;       // working-set right-hand sides sign * bound
  ActiveVector work_;    // d1 of the entering constraint
  ActiveVector dir_;     // dual direction r
  int q_ = 0;
  detail::QpArray<int, NV> active_{};
  detail::QpArray<Scalar, NV> sign_{};
  detail::QpArray<std::uint8_t, NV> equality_{};
  detail::QpArray<std::uint8_t, kItems> in_set_{};
  detail::QpArray<ConstraintState, NV> bound_states_{};
  detail::QpArray<ConstraintState, NC> row_states_{};
  Vector x_;
  Vector rho_;  // polish: stationarity residual
  PaddedVector w_;  // polish: H z, then the correction of z (padded for the products)
  Vector y_b_;
  RowVector y_c_;
  // 1 / R(i, i), i < q (push, remove): the triangular solves multiply by it. A division's
  // latency (13-15 cycles) would be on their dependency chain 2 q times per change.
  ActiveVector inverse_diagonal_;
};

}  // namespace rlmpc
