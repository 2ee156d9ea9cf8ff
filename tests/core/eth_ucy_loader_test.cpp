// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <sstream>
#include <stdexcept>
#include <string>

#include "coconav/eval/eth_ucy.hpp"
#include "coconav/eval/eth_ucy_replay.hpp"

namespace coconav {
namespace eval {
namespace eth_ucy_loader_test {
namespace {

TEST(EthUcyLoader, ParsesFloatIdsTabsSpacesAndGaps) {
  // Frames 780, 790, 800 and (after an empty stretch) 830: smallest difference 10 -> steps
  // 0, 1, 2, 5. Ids written as floats are integers.
  std::istringstream in(
      "780\t1.0\t8.46\t3.59\n"
      "790 1.0 9.57 3.79\n"
      "\n"
      "800\t1.0\t10.67\t3.99\n800\t2.0\t13.64\t5.8\n"
      "830\t3\t0.5\t-0.5\n");
  const EthUcyScene s = parse_eth_ucy(in);
  EXPECT_EQ(s.rows, 5);
  EXPECT_DOUBLE_EQ(s.frame_step, 10.0);
  EXPECT_DOUBLE_EQ(s.first_frame, 780.0);
  ASSERT_EQ(s.frames.size(), 4u);
  EXPECT_EQ(s.frames[2].step, 2);
  EXPECT_EQ(s.frames[2].pedestrians.size(), 2u);
  EXPECT_EQ(s.frames[2].pedestrians[1].id, 2);
  EXPECT_DOUBLE_EQ(s.frames[2].pedestrians[1].position.x(), 13.64);
  EXPECT_DOUBLE_EQ(s.frames[2].pedestrians[1].radius_m, 0.25);
  EXPECT_EQ(s.frames[3].step, 5);
  EXPECT_EQ(s.last_step(), 5);
  EXPECT_EQ(s.off_grid_frames, 0);
}

TEST(EthUcyLoader, ExplicitStepOffGridAndMergedFrames) {
  // Step 6 given; frame 13 is 13/6 = 2.17 steps -> rounds to 2 (off grid); frame 12 is exactly
  // step 2, so 13 merges into it.
  std::istringstream in("0 1 0 0\n6 1 1 0\n12 1 2 0\n13 2 5 5\n");
  const EthUcyScene s = parse_eth_ucy(in, 6.0, 0.3);
  ASSERT_EQ(s.frames.size(), 3u);
  EXPECT_EQ(s.off_grid_frames, 1);
  EXPECT_EQ(s.merged_frames, 1);
  EXPECT_EQ(s.frames[2].pedestrians.size(), 2u);
  EXPECT_DOUBLE_EQ(s.frames[2].pedestrians[1].radius_m, 0.3);
}

TEST(EthUcyLoader, RejectsMalformedInputNamingTheLine) {
  auto fails_at = [](const std::string& text, const std::string& where) {
    std::istringstream in(text);
    try {
      parse_eth_ucy(in);
      ADD_FAILURE() << "expected an error for: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
    }
  };
  fails_at("0 1 0 0\n10 1 0\n", "line 2");        // 3 columns
  fails_at("0 1 0 0 7\n", "line 1");              // 5 columns
  fails_at("0 1.5 0 0\n", "non-integer");         // fractional id
  fails_at("10 1 0 0\n0 1 0 0\n", "not sorted");  // frames going backwards
  fails_at("0 1 nan 0\n", "line 1");              // NaN position
  EXPECT_THROW(load_eth_ucy("/nonexistent/scene.txt"), std::runtime_error);
  std::istringstream empty("");
  EXPECT_EQ(parse_eth_ucy(empty).last_step(), -1);
}

TEST(EthUcyLoader, DirectoryFromEnvironmentOrFallback) {
  // The fallback is returned when the variable is unset; an explicit setting wins.
  const char* saved = std::getenv("COCONAV_ETH_UCY_DIR");
  const std::string keep = saved ? saved : "";
  setenv("COCONAV_ETH_UCY_DIR", "/tmp/eth", 1);
  EXPECT_EQ(eth_ucy_dir("/fallback"), "/tmp/eth");
  unsetenv("COCONAV_ETH_UCY_DIR");
  EXPECT_EQ(eth_ucy_dir("/fallback"), "/fallback");
  if (saved) setenv("COCONAV_ETH_UCY_DIR", keep.c_str(), 1);
}

TEST(EthUcyReplay, CountsMaturedScoresAndRunsEmptySteps) {
  // One pedestrian walking +1 m per step over steps 0..19, then an empty stretch of 5 steps,
  // then one frame at step 25 (a new pedestrian). Horizon tau matures at steps k = tau..19 for
  // forecasts issued at 0..19-tau: n_tau = 20 - tau. Steps run = 26.
  EthUcyScene s;
  s.frame_step = 1.0;
  for (int k = 0; k < 20; ++k) {
    EthUcyFrame f;
    f.step = k;
    PedestrianObservation o;
    o.id = 1;
    o.position = Vec2(k, 0.0);
    f.pedestrians.push_back(o);
    s.frames.push_back(f);
  }
  EthUcyFrame last;
  last.step = 25;
  PedestrianObservation o;
  o.id = 2;
  last.pedestrians.push_back(o);
  s.frames.push_back(last);
  ReplayConfig c;
  c.horizon = 3;
  const ReplayResult r = replay_calibration(s, c);
  EXPECT_EQ(r.steps, 26);
  ASSERT_EQ(r.horizons.size(), 3u);
  for (int tau = 1; tau <= 3; ++tau) {
    const HorizonSummary& h = r.horizons[static_cast<std::size_t>(tau - 1)];
    EXPECT_EQ(h.tau, tau);
    EXPECT_EQ(h.n, 20 - tau);
    EXPECT_GE(h.coverage, 0.0);
    EXPECT_LE(h.coverage, 1.0);
    EXPECT_EQ(h.q_steps, 21);  // steps that issued a non-empty forecast: 0..19 and 25
  }
  // B: the first step has no forecast before it; the birth at step 25 follows an empty
  // forecast at 24 -> 1; the end of track 1 at step 20 -> 1 (missing). Total 2.
  EXPECT_EQ(r.perception_exceptions, 2);
}

}  // namespace
}  // namespace eth_ucy_loader_test
}  // namespace eval
}  // namespace coconav
