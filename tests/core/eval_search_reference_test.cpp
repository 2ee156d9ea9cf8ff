// SPDX-License-Identifier: MIT
#include "coconav/eval/search_reference.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/eval/goal_seeking.hpp"

namespace coconav {
namespace eval_search_reference_test {
namespace {

using eval::EpisodeContext;
using eval::PlanningInput;
using eval::PlanningOutput;
using eval::PredictedTrack;
using eval::RobotState;

constexpr double kDt = 0.2;
constexpr int kH = 12;

/// A walker who does not see the robot, walking at constant velocity.
struct Walker {
  Vec2 start;
  Vec2 velocity;
  Vec2 at(double t) const { return start + t * velocity; }
};

/// The acceleration-limited unicycle of the simulator's limits (one planning step).
void step_robot(RobotState& s, double v_cmd, double w_cmd, const eval::RobotLimits& lim) {
  s.v += std::clamp(v_cmd - s.v, -lim.a_max_mps2 * kDt, lim.a_max_mps2 * kDt);
  s.omega += std::clamp(w_cmd - s.omega, -lim.alpha_max_radps2 * kDt, lim.alpha_max_radps2 * kDt);
  s.v = std::clamp(s.v, lim.v_min_mps, lim.v_max_mps);
  s.omega = std::clamp(s.omega, -lim.omega_max_radps, lim.omega_max_radps);
  s.theta += s.omega * kDt;
  s.x += s.v * std::cos(s.theta) * kDt;
  s.y += s.v * std::sin(s.theta) * kDt;
}

struct LoopResult {
  double min_pedestrian_clearance = std::numeric_limits<double>::infinity();  // surface, m
  double min_obstacle_clearance = std::numeric_limits<double>::infinity();    // surface, m
  double final_goal_distance = 0.0;
  int no_certified_steps = 0;
};

/// Runs `planner` for `steps` cycles against `walkers`, feeding it their true futures over kH
/// steps, and measures clearances (robot radius 0.35 m, pedestrian radius 0.25 m).
LoopResult run_loop(eval::Planner& planner, const std::vector<Walker>& walkers,
                    const StaticObstacles& obstacles, const Vec2& goal, int steps) {
  EpisodeContext ctx;
  ctx.goal = goal;
  ctx.start.theta = std::atan2(goal.y(), goal.x());
  ctx.obstacles = &obstacles;
  planner.reset(ctx);
  RobotState s = ctx.start;
  LoopResult r;
  std::vector<PedestrianObservation> peds;
  std::vector<PredictedTrack> future;
  for (int k = 0; k < steps; ++k) {
    const double t = k * kDt;
    peds.clear();
    future.clear();
    for (std::size_t j = 0; j < walkers.size(); ++j) {
      peds.push_back({static_cast<TrackId>(j + 1), walkers[j].at(t), 0.25});
      PredictedTrack f;
      f.id = static_cast<TrackId>(j + 1);
      for (int tau = 1; tau <= kH; ++tau) f.positions.push_back(walkers[j].at(t + tau * kDt));
      future.push_back(f);
    }
    PlanningInput in;
    in.step = k;
    in.time_s = t;
    in.robot = s;
    in.goal = goal;
    in.pedestrians = &peds;
    in.obstacles = &obstacles;
    in.future = &future;
    const PlanningOutput out = planner.plan(in);
    EXPECT_TRUE(std::isfinite(out.v_cmd) && std::isfinite(out.omega_cmd));
    r.no_certified_steps += out.no_certified_action ? 1 : 0;
    step_robot(s, out.v_cmd, out.omega_cmd, ctx.limits);
    const Vec2 p(s.x, s.y);
    for (const Walker& w : walkers)
      r.min_pedestrian_clearance =
          std::min(r.min_pedestrian_clearance, (p - w.at(t + kDt)).norm() - 0.6);
    for (const SegmentObstacle& seg : obstacles.segments)
      r.min_obstacle_clearance =
          std::min(r.min_obstacle_clearance, distance_to_segment(p, seg.a, seg.b) - 0.35);
  }
  r.final_goal_distance = (Vec2(s.x, s.y) - goal).norm();
  return r;
}

// A walker who does not see the robot comes head-on at 1.2 m/s along the robot's line, in a
// 3 m wide corridor: stopping is run into, so the search must step aside between the walls.
// The goal-seeker, which avoids nothing, is walked into in the same scene.
TEST(SearchReference, StepsAsideOfAHeadOnWalkerBetweenWalls) {
  const std::vector<Walker> walkers = {{Vec2(0.0, 7.0), Vec2(0.0, -1.2)}};
  StaticObstacles walls;
  walls.segments.push_back({Vec2(-1.5, -2.0), Vec2(-1.5, 12.0)});
  walls.segments.push_back({Vec2(1.5, -2.0), Vec2(1.5, 12.0)});
  const Vec2 goal(0.0, 10.0);

  eval::SearchReferencePlanner search;
  const LoopResult r = run_loop(search, walkers, walls, goal, 80);
  EXPECT_GT(r.min_pedestrian_clearance, 0.1);
  EXPECT_GT(r.min_obstacle_clearance, 0.0);
  EXPECT_LT(r.final_goal_distance, 0.5);
  EXPECT_EQ(r.no_certified_steps, 0);

  eval::GoalSeekingPlanner straight;
  const LoopResult s = run_loop(straight, walkers, walls, goal, 80);
  EXPECT_LT(s.min_pedestrian_clearance, 0.0);
}

// The tracked kinds read no future: they forecast from the observed tracks. A walker coming
// head-on at constant velocity is forecast exactly by the constant-velocity predictor, so the
// search steps aside of it as with the oracle, and asks for no future.
TEST(SearchReference, PlansOnThePredictorsForecastFromObservedTracks) {
  for (const eval::SearchForecast kind :
       {eval::SearchForecast::kConstantVelocityTracks, eval::SearchForecast::kSocialForceTracks,
        eval::SearchForecast::kHelbingMolnarTracks}) {
    SCOPED_TRACE(static_cast<int>(kind));
    eval::SearchReferenceConfig c;
    c.forecast = kind;
    eval::SearchReferencePlanner search(c, "tracked");
    EXPECT_FALSE(search.wants_future());
    const std::vector<Walker> walkers = {{Vec2(0.0, 7.0), Vec2(0.0, -1.2)}};
    StaticObstacles walls;
    walls.segments.push_back({Vec2(-1.5, -2.0), Vec2(-1.5, 12.0)});
    walls.segments.push_back({Vec2(1.5, -2.0), Vec2(1.5, 12.0)});
    const LoopResult r = run_loop(search, walkers, walls, Vec2(0.0, 10.0), 80);
    EXPECT_GT(r.min_pedestrian_clearance, 0.0);
    EXPECT_GT(r.min_obstacle_clearance, 0.0);
    EXPECT_LT(r.final_goal_distance, 0.5);
  }
  eval::SearchReferenceConfig oracle;
  EXPECT_TRUE(eval::SearchReferencePlanner(oracle).wants_future());
}

// Without pedestrians the search drives to the goal; without PlanningInput::future it plans as
// if nobody were there and never reports N_k.
TEST(SearchReference, DrivesToTheGoalWhenNobodyIsThere) {
  eval::SearchReferencePlanner search;
  const LoopResult r = run_loop(search, {}, StaticObstacles{}, Vec2(3.0, 4.0), 60);
  EXPECT_LT(r.final_goal_distance, 0.5);
  EXPECT_EQ(r.no_certified_steps, 0);

  EpisodeContext ctx;
  search.reset(ctx);
  PlanningInput in;
  in.goal = Vec2(5.0, 0.0);
  const std::vector<PedestrianObservation> peds = {{1, Vec2(1.0, 0.0), 0.25}};
  in.pedestrians = &peds;
  const PlanningOutput out = search.plan(in);
  EXPECT_GT(out.v_cmd, 0.0);
  EXPECT_FALSE(out.no_certified_action);
}

// Boxed in by walkers closing from every side, nothing is feasible: the step is reported as
// N_k = 1 and the command is still finite and inside the grid.
TEST(SearchReference, ReportsNoFeasibleSequenceWhenBoxedIn) {
  std::vector<Walker> walkers;
  for (int i = 0; i < 8; ++i) {
    const double a = i * 3.14159265358979323846 / 4.0;
    const Vec2 dir(std::cos(a), std::sin(a));
    walkers.push_back({0.9 * dir, -0.3 * dir});
  }
  eval::SearchReferencePlanner search;
  const LoopResult r = run_loop(search, walkers, StaticObstacles{}, Vec2(0.0, 5.0), 1);
  EXPECT_EQ(r.no_certified_steps, 1);
}

TEST(SearchReference, RejectsInvalidConfigurationNamingTheField) {
  const auto field_of = [](const eval::SearchReferenceConfig& c) -> std::string {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return "";
  };
  eval::SearchReferenceConfig c;
  EXPECT_EQ(field_of(c), "");
  c.horizon_steps = 2;
  EXPECT_EQ(field_of(c), "SearchReferenceConfig::horizon_steps");
  c = {};
  c.margin_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(field_of(c), "SearchReferenceConfig::margin_m");
  c = {};
  c.margin_rate_mps = -0.1;
  EXPECT_EQ(field_of(c), "SearchReferenceConfig::margin_rate_mps");
  c = {};
  c.time_weight_mps = -1.0;
  EXPECT_EQ(field_of(c), "SearchReferenceConfig::time_weight_mps");
  c = {};
  c.speeds_mps.clear();
  EXPECT_EQ(field_of(c), "SearchReferenceConfig::speeds_mps");
  c = {};
  c.yaw_rates_radps.assign(17, 0.0);
  EXPECT_EQ(field_of(c), "SearchReferenceConfig::yaw_rates_radps");
  c = {};
  c.forecast_horizon = 1;
  EXPECT_EQ(field_of(c), "SearchReferenceConfig::forecast_horizon");
  c = {};
  c.history_length = 1;
  EXPECT_EQ(field_of(c), "SearchReferenceConfig::history_length");
  c = {};
  c.dt_s = 0.0;
  EXPECT_EQ(field_of(c), "SearchReferenceConfig::dt_s");
  c = {};
  c.history_length = 1;  // the planner reports its own field, not the track history's
  try {
    eval::SearchReferencePlanner p{c};
    ADD_FAILURE() << "invalid configuration accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "SearchReferenceConfig::history_length");
  }
}

}  // namespace
}  // namespace eval_search_reference_test
}  // namespace coconav
