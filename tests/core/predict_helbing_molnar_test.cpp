// SPDX-License-Identifier: MIT
#include "coconav/predict/helbing_molnar.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "coconav/eval/crowd_sim.hpp"
#include "core/track_paths.hpp"

namespace coconav {
namespace predict_helbing_molnar_test {
namespace {

using track_paths::history_of;
using track_paths::line;

// A lone walker at constant velocity: no force, observed acceleration 0, so w = v and the
// forecast is constant velocity.
TEST(HelbingMolnarPredictor, LoneWalkerIsConstantVelocity) {
  HelbingMolnarPredictor p;
  Forecast out(12, 16);
  ASSERT_TRUE(p(history_of({line(Vec2(0, 0), Vec2(0.5, 0), 8)}), out));
  for (int tau = 1; tau <= 12; ++tau)
    EXPECT_LT((out.at(0, tau) - Vec2(3.5 + 0.5 * tau, 0)).norm(), 1e-9) << tau;
  EXPECT_LT((p.desired_velocity(0) - Vec2(1.25, 0)).norm(), 1e-9);
}

// A lone walker relaxing from (0.3, 0) m/s towards w = (1.0, 0.4) m/s (relaxation time 2 s)
// with the model's own integrator (semi-implicit Euler at the planning step): the inversion
// recovers w exactly, and the forecast continues the same motion. Constant velocity misses the
// turn by more than 0.3 m at tau = 12.
TEST(HelbingMolnarPredictor, RecoversTheDesiredVelocityOfARelaxingWalker) {
  HelbingMolnarConfig c;
  c.dt_s = 0.2;
  c.max_substep_s = 0.2;
  c.relaxation_time_s = 2.0;
  const Vec2 w(1.0, 0.4);
  std::vector<Vec2> path;
  Vec2 p(0, 0), v(0.3, 0);
  for (int k = 0; k < 8 + 12; ++k) {
    path.push_back(p);
    v += c.dt_s * (w - v) / c.relaxation_time_s;
    p += c.dt_s * v;
  }
  const std::vector<Vec2> seen(path.begin(), path.begin() + 8);
  HelbingMolnarPredictor hm(c);
  Forecast out(12, 16);
  ASSERT_TRUE(hm(history_of({seen}), out));
  EXPECT_LT((hm.desired_velocity(0) - w).norm(), 1e-9);
  for (int tau = 1; tau <= 12; ++tau)
    EXPECT_LT((out.at(0, tau) - path[static_cast<std::size_t>(7 + tau)]).norm(), 1e-9) << tau;
  const Vec2 cv = seen[7] + 12.0 * (seen[7] - seen[6]);
  EXPECT_GT((cv - path[19]).norm(), 0.3);
}

// The crowd simulator's own force law (eval/crowd_sim.hpp, the same published parameters):
// three walkers, two of them head-on and one passing a disc, stepped by the simulator at the
// planning step. From 8 observed positions the predictor's 12-step forecast stays within
// 0.1 m of what the simulator does next, while constant velocity is off by more than 0.5 m.
TEST(HelbingMolnarPredictor, ForecastsTheCrowdSimulatorsWalkers) {
  const double dt = 0.2;
  eval::SocialForceCrowd crowd{eval::SocialForceConfig{}};
  StaticObstacles obstacles;
  obstacles.discs.push_back(DiscObstacle{Vec2(4.0, 3.3), 0.6});
  const auto walker = [](TrackId id, Vec2 p, Vec2 goal, double speed) {
    eval::Pedestrian w;
    w.id = id;
    w.position = p;
    w.goal = goal;
    w.preferred_speed_mps = speed;
    w.velocity = speed * (goal - p).normalized();
    return w;
  };
  crowd.pedestrians().push_back(walker(1, Vec2(0, 0.1), Vec2(200, 0.1), 1.2));
  crowd.pedestrians().push_back(walker(2, Vec2(9, -0.1), Vec2(-200, -0.1), 1.1));
  crowd.pedestrians().push_back(walker(3, Vec2(0, 3.0), Vec2(200, 3.0), 1.3));
  std::vector<std::vector<Vec2>> paths(3);
  for (int k = 0; k < 8 + 12; ++k) {
    for (std::size_t i = 0; i < 3; ++i) paths[i].push_back(crowd.pedestrians()[i].position);
    crowd.step(dt, obstacles, std::nullopt);
  }
  std::vector<std::vector<Vec2>> seen;
  for (const auto& path : paths) seen.emplace_back(path.begin(), path.begin() + 8);
  HelbingMolnarConfig c;
  c.dt_s = dt;
  HelbingMolnarPredictor hm(c);
  hm.set_obstacles(&obstacles);
  Forecast out(12, 16);
  ASSERT_TRUE(hm(history_of(seen), out));
  double worst = 0.0, worst_cv = 0.0;
  for (int i = 0; i < 3; ++i) {
    const auto& s = seen[static_cast<std::size_t>(i)];
    const Vec2 truth = paths[static_cast<std::size_t>(i)][19];
    worst = std::max(worst, (out.at(i, 12) - truth).norm());
    worst_cv = std::max(worst_cv, (s[7] + 12.0 * (s[7] - s[6]) - truth).norm());
  }
  EXPECT_LT(worst, 0.1);
  EXPECT_GT(worst_cv, 0.5);
}

// The robot repels only when configured: a walker heading at a standing robot goes straight
// with robot_v0_m2ps2 = 0 and is deflected with the pedestrians' V0.
TEST(HelbingMolnarPredictor, RobotRepelsOnlyWhenConfigured) {
  const auto path = line(Vec2(0, 0.1), Vec2(0.24, 0), 8);
  const auto forecast = [&](double robot_v0) {
    HelbingMolnarConfig c;
    c.dt_s = 0.2;
    c.robot_v0_m2ps2 = robot_v0;
    HelbingMolnarPredictor hm(c);
    for (int k = 0; k < 4; ++k) hm.set_robot_state(Vec2(3.5, 0), Vec2::Zero());
    Forecast out(12, 16);
    EXPECT_TRUE(hm(history_of({path}), out));
    return out.at(0, 12);
  };
  const Vec2 blind = forecast(0.0);
  EXPECT_NEAR(blind.y(), 0.1, 1e-9);
  const Vec2 aware = forecast(2.1);
  EXPECT_GT(aware.y(), 0.3);
}

// A track seen once stands; a track seen twice keeps its velocity; a wrong horizon leaves the
// forecast untouched; too many tracks: the first ones are forecast and the call returns false.
TEST(HelbingMolnarPredictor, ShortTracksHorizonAndCapacity) {
  HelbingMolnarConfig c;
  c.dt_s = 0.4;
  HelbingMolnarPredictor hm(c);
  Forecast out(12, 16);
  ASSERT_TRUE(hm(history_of({{Vec2(1, 2)}}), out));
  EXPECT_LT((out.at(0, 12) - Vec2(1, 2)).norm(), 1e-12);
  out.clear();
  ASSERT_TRUE(hm(history_of({{Vec2(1, 2), Vec2(1.4, 2)}}), out));
  EXPECT_LT((out.at(0, 12) - Vec2(1.4 + 12 * 0.4, 2)).norm(), 1e-9);

  Forecast wrong(6, 16);
  EXPECT_FALSE(hm(history_of({{Vec2(1, 2), Vec2(1.4, 2)}}), wrong));
  EXPECT_EQ(wrong.size(), 0);

  Forecast small(12, 1);
  EXPECT_FALSE(hm(
      history_of({line(Vec2(0, 0), Vec2(0.4, 0), 4), line(Vec2(0, 5), Vec2(0.4, 0), 4)}), small));
  EXPECT_EQ(small.size(), 1);
  EXPECT_TRUE(small.at(0, 12).allFinite());
}

// A non-finite robot state is ignored (no robot force), not propagated into the forecast.
TEST(HelbingMolnarPredictor, NonFiniteRobotIsIgnored) {
  HelbingMolnarConfig c;
  c.robot_v0_m2ps2 = 2.1;
  HelbingMolnarPredictor hm(c);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  hm.set_robot_state(Vec2(nan, 0), Vec2::Zero());
  Forecast out(12, 16);
  ASSERT_TRUE(hm(history_of({line(Vec2(0, 0), Vec2(0.5, 0), 8)}), out));
  for (int tau = 1; tau <= 12; ++tau) EXPECT_TRUE(out.at(0, tau).allFinite());
  EXPECT_LT((out.at(0, 12) - Vec2(3.5 + 6.0, 0)).norm(), 1e-9);
}

TEST(HelbingMolnarConfig, ValidateNamesTheField) {
  const auto field_of = [](HelbingMolnarConfig c) -> std::string {
    try {
      HelbingMolnarPredictor p(c);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return "";
  };
  HelbingMolnarConfig c;
  EXPECT_EQ(field_of(c), "");
  c = {};
  c.horizon = 0;
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::horizon");
  c = {};
  c.dt_s = 0.0;
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::dt_s");
  c = {};
  c.inversion_intervals = 0;
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::inversion_intervals");
  c = {};
  c.relaxation_time_s = -1.0;
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::relaxation_time_s");
  c = {};
  c.ped_sigma_m = 0.0;
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::ped_sigma_m");
  c = {};
  c.fov_deg = 400.0;
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::fov_deg");
  c = {};
  c.out_of_view_factor = 1.5;
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::out_of_view_factor");
  c = {};
  c.speed_cap_factor = 0.9;
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::speed_cap_factor");
  c = {};
  c.robot_v0_m2ps2 = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::robot_v0_m2ps2");
  c = {};
  c.max_pedestrians = 0;
  EXPECT_EQ(field_of(c), "HelbingMolnarConfig::max_pedestrians");
}

}  // namespace
}  // namespace predict_helbing_molnar_test
}  // namespace coconav
