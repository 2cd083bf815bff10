// Training data for the NNMPC (paper, "MPC design and NNMPC training": input [x, C(1,:)], output
// f_mpc(x, W_ext), the DRMPC's first move). Three sources, all seeded and reproducible:
//   1. random samples: a state drawn uniformly from a box slightly beyond the soft constraints
//      of the paper's Table III (|alpha| <= 0.45, |theta| <= 1.7, velocities over the range seen
//      in closed loop) and an independent reference from the training family;
//   2. closed-loop rollouts: the states a driver policy (the DRMPC itself, or, DAgger-style, the
//      NNMPC being trained) visits on the linear or nonlinear plant while tracking a reference of
//      the family, each perturbed by small Gaussian noise before labelling;
//   3. any labelled state the caller adds (add_labelled).
// Every label is Drmpc::act_from_points(x, C) of the DRMPC given at construction.
// The reference family (NnmpcReference): sinusoids A sin(w t + phi) (A, w, phi uniform in the
// settings' ranges), square waves of the same amplitudes and periods 2 pi / w, and steps between
// two random levels at a random time inside the horizon; each is sampled on the horizon grid and
// downsampled to the C points exactly as the policies do (reference/horizon_window.hpp,
// reference/downsampler.hpp). docs/nnmpc.md explains the choice of mix.
//
// Bounded and NaN-safe (issue 15): every loop runs a given count (negative counts and a dataset
// beyond kMaxSamples are refused up front); settings must be finite; a sample whose state,
// points or label is NaN/Inf is never added (NnmpcDataset::add throws, add_labelled counts it
// as a label failure), and a rollout stops at a non-finite action or state.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

#include "rlmpc/control/nnmpc.hpp"
#include "rlmpc/core/error.hpp"
#include "rlmpc/core/policy.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/eval/plant.hpp"
#include "rlmpc/reference/downsampler.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "rlmpc/rl/random.hpp"

namespace rlmpc {

enum class NnmpcReferenceKind : std::uint8_t { Sine, Square, Step };

// One reference of the training family; satisfies ReferenceSignal.
template <typename Scalar = double>
struct NnmpcReference {
  NnmpcReferenceKind kind = NnmpcReferenceKind::Sine;
  SineReference<Scalar> sine{};
  SquareReference<Scalar> square{};
  Scalar step_before = Scalar(0);  // level before step_time
  Scalar step_after = Scalar(0);   // level from step_time on
  Scalar step_time = Scalar(0);    // [s]

  [[nodiscard]] Scalar value(Scalar t) const {
    switch (kind) {
      case NnmpcReferenceKind::Sine: return sine.value(t);
      case NnmpcReferenceKind::Square: return square.value(t);
      case NnmpcReferenceKind::Step: return t >= step_time ? step_after : step_before;
    }
    return Scalar(0);
  }
};

// Where and how the data are drawn. Defaults: the QUBE-Servo 2 task of the paper (reset range
// |alpha| <= 0.1, |theta| <= 0.2; soft |alpha| <= 0.4, |theta| <= 1.5; hard 0.5 / 2 rad).
template <int NX, typename Scalar = double>
struct NnmpcDatasetSettings {
  using State = Eigen::Matrix<Scalar, NX, 1>;
  std::uint64_t seed = 20240601;
  Scalar sample_time = Scalar(0.01);  // Ts [s] of the horizon grid (paper)
  int tracked_state = 0;              // the state whose C points are features (x1 = theta)

  // Random samples: x uniform in [-state_half_range, +state_half_range]. Velocity ranges are
  // about 1.5x the largest seen with the DRMPC in closed loop on the family (docs/nnmpc.md).
  State state_half_range = default_state_half_range();

  // The reference family.
  Scalar amplitude_min = Scalar(0.3);  // sine / square amplitude [rad]
  Scalar amplitude_max = Scalar(1.5);
  Scalar frequency_min = Scalar(0.5);  // sine angular frequency, square 2 pi / period [rad/s]
  Scalar frequency_max = Scalar(2.5);
  Scalar step_level_max = Scalar(1.5);  // step levels uniform in [-max, +max]
  Scalar sine_fraction = Scalar(0.7);   // of references; the rest split evenly square / step
  Scalar square_fraction = Scalar(0.15);

  // Closed-loop rollouts.
  int rollout_steps = 700;  // 7 s at Ts = 0.01 s, the evaluation length of Table II
  State rollout_initial_half_range = default_initial_half_range();  // x0 uniform in this box
  Scalar zero_start_fraction = Scalar(0.25);  // rollouts from x0 = 0 with phase 0: Table II's case
  State label_noise_std = default_label_noise();  // perturbation of visited states before labelling
  Scalar abort_tracked_state = Scalar(2);  // stop a rollout beyond the hard constraints
  Scalar abort_pendulum_angle = Scalar(0.5);

