// SPDX-License-Identifier: MIT
#include "coconav/predict/social_force.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "core/track_paths.hpp"

namespace coconav {
namespace predict_social_force_test {
namespace {

using track_paths::history_of;
using track_paths::line;

// A lone pedestrian walking straight at constant speed has v(0) = v^0 and no force acts: the
// forecast is exactly constant velocity (0.5 m per 0.4 s step).
TEST(SocialForcePredictor, LoneWalkerIsConstantVelocity) {
  SocialForcePredictor p;
  const TrackHistory h = history_of({line(Vec2(0, 0), Vec2(0.5, 0), 8)});
  Forecast out(12, 16);
  ASSERT_TRUE(p(h, out));
  for (int tau = 1; tau <= 12; ++tau)
    EXPECT_LT((out.at(0, tau) - Vec2(3.5 + 0.5 * tau, 0)).norm(), 1e-9) << tau;
}

// Jitter of 0.02 m around a fixed point is slower than standing_speed_mps: the person stands.
TEST(SocialForcePredictor, StandingPersonStaysPut) {
  std::vector<Vec2> pts;
  for (int k = 0; k < 8; ++k) pts.emplace_back(2.0 + (k % 2 ? 0.02 : -0.02), 1.0);
  SocialForcePredictor p;
  Forecast out(12, 16);
  ASSERT_TRUE(p(history_of({pts}), out));
  EXPECT_LT((out.at(0, 12) - pts.back()).norm(), 1e-9);
}

// Two pedestrians walking head-on, 0.1 m apart laterally: at constant velocity they meet at
// tau = 5 with their centres 0.1 m apart. The repulsion must keep them further apart at every
// step (the closest approach grows by more than 0.1 m), symmetrically. With the forces off,
// the forecast is constant velocity again (the test can fail both ways).
TEST(SocialForcePredictor, HeadOnPairRepels) {
  SocialForceConfig c;
  c.ped_strength_mps2 = 2.0;
  const auto a = line(Vec2(-6.0, 0.05), Vec2(0.5, 0), 8);
  const auto b = line(Vec2(6.0, -0.05), Vec2(-0.5, 0), 8);
  SocialForcePredictor p(c);
  Forecast out(12, 16);
  ASSERT_TRUE(p(history_of({a, b}), out));
  double closest = 1e9;
  for (int tau = 1; tau <= 12; ++tau)
    closest = std::min(closest, (out.at(0, tau) - out.at(1, tau)).norm());
  EXPECT_GT(closest, 0.1 + 0.1);
  EXPECT_GT(out.at(0, 6).y(), 0.05);   // pushed towards +y (a is slightly above)
  EXPECT_LT(out.at(1, 6).y(), -0.05);  // and b towards -y
  EXPECT_NEAR(out.at(0, 6).y(), -out.at(1, 6).y(), 1e-9);

  c.ped_strength_mps2 = 0.0;
  SocialForcePredictor off(c);
  out.clear();
  ASSERT_TRUE(off(history_of({a, b}), out));
  EXPECT_LT((out.at(0, 6) - (a.back() + 6 * Vec2(0.5, 0))).norm(), 1e-9);
}

// The robot standing in a walker's path pushes the walker aside; robot-blind it walks through.
TEST(SocialForcePredictor, RobotStateAndRolloutRepel) {
  SocialForceConfig c;
  c.robot_strength_mps2 = 2.0;
  const auto a = line(Vec2(-3.5, 0.1), Vec2(0.5, 0), 8);  // at (0, 0.1) now, walking +x
  const TrackHistory h = history_of({a});
  SocialForcePredictor p(c);
  Forecast blind(12, 16), aware(12, 16), rolled(12, 16);
  ASSERT_TRUE(p(h, blind));
  EXPECT_NEAR(blind.at(0, 4).y(), 0.1, 1e-12);
  p.set_robot_state(Vec2(2.0, 0.0), Vec2::Zero());
  ASSERT_TRUE(p.has_robot());
  ASSERT_TRUE(p(h, aware));
  EXPECT_GT(aware.at(0, 4).y(), 0.1 + 0.03);
  // The same robot given as a (standing) roll-out planned one step ago.
  Rollout z;
  z.resize(12, 5, 2);
  for (auto& q : z.positions) q = Vec2(2.0, 0.0);
  p.set_robot_rollout(z, 1);
  ASSERT_TRUE(p(h, rolled));
  for (int tau = 1; tau <= 12; ++tau)
    EXPECT_LT((rolled.at(0, tau) - aware.at(0, tau)).norm(), 1e-12);
  p.clear_robot();
  Forecast again(12, 16);
  ASSERT_TRUE(p(h, again));
  EXPECT_EQ(again.at(0, 4), blind.at(0, 4));
}

TEST(SocialForcePredictor, WallRepels) {
  StaticObstacles walls;
  walls.segments.push_back(SegmentObstacle{Vec2(-10, 0.5), Vec2(10, 0.5)});
  const auto a = line(Vec2(-3.5, 0.0), Vec2(0.5, 0), 8);
  SocialForcePredictor p;
  p.set_obstacles(&walls);
  Forecast out(12, 16);
  ASSERT_TRUE(p(history_of({a}), out));
  EXPECT_LT(out.at(0, 12).y(), -0.01);  // pushed away from the wall at y = 0.5
}

TEST(SocialForcePredictor, ContractFailuresAndConfig) {
  SocialForcePredictor p;
  const TrackHistory h =
      history_of({line(Vec2(0, 0), Vec2(0.5, 0), 3), line(Vec2(0, 3), Vec2(0.5, 0), 3)});
  Forecast wrong(6, 16);
  EXPECT_FALSE(p(h, wrong));
  EXPECT_TRUE(wrong.empty());
  Forecast small(12, 1);
  EXPECT_FALSE(p(h, small));
  EXPECT_EQ(small.size(), 1);
  EXPECT_EQ(small.id(0), 1);
  SocialForceConfig bad;
  bad.dt_s = -1.0;
  try {
    SocialForcePredictor q(bad);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "SocialForceConfig::dt_s");
  }
  static_assert(is_predictor_v<SocialForcePredictor>);
}

// A planner at 0.2 s: two sub-steps are not needed (max_substep_s 0.2), the lone walker is
// still constant velocity at the planner's step.
TEST(SocialForcePredictor, OtherPlanningStep) {
  SocialForceConfig c;
  c.dt_s = 0.2;
  SocialForcePredictor p(c);
  Forecast out(12, 16);
  ASSERT_TRUE(p(history_of({line(Vec2(0, 0), Vec2(0.25, 0.1), 8)}), out));
  EXPECT_LT((out.at(0, 12) - Vec2(1.75 + 3.0, 0.7 + 1.2)).norm(), 1e-9);
}

}  // namespace
}  // namespace predict_social_force_test
}  // namespace coconav
