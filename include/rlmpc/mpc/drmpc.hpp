// DRMPC, the paper's Downsampled Reference MPC ("MPC design and NNMPC training"): the MPC is
// fed not the full horizon reference but the window W_ext regenerated from its C = N / Factor
// + 1 downsampled points (reference/downsampler.hpp, reference/window_extrapolator.hpp).
// act(x, window) downsamples every row of the window and regenerates it; act_from_points(x, c)
// takes the C points of the tracked state directly, the other states' references being zero as
// in the paper's task (this is the input the NNMPC learns from, [x, C(1,:)]).
//
// Both the regeneration W_ext = E C and the MPC's dependence on the reference are linear, so
// the composition is folded at construction: per referenced state, [K_r E; Gamma_c K_r E] (the
// unconstrained plan) and -2 Gamma' W E (the QP's linear term) are precomputed, and a step
// costs a few (N NU + N NS) x C mat-vecs instead of regenerating the window. The result is, to rounding,
// the MPC's on the regenerated window (tests/mpc/test_drmpc.cpp).
#pragma once

#include <limits>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/reference/downsampler.hpp"
#include "rlmpc/reference/window_extrapolator.hpp"

namespace rlmpc {

struct DrmpcSettings {
  ExtrapolationMethod method = ExtrapolationMethod::Linear;  // how W_ext is regenerated
  int tracked_state = 0;  // the state whose C points act_from_points receives (x1 = theta)
};

template <int NX, int NU, int N, int Factor, typename ScalarType = double, int NS = 1>
class Drmpc {
 public:
  using Scalar = ScalarType;
  using Controller = Mpc<NX, NU, N, Scalar, NS>;
  using Sampler = Downsampler<N, Factor>;
  using Extrapolator = WindowExtrapolator<N, Factor, Scalar>;
  using Model = typename Controller::Model;
  using Settings = typename Controller::Settings;
  using State = typename Controller::State;
  using ReferenceWindow = typename Controller::ReferenceWindow;
  using Step = typename Controller::Step;
  static constexpr int kStates = NX;
  static constexpr int kInputs = NU;
  static constexpr int kHorizon = N;
  static constexpr int kFactor = Factor;
  static constexpr int kPoints = Sampler::kPoints;  // C
  using Points = Eigen::Matrix<Scalar, kPoints, 1>;
  using PointMatrix = Eigen::Matrix<Scalar, NX, kPoints>;

  // Throws like Mpc, and std::invalid_argument for a tracked state out of range.
  Drmpc(const Model& model, const Settings& settings, const DrmpcSettings& drmpc = {});

  // Downsamples every row of `window` to C points, regenerates W_ext and runs the MPC.
  // A window outside the MPC's validity range (MpcSettings::reference_limit, NaN/Inf) or an
  // implausible x gives InvalidInput and u = 0, exactly as Mpc::step.
  Step step(const State& x, const ReferenceWindow& window) noexcept;

  // The C points of the tracked state (others zero): regenerates W_ext and runs the MPC.
  // Points beyond the tracked state's reference_limit (or NaN/Inf) give InvalidInput, u = 0.
  Step step_from_points(const State& x, const Points& points) noexcept;

  PolicyAction<Scalar, NU> act(const State& x, const ReferenceWindow& window) noexcept {
    const Step s = step(x, window);
    return {s.u, to_policy_status(s.status)};
  }
  PolicyAction<Scalar, NU> act_from_points(const State& x, const Points& points) noexcept {
    const Step s = step_from_points(x, points);
    return {s.u, to_policy_status(s.status)};
  }

  void reset() noexcept { mpc_.reset(); }

  [[nodiscard]] const Controller& mpc() const { return mpc_; }
  [[nodiscard]] const Extrapolator& extrapolator() const { return extrapolator_; }
  [[nodiscard]] const DrmpcSettings& drmpc_settings() const { return drmpc_; }
  // The window W_ext the MPC effectively received in the last step (regenerated on demand
  // from the kept points; not needed by the step itself).
  [[nodiscard]] ReferenceWindow regenerated_window() const {
    ReferenceWindow w;
    for (int r = 0; r < NX; ++r) {
      const Points p = points_.row(r).transpose();
      extrapolator_.regenerate(p, w.row(r));
    }
    return w;
  }
  // The C points of every state kept in the last step.
  [[nodiscard]] const PointMatrix& points() const { return points_; }

 private:
  using Problem = typename Controller::Problem;
  using Plan = typename Problem::Prediction;
  using InputVector = typename Problem::InputVector;