  static State default_state_half_range() {
    State s = State::Zero();
    if constexpr (NX == 4) {
      s << Scalar(1.7), Scalar(0.45), Scalar(9), Scalar(12);
    } else {
      s.setOnes();
    }
    return s;
  }
  static State default_initial_half_range() {
    State s = State::Zero();
    if constexpr (NX == 4) s << Scalar(0.2), Scalar(0.1), Scalar(0), Scalar(0);
    return s;
  }
  static State default_label_noise() {
    State s = State::Zero();
    if constexpr (NX == 4) {
      s << Scalar(0.02), Scalar(0.01), Scalar(0.1), Scalar(0.1);
    } else {
      s.setConstant(Scalar(0.01));
    }
    return s;
  }
};

// Labelled samples: column i of features() is s_i = [x_i; C_i], labels()(i) the DRMPC's u_i.
template <int Features, typename Scalar = double>
class NnmpcDataset {
 public:
  static constexpr int kFeatures = Features;
  using FeatureVector = Eigen::Matrix<Scalar, Features, 1>;
  using FeatureMatrix = Eigen::Matrix<Scalar, Features, Eigen::Dynamic>;
  using LabelVector = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>;

  void reserve(int samples) {
    features_.reserve(static_cast<std::size_t>(samples) * Features);
    labels_.reserve(static_cast<std::size_t>(samples));
  }
  void clear() {
    features_.clear();
    labels_.clear();
  }
  // Throws std::invalid_argument (nothing added) if s or label is NaN/Inf.
  void add(const FeatureVector& s, Scalar label) {
    if (!s.allFinite() || !std::isfinite(label))
      RLMPC_THROW(std::invalid_argument, "NnmpcDataset::add: NaN/Inf feature or label");
    features_.insert(features_.end(), s.data(), s.data() + Features);
    labels_.push_back(label);
  }
  void append(const NnmpcDataset& other) {
    features_.insert(features_.end(), other.features_.begin(), other.features_.end());
    labels_.insert(labels_.end(), other.labels_.begin(), other.labels_.end());
  }

  [[nodiscard]] int size() const { return static_cast<int>(labels_.size()); }
  [[nodiscard]] Eigen::Map<const FeatureMatrix> features() const {
    return Eigen::Map<const FeatureMatrix>(features_.data(), Features, size());
  }
  [[nodiscard]] Eigen::Map<const LabelVector> labels() const {
    return Eigen::Map<const LabelVector>(labels_.data(), 1, size());
  }

  friend bool operator==(const NnmpcDataset& a, const NnmpcDataset& b) {
    return a.features_ == b.features_ && a.labels_ == b.labels_;
  }

 private:
  std::vector<Scalar> features_;
  std::vector<Scalar> labels_;
};

// What one add_* call did.
struct NnmpcDatasetReport {
  int added = 0;
  int label_failures = 0;    // DRMPC status not Ok: sample dropped
  int rollouts_aborted = 0;  // driver failed or the state left the hard constraints
};

// Draws and labels samples with the DRMPC `DrmpcT` (mpc/drmpc.hpp, single input). Set-up
// class: adding samples allocates (the dataset grows); labelling itself does not.
template <typename DrmpcT>
class NnmpcDatasetGenerator {
 public:
  using Scalar = typename DrmpcT::Scalar;
  static constexpr int kStates = DrmpcT::kStates;
  static constexpr int kHorizon = DrmpcT::kHorizon;
  static constexpr int kPoints = DrmpcT::kPoints;
  static constexpr int kFeatures = kStates + kPoints;
  static_assert(DrmpcT::kInputs == 1, "NnmpcDatasetGenerator: single-input DRMPC expected");
  // The largest dataset the generator fills (NnmpcDataset::size() is an int).
  static constexpr long long kMaxSamples = 1LL << 30;
  using State = typename DrmpcT::State;
  using Points = typename DrmpcT::Points;
  using ReferenceWindow = typename DrmpcT::ReferenceWindow;
  using Settings = NnmpcDatasetSettings<kStates, Scalar>;
  using Dataset = NnmpcDataset<kFeatures, Scalar>;
  using Reference = NnmpcReference<Scalar>;
  using Sampler = Downsampler<kHorizon, DrmpcT::kFactor>;

