// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The causal calibration replay of eval::replay_calibration (eval/eth_ucy_replay.hpp) with any
/// predictor in place of the constant-velocity one: TrackHistory -> ForecastArchive.evaluate ->
/// HorizonCalibrator.update -> predictor -> ForecastArchive.issue, one step per grid step of
/// the scene. Offline helper for the apps (allocates per run).

#include <algorithm>
#include <cmath>
#include <vector>

#include "coconav/conformal/horizon_calibrator.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/eval/eth_ucy.hpp"
#include "coconav/eval/eth_ucy_replay.hpp"
#include "coconav/scoring/forecast_archive.hpp"
#include "predictor_cli.hpp"

namespace coconav {
namespace cli {

/// Same loop and statistics as eval::replay_calibration; `predictor` must forecast
/// config.horizon steps (its history length is config.history_length).
inline eval::ReplayResult replay_with_predictor(const eval::EthUcyScene& scene,
                                                const eval::ReplayConfig& config,
                                                AnyPredictor& predictor) {
  TrackHistory tracks(TrackHistoryConfig{config.history_length, config.max_tracks});
  ArchiveConfig ac;
  ac.horizon = config.horizon;
  ac.max_tracks = config.max_tracks;
  ac.score = config.score;
  ForecastArchive archive(ac);
  HorizonCalibrator calibrator(config.horizon, config.calibrator);
  Forecast forecast(config.horizon, config.max_tracks);

  const auto H = static_cast<std::size_t>(config.horizon);
  eval::ReplayResult result;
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
      eval::HorizonSummary& sum = result.horizons[static_cast<std::size_t>(tau - 1)];
      ++sum.n;
      const double issued =
          config.feedback_against_q_eff && h.issued_q_raw < 0.0 ? 0.0 : h.issued_q_raw;
      if (h.score <= issued) ++sum.covered;
      if (std::isfinite(h.score)) scores[static_cast<std::size_t>(tau - 1)].push_back(h.score);
      calibrator.update(tau, h.score, issued);
    }
    forecast.clear();
    predictor.predict(tracks, forecast);
    eval::detail::apply_motion_scales(tracks, forecast, config);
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

  eval::detail::finish_replay_summaries(result.horizons, finite_q, inf_q, scores,
                                        config.calibrator.alpha());
  return result;
}

}  // namespace cli
}  // namespace coconav
