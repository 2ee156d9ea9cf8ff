// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Causal calibration replay over a recorded scene: TrackHistory -> ForecastArchive.evaluate ->
/// HorizonCalibrator.update -> predictor -> ForecastArchive.issue, one planning step per grid
/// step of the scene (Algorithm 1 without the robot). Measures per-horizon empirical coverage
/// of the issued thresholds on real prediction errors. Offline helper (allocates per run).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "coconav/conformal/calibrator.hpp"
#include "coconav/conformal/horizon_calibrator.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/eval/eth_ucy.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/scoring/forecast_archive.hpp"
#include "coconav/scoring/score.hpp"

namespace coconav {
namespace eval {

struct ReplayConfig {
  int history_length = 8;  ///< L, steps
  int horizon = 12;        ///< H, steps
  int max_tracks = 64;     ///< capacity of history, forecast and archive
  JointScore score = JointScore::kStacked;
  CalibratorConfig calibrator;  ///< method and parameters (alpha lives in the method's config)
  /// Per-pedestrian scale of a track observed once, >= 1, as PlannerConfig::new_track_scale:
  /// its forecast's scale is multiplied by this, so that the calibrators score its error / this
  /// (docs/scoring.md, "Per-pedestrian scales"). 1 (default): every scale is the predictor's.
  double new_track_scale = 1.0;
  /// Per-pedestrian motion scales, c in s^2/m, >= 0, as PlannerConfig::acceleration_scale_s2pm:
  /// a track observed at least twice has its forecast's scale multiplied by min(max, 1 + c |a|),
  /// |a| its recent acceleration on the grid of `step_s` (the mean of its last two velocity
  /// changes, one with three positions, 0 with two). 0 (default): off.
  double acceleration_scale_s2pm = 0.0;
  double acceleration_scale_max = 2.0;  ///< largest motion factor, >= 1
  double step_s = 0.4;                  ///< grid step of the scene, seconds (the benchmark's)
  /// Feedback against the threshold used, e^eff = 1{s > max(0, q^raw)}, as
  /// PlannerConfig::feedback = kEffectiveThreshold (the composition); false: against q^raw (the
  /// paper). Coverage is counted with the same rule as the feedback.
  bool feedback_against_q_eff = false;
};

/// `base` with the calibration of the `coconav` composition (PlannerConfig's defaults, tested
/// against them): CPI with the scale-relative integrator gain, feedback against q^eff and the
/// per-pedestrian motion scales (c = 1 s^2/m, at most 2). The score, the horizon and the
/// new-track scale stay `base`'s.
inline ReplayConfig composition_replay_config(ReplayConfig base) {
  base.calibrator = coconav::detail::composition_calibrator_defaults();
  base.feedback_against_q_eff = true;
  base.acceleration_scale_s2pm = 1.0;
  base.acceleration_scale_max = 2.0;
  return base;
}

namespace detail {

/// Multiplies the scale of every forecast by its track's motion factor, as CoCoNavPlanner
/// does (coconav::motion_scale).
inline void apply_motion_scales(const TrackHistory& tracks, Forecast& forecast,
                                const ReplayConfig& config) {
  if (config.new_track_scale == 1.0 && !(config.acceleration_scale_s2pm > 0.0)) return;
  for (int j = 0; j < forecast.size(); ++j) {
    const int i = tracks.find(forecast.id(j));
    if (i < 0) continue;
    const double factor = motion_scale(tracks, i, config.step_s, config.acceleration_scale_s2pm,
                                       config.acceleration_scale_max, config.new_track_scale);
    if (factor != 1.0) forecast.set_scale(j, forecast.scale(j) * factor);
  }
}

}  // namespace detail

/// Per-horizon results of one replay.
struct HorizonSummary {
  int tau = 0;
  std::int64_t n = 0;  ///< matured scores (steps with >= 1 consistently matched track)
  /// Of those, score <= q_raw issued with the forecast (with ReplayConfig::feedback_against_q_eff:
  /// score <= max(0, q_raw), the threshold the composition uses).
  std::int64_t covered = 0;
  double coverage = std::numeric_limits<double>::quiet_NaN();  ///< covered / n
  /// Over the steps that issued a non-empty forecast: finite q_eff (metres) statistics and
  /// the fraction of those steps whose q_eff was +inf.
  std::int64_t q_steps = 0;
  double mean_q_eff = std::numeric_limits<double>::quiet_NaN();
  double median_q_eff = std::numeric_limits<double>::quiet_NaN();
  double inf_fraction = std::numeric_limits<double>::quiet_NaN();
  /// The empirical (1 - alpha) quantile of the n matured scores, metres: the smallest fixed
  /// threshold that would have covered a share 1 - alpha of them in hindsight (the ceil((1 -
  /// alpha) n)-th smallest score; NaN when n = 0). It depends on the predictor and the score
  /// only, not on the calibrator, so it tells a predictor's radius apart from the calibrator's
  /// dynamics around it.
  double score_quantile = std::numeric_limits<double>::quiet_NaN();
};

struct ReplayResult {
  std::vector<HorizonSummary> horizons;    ///< index tau - 1
  std::int64_t steps = 0;                  ///< planning steps run (listed and empty)
  std::int64_t perception_exceptions = 0;  ///< steps with B_k = 1 (births count)
  std::int64_t rejected_overflow = 0;      ///< observations beyond max_tracks
  std::int64_t rejected_duplicate = 0;
};

namespace detail {

/// Fills the statistics of `horizons` from the per-horizon issued finite radii, the counts of
/// infinite ones and the matured scores (all index tau - 1); sorts the vectors in place.
inline void finish_replay_summaries(std::vector<HorizonSummary>& horizons,
                                    std::vector<std::vector<double>>& finite_q,
                                    const std::vector<std::int64_t>& inf_q,
                                    std::vector<std::vector<double>>& scores, double alpha) {
  for (std::size_t i = 0; i < horizons.size(); ++i) {
    HorizonSummary& s = horizons[i];
    s.tau = static_cast<int>(i) + 1;
    if (s.n > 0) s.coverage = static_cast<double>(s.covered) / static_cast<double>(s.n);
    std::vector<double>& q = finite_q[i];
    s.q_steps = static_cast<std::int64_t>(q.size()) + inf_q[i];
    if (s.q_steps > 0)
      s.inf_fraction = static_cast<double>(inf_q[i]) / static_cast<double>(s.q_steps);
    if (!q.empty()) {
      double total = 0.0;
      for (double v : q) total += v;
      s.mean_q_eff = total / static_cast<double>(q.size());
      std::sort(q.begin(), q.end());
      const std::size_t m = q.size() / 2;
      s.median_q_eff = q.size() % 2 == 1 ? q[m] : 0.5 * (q[m - 1] + q[m]);
    }
    std::vector<double>& sc = scores[i];
    if (!sc.empty()) {
      std::sort(sc.begin(), sc.end());
      const double rank = std::ceil((1.0 - alpha) * static_cast<double>(sc.size()));
      const auto r =
          static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(sc.size())));
      s.score_quantile = sc[r - 1];
    }
  }
}

}  // namespace detail

