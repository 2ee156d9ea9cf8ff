// SPDX-License-Identifier: MIT
// Per-horizon empirical coverage of CPI on the ETH, HOTEL and ZARA1 scenes with the
// constant-velocity predictor (L = 8, H = 12), alpha = 0.1. Numbers: docs/eth_ucy_calibration.md.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "coconav/eval/eth_ucy.hpp"
#include "coconav/eval/eth_ucy_replay.hpp"
#include "test_skip.hpp"

namespace coconav {
namespace eval {
namespace eth_ucy_calibration_test {
namespace {

/// The CPI parameter set used for the ETH/UCY figures (one set for all scenes, horizons and
/// both scores; chosen by the sweep in docs/eth_ucy_calibration.md).
ReplayConfig cpi_replay_config(JointScore score) {
  ReplayConfig c;
  c.score = score;
  c.calibrator.method = CalibratorMethod::kCpi;
  c.calibrator.cpi.alpha = 0.1;
  c.calibrator.cpi.learning_rate = 0.3;
  c.calibrator.cpi.k_i = 5.0;
  c.calibrator.cpi.c_sat = 1.0;
  c.calibrator.cpi.lr_window = 100;
  return c;
}

class EthUcyCalibration : public ::testing::TestWithParam<const char*> {};

TEST_P(EthUcyCalibration, CpiCoverageWithinTwoPointsOfTarget) {
  const std::string dir = eth_ucy_dir(COCONAV_ETH_UCY_DEFAULT_DIR);
  const std::string path = dir + "/" + GetParam() + ".txt";
  if (!std::ifstream(path)) {
    COCONAV_SKIP(coconav::testing::eth_ucy_missing(path));
  }
  const EthUcyScene scene = load_eth_ucy(path);
  for (JointScore score : {JointScore::kStacked, JointScore::kMax}) {
    const ReplayResult r = replay_calibration(scene, cpi_replay_config(score));
    ASSERT_EQ(r.horizons.size(), 12u);
    for (const HorizonSummary& h : r.horizons) {
      EXPECT_GT(h.n, 400) << GetParam() << " tau " << h.tau;
      EXPECT_NEAR(h.coverage, 0.9, 0.02)
          << GetParam() << " score " << to_string(score) << " tau " << h.tau;
      EXPECT_TRUE(std::isfinite(h.mean_q_eff));
    }
  }
}

/// One walker at 0.5 m per step along x, listed at steps 0..steps-1: constant velocity is exact
/// from its second observation on, and its first forecast (one observation: standing still)
/// misses by 0.5 tau m at horizon tau.
EthUcyScene straight_walker(int steps) {
  EthUcyScene scene;
  scene.frame_step = 1.0;
  for (int k = 0; k < steps; ++k) {
    EthUcyFrame f;
    f.step = k;
    f.frame_id = k;
    f.pedestrians.push_back(PedestrianObservation{7, Vec2(0.5 * k, 0.0), 0.25});
    scene.frames.push_back(f);
  }
  return scene;
}

TEST(EthUcyReplay, ScoreQuantileIsTheHindsightQuantileOfTheScores) {
  // alpha = 0.01 and fewer than 100 scores: the quantile is the largest score, the standstill
  // forecast of the walker's first step.
  ReplayConfig c = cpi_replay_config(JointScore::kMax);
  c.calibrator.cpi.alpha = 0.01;
  const ReplayResult r = replay_calibration(straight_walker(40), c);
  ASSERT_EQ(r.horizons.size(), 12u);
  for (const HorizonSummary& h : r.horizons) {
    EXPECT_EQ(h.n, 40 - h.tau) << "tau " << h.tau;
    EXPECT_NEAR(h.score_quantile, 0.5 * h.tau, 1e-9) << "tau " << h.tau;
  }
  // alpha = 0.1: 90% of the scores are exactly 0.
  const ReplayResult r10 =
      replay_calibration(straight_walker(40), cpi_replay_config(JointScore::kMax));
  for (const HorizonSummary& h : r10.horizons) EXPECT_EQ(h.score_quantile, 0.0) << h.tau;
}

TEST(EthUcyReplay, NewTrackScaleDividesTheFirstForecastsScore) {
  ReplayConfig c = cpi_replay_config(JointScore::kMax);
  c.calibrator.cpi.alpha = 0.01;
  c.new_track_scale = 4.0;
  const ReplayResult r = replay_calibration(straight_walker(40), c);
  for (const HorizonSummary& h : r.horizons)
    EXPECT_NEAR(h.score_quantile, 0.125 * h.tau, 1e-9) << "tau " << h.tau;
}

TEST(EthUcyReplay, MotionScalesFollowThePlannersRule) {
  // Track 1 accelerates along x (x_k = 0.05 k^2 m: a = 0.1 m per step^2 = 0.625 m/s^2 at
  // 0.4 s), track 2 appears at the last step.
  TrackHistory tracks(TrackHistoryConfig{8, 8});
  for (int k = 0; k < 5; ++k) {
    std::vector<PedestrianObservation> obs = {{1, Vec2(0.05 * k * k, 0.0), 0.25}};
    if (k == 4) obs.push_back({2, Vec2(5.0, 5.0), 0.25});
    tracks.update(k, obs);
  }
  Forecast f(12, 8);
  f.add(1, 0.25);
  f.add(2, 0.25);
  ReplayConfig c;
  c.new_track_scale = 3.0;
  c.acceleration_scale_s2pm = 1.0;
  c.acceleration_scale_max = 2.0;
  detail::apply_motion_scales(tracks, f, c);
  EXPECT_NEAR(f.scale(0), 1.625, 1e-9);
  EXPECT_EQ(f.scale(1), 3.0);
  // The factor is capped, and off leaves every scale at 1.
  Forecast g(12, 8);
  g.add(1, 0.25);
  c.acceleration_scale_s2pm = 10.0;
  detail::apply_motion_scales(tracks, g, c);
  EXPECT_EQ(g.scale(0), 2.0);
  Forecast h(12, 8);
  h.add(1, 0.25);
  detail::apply_motion_scales(tracks, h, ReplayConfig{});
  EXPECT_EQ(h.scale(0), 1.0);
}

TEST(EthUcyReplay, FeedbackAgainstQEffKeepsExactForecastsFromPumpingTheRadius) {
  // Scores of exactly 0 after the first step: once q_raw < 0, the paper's rule counts every 0
  // as a miss and the integrator drives q_eff up; against q_eff = max(0, q_raw) they are
  // covered.
  ReplayConfig paper = cpi_replay_config(JointScore::kMax);
  ReplayConfig eff = paper;
  eff.feedback_against_q_eff = true;
  const ReplayResult rp = replay_calibration(straight_walker(200), paper);
  const ReplayResult re = replay_calibration(straight_walker(200), eff);
  EXPECT_LT(re.horizons[0].mean_q_eff, rp.horizons[0].mean_q_eff);
  EXPECT_GT(re.horizons[0].coverage, rp.horizons[0].coverage);
}

// Named after the scene (".../eth" rather than ".../0").
std::string scene_name(const ::testing::TestParamInfo<const char*>& param_info) {
  return std::string(param_info.param);
}

INSTANTIATE_TEST_SUITE_P(Scenes, EthUcyCalibration, ::testing::Values("eth", "hotel", "zara1"),
                         scene_name);

}  // namespace
}  // namespace eth_ucy_calibration_test
}  // namespace eval
}  // namespace coconav