  void add_terms(int c, const Points& points) noexcept {
    if (points.isZero(Scalar(0))) return;
    plan_reference_.noalias() += plan_fold_.template middleCols<kPoints>(c * kPoints) * points;
    f_reference_.noalias() += f_fold_.template middleCols<kPoints>(c * kPoints) * points;
  }
  // InvalidInput through the MPC (a non-finite plan is refused before anything is used), so
  // the MPC forgets its warm start as on any refused step.
  Step refuse(const State& x) noexcept {
    plan_reference_.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    const Step s = mpc_.step_with_reference_terms(x, plan_reference_, f_reference_);
    plan_reference_.setZero();
    return s;
  }

  Controller mpc_;
  Extrapolator extrapolator_;
  DrmpcSettings drmpc_;
  int tracked_index_ = -1;  // position of the tracked state among the referenced ones
  Eigen::Matrix<Scalar, Problem::kPredictions, NX * kPoints> plan_fold_;
  Eigen::Matrix<Scalar, Problem::kInputVariables, NX * kPoints> f_fold_;
  Plan plan_reference_ = Plan::Zero();
  InputVector f_reference_ = InputVector::Zero();
  PointMatrix points_ = PointMatrix::Zero();
  Points row_points_ = Points::Zero();
};

// Entry points outside the class, as in Mpc (linear_mpc.hpp): RLMPC_EXTERN_TEMPLATES can then
// keep the common QUBE size out of every translation unit but one.
template <int NX, int NU, int N, int Factor, typename ScalarType, int NS>
Drmpc<NX, NU, N, Factor, ScalarType, NS>::Drmpc(const Model& model, const Settings& settings,
                                                const DrmpcSettings& drmpc)
    : mpc_(model, settings), extrapolator_(drmpc.method), drmpc_(drmpc) {
  if (drmpc.tracked_state < 0 || drmpc.tracked_state >= NX) {
    RLMPC_THROW(std::invalid_argument, "Drmpc: tracked state out of range");
  }
  const auto& problem = mpc_.problem();
  // Window columns 1..N enter the MPC (column 0 is the reference of the measured x(0)).
  const auto e = extrapolator_.weights().template bottomRows<N>();
  plan_fold_.setZero();
  f_fold_.setZero();
  // Column by column (mat-vecs: a matrix product would take Eigen's blocking workspace, tens
  // of kB of stack on a microcontroller).
  typename Problem::ReferenceSteps steps;
  InputVector column;
  for (int c = 0; c < problem.referenced_states(); ++c) {
    for (int p = 0; p < kPoints; ++p) {
      steps = e.col(p);
      auto plan = plan_fold_.col(c * kPoints + p);
      plan.setZero();
      problem.add_reference_plan(c, steps, plan);   // [K_r E; S_r E] (default layout)
      problem.complete_plan(State::Zero(), plan);  // Gamma_c K_r E (compact layout)
      problem.reference_linear_term(c, steps, column);
      f_fold_.col(c * kPoints + p) = column;
    }
    if (problem.referenced_state(c) == drmpc.tracked_state) tracked_index_ = c;
  }
}

template <int NX, int NU, int N, int Factor, typename ScalarType, int NS>
auto Drmpc<NX, NU, N, Factor, ScalarType, NS>::step(const State& x, const ReferenceWindow& window) noexcept
    -> Step {
  if (!mpc_.plausible_window(window)) return refuse(x);
  Sampler::downsample(window, points_);
  plan_reference_.setZero();
  f_reference_.setZero();
  const auto& problem = mpc_.problem();
  for (int c = 0; c < problem.referenced_states(); ++c) {
    row_points_ = points_.row(problem.referenced_state(c)).transpose();
    add_terms(c, row_points_);
  }
  return mpc_.step_with_reference_terms(x, plan_reference_, f_reference_);
}

template <int NX, int NU, int N, int Factor, typename ScalarType, int NS>
auto Drmpc<NX, NU, N, Factor, ScalarType, NS>::step_from_points(const State& x, const Points& points) noexcept
    -> Step {
  if (!(points.array().abs() <= mpc_.settings().reference_limit(drmpc_.tracked_state)).all()) {
    return refuse(x);
  }
  points_.setZero();
  points_.row(drmpc_.tracked_state) = points.transpose();
  plan_reference_.setZero();
  f_reference_.setZero();
  if (tracked_index_ >= 0) add_terms(tracked_index_, points);
  return mpc_.step_with_reference_terms(x, plan_reference_, f_reference_);
}

}  // namespace rlmpc

#if defined(RLMPC_EXTERN_TEMPLATES)
// The paper's DRMPC for the QUBE (N = 50, factor 10, double); see linear_mpc.hpp.
extern template class rlmpc::Drmpc<4, 1, 50, 10, double, 1>;
#endif
