// Exploration noise for a deterministic policy, a_t = mu(s_t) + N_t (paper: "Neural Network
// Approximated MPC (NNMPC) and Reinforcement Learning" and Algorithm 1). Two processes, both
// seeded and with a decaying scale:
//   Gaussian:            N_t = sigma_t * xi_t,                             xi_t ~ N(0, I)
//   Ornstein-Uhlenbeck:  N_{t+1} = N_t + theta (mu - N_t) dt + sigma_t sqrt(dt) xi_t
// (Lillicrap et al. 2015 used OU with theta = 0.15, sigma = 0.2.) The scale decays as
// sigma <- max(sigma_min, sigma * step_decay) after every sample and
// sigma <- max(sigma_min, sigma * episode_decay) at every reset(), i.e. per episode.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include <Eigen/Core>

#include "rlmpc/core/error.hpp"
#include "rlmpc/rl/random.hpp"

namespace rlmpc {

enum class NoiseKind : std::uint8_t {
  None,               // act deterministically
  Gaussian,           // independent in time
  OrnsteinUhlenbeck,  // temporally correlated, mean-reverting
};

[[nodiscard]] constexpr const char* to_string(NoiseKind kind) {
  switch (kind) {
    case NoiseKind::None: return "none";
    case NoiseKind::Gaussian: return "gaussian";
    case NoiseKind::OrnsteinUhlenbeck: return "ornstein-uhlenbeck";
  }
  return "unknown";
}

// Settings of the exploration noise. `scale` is sigma in the units the noise is added in (the
// DDPG learner adds the noise to the actor's output and passes scale = fraction * bound).
template <typename Scalar = double>
struct NoiseSettings {
  NoiseKind kind = NoiseKind::OrnsteinUhlenbeck;
  Scalar scale = Scalar(0.2);           // sigma_0 (Lillicrap et al.: 0.2)
  Scalar theta = Scalar(0.15);          // OU mean-reversion rate, 1/s (Lillicrap et al.: 0.15)
  Scalar time_step = Scalar(0.01);      // OU dt, s (the paper's sample time Ts)
  Scalar mean = Scalar(0);              // OU long-run mean mu
  Scalar step_decay = Scalar(1);        // sigma factor per sample (1: no decay)
  Scalar episode_decay = Scalar(1);     // sigma factor per reset() (1: no decay)
  Scalar min_scale = Scalar(0);         // sigma never decays below this
};

// One noise process of dimension Dim. sample() is allocation-free and noexcept.
template <typename Scalar, int Dim>
class ExplorationNoise {
 public:
  using Vector = Eigen::Matrix<Scalar, Dim, 1>;

  // Throws std::invalid_argument on negative scales, dt <= 0 or decay factors outside (0, 1].
  explicit ExplorationNoise(const NoiseSettings<Scalar>& settings = {}, std::uint64_t seed = 0)
      : settings_(settings), scale_(settings.scale), rng_(seed) {
    if (!(settings.scale >= 0) || !(settings.min_scale >= 0)) {
      RLMPC_THROW(std::invalid_argument, "ExplorationNoise: scale and min_scale must be >= 0");
    }
    if (!(settings.time_step > 0) || !(settings.theta >= 0)) {
      RLMPC_THROW(std::invalid_argument, "ExplorationNoise: time_step must be > 0 and theta >= 0");
    }
    if (!(settings.step_decay > 0 && settings.step_decay <= 1) ||
        !(settings.episode_decay > 0 && settings.episode_decay <= 1)) {
      RLMPC_THROW(std::invalid_argument, "ExplorationNoise: decay factors must lie in (0, 1]");
    }
    state_.setConstant(settings.mean);
  }

  // The next noise vector N_t; then decays the scale by step_decay.
  Vector sample() noexcept {
    switch (settings_.kind) {
      case NoiseKind::None:
        state_.setZero();
        break;
      case NoiseKind::Gaussian:
        for (int i = 0; i < Dim; ++i) state_(i) = scale_ * static_cast<Scalar>(rng_.normal());
        break;
      case NoiseKind::OrnsteinUhlenbeck: {
        const Scalar dt = settings_.time_step;
        const Scalar diffusion = scale_ * std::sqrt(dt);
        for (int i = 0; i < Dim; ++i) {
          state_(i) += settings_.theta * (settings_.mean - state_(i)) * dt +
                       diffusion * static_cast<Scalar>(rng_.normal());
        }
        break;
      }
    }
    scale_ = std::max(settings_.min_scale, scale_ * settings_.step_decay);
    return state_;
  }

  // Start of an episode: the OU process restarts at its mean; the scale decays by episode_decay.
  void reset() noexcept {
    state_.setConstant(settings_.mean);
    scale_ = std::max(settings_.min_scale, scale_ * settings_.episode_decay);
  }

  // Current sigma.
  [[nodiscard]] Scalar scale() const noexcept { return scale_; }
  void set_scale(Scalar scale) noexcept { scale_ = std::max(settings_.min_scale, scale); }
  [[nodiscard]] const NoiseSettings<Scalar>& settings() const noexcept { return settings_; }
  // The last value returned by sample() (the OU state).
  [[nodiscard]] const Vector& value() const noexcept { return state_; }

 private:
  NoiseSettings<Scalar> settings_;
  Scalar scale_;
  RandomEngine rng_;
  Vector state_;
};

}  // namespace rlmpc