/// The causal replay loop with any predictor: `predict(tracks, forecast)` fills the forecast of
/// the tracked pedestrians (config.horizon steps) at every step. Steps 0..scene.last_step() are
/// all run; unlisted steps are empty frames (tracks end, empty forecasts are issued).
template <class Predict>
ReplayResult replay_calibration_with(const EthUcyScene& scene, const ReplayConfig& config,
                                     Predict&& predict) {
  TrackHistoryConfig hc;
  hc.history_length = config.history_length;
  hc.max_tracks = config.max_tracks;
  TrackHistory tracks(hc);
  ArchiveConfig ac;
  ac.horizon = config.horizon;
  ac.max_tracks = config.max_tracks;
  ac.score = config.score;
  ForecastArchive archive(ac);
  HorizonCalibrator calibrator(config.horizon, config.calibrator);
  Forecast forecast(config.horizon, config.max_tracks);

  const auto H = static_cast<std::size_t>(config.horizon);
  ReplayResult result;
  result.horizons.resize(H);
  std::vector<std::vector<double>> finite_q(H);
  std::vector<std::int64_t> inf_q(H, 0);
  std::vector<std::vector<double>> scores(H);
  const std::vector<PedestrianObservation> empty;
  const Vec2 robot = Vec2::Zero();  // no robot: relevance radius is infinite

  std::size_t next = 0;
  for (std::int64_t k = 0; k <= scene.last_step(); ++k) {
    const bool listed = next < scene.frames.size() && scene.frames[next].step == k;
    const auto& observed = listed ? scene.frames[next++].pedestrians : empty;
    const TrackUpdateStatus st = tracks.update(k, observed);
    result.rejected_overflow += st.rejected_overflow;
    result.rejected_duplicate += st.rejected_duplicate;
    const ArchiveReport& report = archive.evaluate(k, tracks, robot);
    if (report.perception_exception()) ++result.perception_exceptions;
    for (int tau = 1; tau <= config.horizon; ++tau) {
      const HorizonScore& h = report.per_tau[static_cast<std::size_t>(tau - 1)];
      if (!h.available) continue;
      HorizonSummary& sum = result.horizons[static_cast<std::size_t>(tau - 1)];
      ++sum.n;
      const double issued =
          config.feedback_against_q_eff && h.issued_q_raw < 0.0 ? 0.0 : h.issued_q_raw;
      if (h.score <= issued) ++sum.covered;
      if (std::isfinite(h.score)) scores[static_cast<std::size_t>(tau - 1)].push_back(h.score);
      calibrator.update(tau, h.score, issued);
    }
    forecast.clear();
    predict(static_cast<const TrackHistory&>(tracks), forecast);
    detail::apply_motion_scales(tracks, forecast, config);
    if (!forecast.empty()) {
      for (std::size_t i = 0; i < H; ++i) {
        const double q = calibrator.q_eff(static_cast<int>(i) + 1);
        if (std::isfinite(q)) {
          finite_q[i].push_back(q);
        } else {
          ++inf_q[i];
        }
      }
    }
    archive.issue(k, forecast, calibrator.q_raw_all(), robot);
    ++result.steps;
  }

  detail::finish_replay_summaries(result.horizons, finite_q, inf_q, scores,
                                  config.calibrator.alpha());
  return result;
}

/// Replays `scene` causally with the constant-velocity predictor (L = config.history_length).
inline ReplayResult replay_calibration(const EthUcyScene& scene, const ReplayConfig& config) {
  ConstantVelocityConfig pc;
  pc.history_length = config.history_length;
  pc.horizon = config.horizon;
  ConstantVelocityPredictor predictor(pc);
  return replay_calibration_with(scene, config,
                                 [&](const TrackHistory& t, Forecast& f) { predictor(t, f); });
}

}  // namespace eval
}  // namespace coconav
