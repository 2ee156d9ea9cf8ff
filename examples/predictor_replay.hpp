// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The causal calibration replay of eval::replay_calibration (eval/eth_ucy_replay.hpp) with any
/// predictor in place of the constant-velocity one: TrackHistory -> ForecastArchive.evaluate ->
/// HorizonCalibrator.update -> predictor -> ForecastArchive.issue, one step per grid step of
/// the scene. Offline helper for the apps (allocates per run).

#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/eval/eth_ucy.hpp"
#include "coconav/eval/eth_ucy_replay.hpp"
#include "predictor_cli.hpp"

namespace coconav {
namespace cli {

/// eval::replay_calibration with `predictor` in place of constant velocity; it must forecast
/// config.horizon steps (its history length is config.history_length).
inline eval::ReplayResult replay_with_predictor(const eval::EthUcyScene& scene,
                                                const eval::ReplayConfig& config,
                                                AnyPredictor& predictor) {
  return eval::replay_calibration_with(
      scene, config, [&](const TrackHistory& t, Forecast& f) { predictor.predict(t, f); });
}

}  // namespace cli
}  // namespace coconav