  // Throws std::invalid_argument on inconsistent settings (empty ranges, fractions outside
  // [0, 1], tracked state out of range, non-positive sample time or rollout length, NaN/Inf).
  NnmpcDatasetGenerator(const DrmpcT& labeller, const Settings& settings)
      : labeller_(labeller), settings_(settings), rng_(settings.seed) {
    const auto& s = settings;
    const auto finite = [](Scalar v) { return std::isfinite(static_cast<double>(v)); };
    if (!(s.sample_time > 0) || !finite(s.sample_time)) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: sample time must be finite and > 0");
    }
    if (!finite(s.amplitude_max) || !finite(s.frequency_max) || !(s.step_level_max >= 0) || !finite(s.step_level_max)) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: amplitude, frequency and step ranges must be finite");
    }
    if (!(s.abort_tracked_state > 0) || !(s.abort_pendulum_angle > 0)) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: the abort limits must be > 0");
    }
    if (!s.state_half_range.allFinite() || !s.rollout_initial_half_range.allFinite() || !s.label_noise_std.allFinite()) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: ranges and noise must be finite");
    }
    if (s.tracked_state < 0 || s.tracked_state >= kStates) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: tracked state out of range");
    }
    if (!(s.amplitude_min >= 0 && s.amplitude_max >= s.amplitude_min)) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: need 0 <= amplitude_min <= amplitude_max");
    }
    if (!(s.frequency_min > 0 && s.frequency_max >= s.frequency_min)) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: need 0 < frequency_min <= frequency_max");
    }
    if (!(s.sine_fraction >= 0 && s.square_fraction >= 0 && s.sine_fraction + s.square_fraction <= 1)) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: reference fractions must lie in [0, 1]");
    }
    if (!(s.zero_start_fraction >= 0 && s.zero_start_fraction <= 1)) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: zero_start_fraction must lie in [0, 1]");
    }
    if (s.rollout_steps < 1) RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: rollout_steps must be >= 1");
    if (!(s.state_half_range.array() >= 0).all() || !(s.rollout_initial_half_range.array() >= 0).all() ||
        !(s.label_noise_std.array() >= 0).all()) {
      RLMPC_THROW(std::invalid_argument, "NnmpcDatasetGenerator: ranges and noise must be >= 0");
    }
  }

  [[nodiscard]] const Settings& settings() const { return settings_; }
  [[nodiscard]] RandomEngine& random_engine() { return rng_; }

  // The DRMPC's first move for (x, points), or false if its status is not Ok.
  bool label(const State& x, const Points& points, Scalar& u) noexcept {
    const auto action = labeller_.act_from_points(x, points);
    u = action.u(0);
    return action.status == PolicyStatus::Ok;
  }

  // A random member of the family; with zero_phase the sinusoid/square starts at t = 0 like
  // Table II's references.
  Reference random_reference(bool zero_phase = false) {
    const auto& s = settings_;
    Reference r;
    const double pick = rng_.uniform();
    const Scalar amplitude = uniform(s.amplitude_min, s.amplitude_max);
    const Scalar frequency = uniform(s.frequency_min, s.frequency_max);
    const Scalar sign = rng_.uniform() < 0.5 ? Scalar(-1) : Scalar(1);
    if (pick < s.sine_fraction) {
      r.kind = NnmpcReferenceKind::Sine;
      r.sine.amplitude = sign * amplitude;
      r.sine.angular_frequency = frequency;
      r.sine.phase = zero_phase ? Scalar(0) : uniform(Scalar(0), Scalar(2 * std::numbers::pi));
    } else if (pick < s.sine_fraction + s.square_fraction) {
      r.kind = NnmpcReferenceKind::Square;
      r.square.amplitude = sign * amplitude;
      r.square.period = Scalar(2 * std::numbers::pi) / frequency;
      r.square.delay = zero_phase ? Scalar(0) : -uniform(Scalar(0), r.square.period);
    } else {
      r.kind = NnmpcReferenceKind::Step;
      r.step_before = zero_phase ? Scalar(0) : uniform(-s.step_level_max, s.step_level_max);
      r.step_after = uniform(-s.step_level_max, s.step_level_max);
      // Anywhere inside the horizon (or already past), so every position of the edge is seen.
      r.step_time = uniform(Scalar(-0.1), Scalar(kHorizon) * s.sample_time);
    }
    return r;
  }

  // The C points of `reference` seen at time t (the tracked row of the horizon window).
  void reference_points(const Reference& reference, Scalar t, Points& points) {
    fill_horizon_window(reference, t, settings_.sample_time, window_, settings_.tracked_state);
    Sampler::downsample_row(window_, settings_.tracked_state, points);
  }

  // `count` random samples (state box x reference family).
  NnmpcDatasetReport add_random_samples(int count, Dataset& out) {
    NnmpcDatasetReport report;
    check_growth("add_random_samples", count, 1, out);
    out.reserve(out.size() + count);
    for (int i = 0; i < count; ++i) {
      State x;
      for (int j = 0; j < kStates; ++j) x(j) = uniform(-settings_.state_half_range(j), settings_.state_half_range(j));
      const Reference reference = random_reference();
      reference_points(reference, Scalar(0), points_);
      add_labelled(x, points_, out, report);
    }
    return report;
  }

  // `rollouts` closed-loop runs of `driver` (any Policy with the DRMPC's sizes, e.g. the DRMPC
  // or an Nnmpc being trained) on `plant`, each on a fresh random reference; every visited state,
  // plus label noise, is labelled by the DRMPC. A rollout stops early if the driver fails or the
  // state leaves the hard constraints.
  template <typename PlantT, typename DriverT>
    requires Plant<PlantT> && Policy<DriverT> && (DriverT::kStates == kStates) &&
             (DriverT::kHorizon == kHorizon)
  NnmpcDatasetReport add_rollouts(const PlantT& plant, DriverT& driver, int rollouts, Dataset& out) {
    NnmpcDatasetReport report;
    const auto& s = settings_;
    check_growth("add_rollouts", rollouts, s.rollout_steps, out);
    out.reserve(out.size() + rollouts * s.rollout_steps);
    typename DriverT::ReferenceWindow driver_window;
    for (int r = 0; r < rollouts; ++r) {
      const bool zero_start = rng_.uniform() < s.zero_start_fraction;
      const Reference reference = random_reference(zero_start);
      State x = State::Zero();
      if (!zero_start) {
        for (int j = 0; j < kStates; ++j) {
          x(j) = uniform(-s.rollout_initial_half_range(j), s.rollout_initial_half_range(j));
        }
      }
      driver.reset();
      for (int k = 0; k < s.rollout_steps; ++k) {
        const Scalar t = static_cast<Scalar>(k) * s.sample_time;
        fill_horizon_window(reference, t, s.sample_time, driver_window, s.tracked_state);
        const auto action = driver.act(x.template cast<typename DriverT::Scalar>(), driver_window);
        Sampler::downsample_row(driver_window, s.tracked_state, points_);
        State noisy = x;
        for (int j = 0; j < kStates; ++j) noisy(j) += s.label_noise_std(j) * Scalar(rng_.normal());
        add_labelled(noisy, points_, out, report);
        if (action.status != PolicyStatus::Ok || !action.u.allFinite()) {
          ++report.rollouts_aborted;
          break;
        }
        typename PlantT::Input u;
        u(0) = action.u(0);
        x = plant.next(x, u);
        if (!x.allFinite() || std::abs(x(s.tracked_state)) > s.abort_tracked_state ||
            (kStates > 1 && std::abs(x(1)) > s.abort_pendulum_angle)) {
          ++report.rollouts_aborted;
          break;
        }
      }
    }
    return report;
  }

  // Labels (x, points) with the DRMPC and appends it; drops it (counted as a label failure) if
  // the DRMPC fails or x, points or the label is NaN/Inf.
  void add_labelled(const State& x, const Points& points, Dataset& out, NnmpcDatasetReport& report) {
    Scalar u = Scalar(0);
    if (!x.allFinite() || !points.allFinite() || !label(x, points, u) || !std::isfinite(u)) {
      ++report.label_failures;
      return;
    }
    nnmpc_features(x, points, features_);
    out.add(features_, u);
    ++report.added;
  }

 private:
  // Throws std::invalid_argument for a negative count or a dataset that would pass kMaxSamples.
  static void check_growth(const char* what, int count, int per_count, const Dataset& out) {
    if (count < 0)
      RLMPC_THROW(std::invalid_argument, detail::message("NnmpcDatasetGenerator::", what, ": negative count"));
    const long long total = static_cast<long long>(out.size()) + static_cast<long long>(count) * per_count;
    if (total > kMaxSamples) {
      RLMPC_THROW(std::invalid_argument,
          detail::message("NnmpcDatasetGenerator::", what, ": the dataset would hold ", total,
                                                  " samples, more than ", kMaxSamples));
    }
  }

  Scalar uniform(Scalar lo, Scalar hi) { return lo + (hi - lo) * static_cast<Scalar>(rng_.uniform()); }

  DrmpcT labeller_;
  Settings settings_;
  RandomEngine rng_;
  ReferenceWindow window_ = ReferenceWindow::Zero();
  Points points_ = Points::Zero();
  typename Dataset::FeatureVector features_ = Dataset::FeatureVector::Zero();
};

}  // namespace rlmpc
