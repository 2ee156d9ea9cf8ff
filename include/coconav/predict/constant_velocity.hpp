// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The default predictor: constant velocity over the recent history.

#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/predict/predictor.hpp"

namespace coconav {

struct ConstantVelocityConfig {
  int history_length = 8;  ///< L: points used for the velocity estimate, >= 1
  int horizon = 12;        ///< H: forecast steps, >= 1

  /// @throws ConfigError naming the field.
  void validate() const {
    detail::require(history_length >= 1, "ConstantVelocityConfig::history_length",
                    "must be at least 1");
    detail::require(horizon >= 1, "ConstantVelocityConfig::horizon", "must be at least 1");
  }
};

/// yhat_{k,j}^tau = y_{k,j} + tau v_j with the per-step velocity
/// v_j = (y_{k,j} - y_{k-m+1,j}) / (m - 1), m = min(n_j, L) the points available (n_j = stored
/// history of track j); v_j = 0 when m == 1. Units: metres and metres per planning step.
///
/// Forecasts every track of the history, in history order, until `out` is full.
/// Returns false when
/// - `out.horizon() != H`: `out` is left untouched (so it stays empty when the caller cleared
///   it, as the contract requires);
/// - `out` fills up before every track is forecast: `out` then holds the first
///   `out.capacity()` tracks in history order (partial, usable; the others are charged to B).
/// Returns true otherwise (also for an empty history).
class ConstantVelocityPredictor {
 public:
  ConstantVelocityPredictor() : ConstantVelocityPredictor(ConstantVelocityConfig{}) {}
  /// @throws ConfigError when `config` is invalid.
  explicit ConstantVelocityPredictor(const ConstantVelocityConfig& config) : config_(config) {
    config_.validate();
  }

  const ConstantVelocityConfig& config() const noexcept { return config_; }

  bool operator()(const TrackHistory& tracks, Forecast& out) const noexcept {
    if (out.horizon() != config_.horizon) return false;
    for (int i = 0; i < tracks.size(); ++i) {
      const int j = out.add(tracks.id(i), tracks.radius(i));
      if (j < 0) return false;
      const int m =
          tracks.length(i) < config_.history_length ? tracks.length(i) : config_.history_length;
      const Vec2& newest = tracks.position(i, 0);
      const Vec2 v = m > 1 ? Vec2((newest - tracks.position(i, m - 1)) / static_cast<double>(m - 1))
                           : Vec2(Vec2::Zero());
      for (int tau = 1; tau <= config_.horizon; ++tau)
        out.at(j, tau) = newest + static_cast<double>(tau) * v;
    }
    return true;
  }

 private:
  ConstantVelocityConfig config_;
};

static_assert(is_predictor_v<ConstantVelocityPredictor>,
              "ConstantVelocityPredictor must satisfy the predictor contract");
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
static_assert(PredictorFor<ConstantVelocityPredictor>,
              "ConstantVelocityPredictor must satisfy the predictor contract");
#endif

}  // namespace coconav
