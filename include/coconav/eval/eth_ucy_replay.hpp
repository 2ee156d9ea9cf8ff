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
};

/// Per-horizon results of one replay.
struct HorizonSummary {
  int tau = 0;
  std::int64_t n = 0;        ///< matured scores (steps with >= 1 consistently matched track)
  std::int64_t covered = 0;  ///< of those, score <= q_raw issued with the forecast
  double coverage = std::numeric_limits<double>::quiet_NaN();  ///< covered / n
  /// Over the steps that issued a non-empty forecast: finite q_eff (metres) statistics and
  /// the fraction of those steps whose q_eff was +inf.
  std::int64_t q_steps = 0;
  double mean_q_eff = std::numeric_limits<double>::quiet_NaN();
  double median_q_eff = std::numeric_limits<double>::quiet_NaN();
  double inf_fraction = std::numeric_limits<double>::quiet_NaN();
};

struct ReplayResult {
  std::vector<HorizonSummary> horizons;    ///< index tau - 1
  std::int64_t steps = 0;                  ///< planning steps run (listed and empty)
  std::int64_t perception_exceptions = 0;  ///< steps with B_k = 1 (births count)
  std::int64_t rejected_overflow = 0;      ///< observations beyond max_tracks
  std::int64_t rejected_duplicate = 0;
};

/// Replays `scene` causally with the constant-velocity predictor. Steps 0..scene.last_step()
/// are all run; unlisted steps are empty frames (tracks end, empty forecasts are issued).
inline ReplayResult replay_calibration(const EthUcyScene& scene, const ReplayConfig& config) {
  TrackHistoryConfig hc;
  hc.history_length = config.history_length;
  hc.max_tracks = config.max_tracks;
  TrackHistory tracks(hc);
  ConstantVelocityConfig pc;
  pc.history_length = config.history_length;
  pc.horizon = config.horizon;
  ConstantVelocityPredictor predictor(pc);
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
      if (h.score <= h.issued_q_raw) ++sum.covered;
      calibrator.update(tau, h.score, h.issued_q_raw);
    }
    forecast.clear();
    predictor(tracks, forecast);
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

  for (std::size_t i = 0; i < H; ++i) {
    HorizonSummary& s = result.horizons[i];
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
  }
  return result;
}

}  // namespace eval
}  // namespace coconav
