// SPDX-License-Identifier: MIT
// RouteGuidance: the grid route of the relaxed planner's reference around the crowd's forecast
// and the static obstacles, and its waypoint.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "coconav/guidance/route_guidance.hpp"

namespace coconav {
namespace guidance_route_test {
namespace {

// A forecast of standing pedestrians at `points` (every step at the same place).
Forecast standing(const std::vector<Vec2>& points, int horizon = 12) {
  Forecast f(horizon, 64);
  TrackId id = 1;
  for (const Vec2& p : points) {
    const int j = f.add(id++, 0.25);
    for (int tau = 1; tau <= horizon; ++tau) f.at(j, tau) = p;
  }
  return f;
}

std::string field_of(const RouteGuidanceConfig& c) {
  try {
    c.validate();
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "none";
}

TEST(RouteGuidance, FreeSpaceGivesAWaypointOnTheStraightLine) {
  RouteGuidance g;
  const Vec2 w = g.waypoint(Vec2(0.0, 0.0), Vec2(10.0, 0.0), standing({}), StaticObstacles{});
  EXPECT_TRUE(g.report().route_found);
  EXPECT_NEAR(w.y(), 0.0, 1e-9);
  // lookahead_m = 3 of path along 1 m cells: the first cell centre at or beyond 3 m.
  EXPECT_GE(w.x(), 3.0);
  EXPECT_LE(w.x(), 4.0);
  EXPECT_DOUBLE_EQ(g.report().waypoint.x(), w.x());
  EXPECT_NEAR(g.report().route_cost, 10.0, 1e-9);  // ten free cells to the goal
}

TEST(RouteGuidance, AGoalCloserThanTheLookaheadIsReturnedExactly) {
  RouteGuidance g;
  const Vec2 goal(1.7, -0.6);
  const Vec2 w = g.waypoint(Vec2(0.0, 0.0), goal, standing({}), StaticObstacles{});
  EXPECT_EQ(w, goal);
  EXPECT_TRUE(g.report().route_found);
}

TEST(RouteGuidance, ACrowdOnTheStraightLineMovesTheWaypointAside) {
  RouteGuidance g;
  const Forecast crowd =
      standing({{4.0, 0.0}, {4.0, 0.6}, {4.0, -0.6}, {5.0, 0.3}, {5.0, -0.3}, {6.0, 0.0}});
  const Vec2 w = g.waypoint(Vec2(0.0, 0.0), Vec2(12.0, 0.0), crowd, StaticObstacles{});
  EXPECT_TRUE(g.report().route_found);
  EXPECT_GT(std::abs(w.y()), 0.9) << w.transpose();
  // Without the crowd cost the same crowd does not move it.
  RouteGuidanceConfig c;
  c.crowd_weight = 0.0;
  RouteGuidance plain(c);
  EXPECT_NEAR(plain.waypoint(Vec2(0.0, 0.0), Vec2(12.0, 0.0), crowd, StaticObstacles{}).y(), 0.0,
              1e-9);
}

TEST(RouteGuidance, TheCrowdIsReadAtSteps1HalfAndH) {
  // A walker standing on the line at step 1 only (it leaves before H/2) prices less than one
  // that stays: the route around the stayer is dearer.
  Forecast leaving(12, 4);
  Forecast staying(12, 4);
  const int a = leaving.add(1, 0.25);
  const int b = staying.add(1, 0.25);
  for (int tau = 1; tau <= 12; ++tau) {
    leaving.at(a, tau) = tau == 1 ? Vec2(5.0, 0.0) : Vec2(5.0, 50.0);
    staying.at(b, tau) = Vec2(5.0, 0.0);
  }
  RouteGuidance g;
  g.waypoint(Vec2(0.0, 0.0), Vec2(10.0, 0.0), leaving, StaticObstacles{});
  const double cost_leaving = g.report().route_cost;
  g.waypoint(Vec2(0.0, 0.0), Vec2(10.0, 0.0), staying, StaticObstacles{});
  EXPECT_GT(g.report().route_cost, cost_leaving);
  EXPECT_GT(cost_leaving, 10.0);  // the step-1 position still costs
}

TEST(RouteGuidance, AWallWithAGapRoutesThroughTheGap) {
  // Wall y = 4 from x = -20 to x = 2; the gap is on the right.
  StaticObstacles walls;
  walls.segments.push_back({Vec2(-20.0, 4.0), Vec2(2.0, 4.0)});
  RouteGuidance g;
  const Vec2 w = g.waypoint(Vec2(0.0, 0.0), Vec2(0.0, 8.0), standing({}), walls);
  EXPECT_TRUE(g.report().route_found);
  EXPECT_GT(w.x(), 0.9) << w.transpose();
  EXPECT_GT(g.report().route_cost, 8.0 + 2.0);  // the detour is longer than the straight line
}

TEST(RouteGuidance, AGoalInsideAClosedBoxHasNoRouteAndIsReturned) {
  StaticObstacles box;
  box.segments.push_back({Vec2(4.0, -2.0), Vec2(8.0, -2.0)});
  box.segments.push_back({Vec2(8.0, -2.0), Vec2(8.0, 2.0)});
  box.segments.push_back({Vec2(8.0, 2.0), Vec2(4.0, 2.0)});
  box.segments.push_back({Vec2(4.0, 2.0), Vec2(4.0, -2.0)});
  RouteGuidance g;
  const Vec2 goal(6.0, 0.0);
  EXPECT_EQ(g.waypoint(Vec2(0.0, 0.0), goal, standing({}), box), goal);
  EXPECT_FALSE(g.report().route_found);
  EXPECT_TRUE(std::isinf(g.report().route_cost));
}

TEST(RouteGuidance, AGoalInsideAnObstacleMarginIsStillRoutedTo) {
  // A goal 0.3 m in front of a wall (a docking spot): its cell is within the 0.5 m clearance
  // and closed, yet the route ends there, so the waypoint still leads along the free line.
  StaticObstacles wall;
  wall.segments.push_back({Vec2(-5.0, 10.3), Vec2(5.0, 10.3)});
  RouteGuidance g;
  const Vec2 w = g.waypoint(Vec2(0.0, 0.0), Vec2(0.0, 10.0), standing({}), wall);
  EXPECT_TRUE(g.report().route_found);
  EXPECT_NEAR(w.x(), 0.0, 1e-9);
  EXPECT_GE(w.y(), 3.0);
  EXPECT_LE(w.y(), 4.0);
  EXPECT_NEAR(g.report().route_cost, 10.0, 1e-9);  // ten cells of free-space cost
}

TEST(RouteGuidance, ARobotInsideAnObstacleMarginStartsFromItsBestNeighbour) {
  StaticObstacles disc;
  disc.discs.push_back({Vec2(0.0, -0.6), 0.3});  // the robot's own cell is closed
  RouteGuidance g;
  const Vec2 w = g.waypoint(Vec2(0.0, 0.0), Vec2(0.0, 10.0), standing({}), disc);
  EXPECT_TRUE(g.report().route_found);
  EXPECT_GT(w.y(), 2.0);
}

TEST(RouteGuidance, NonFiniteInputsNeverLeaveTheGoal) {
  RouteGuidance g;
  const Vec2 goal(10.0, 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(g.waypoint(Vec2(nan, 0.0), goal, standing({}), StaticObstacles{}), goal);
  EXPECT_FALSE(g.report().route_found);
  const Vec2 inf_goal(std::numeric_limits<double>::infinity(), 0.0);
  EXPECT_EQ(g.waypoint(Vec2(0.0, 0.0), inf_goal, standing({}), StaticObstacles{}), inf_goal);
  // A non-finite forecast position is skipped; a NaN obstacle closes nothing.
  StaticObstacles bad;
  bad.discs.push_back({Vec2(nan, nan), 1.0});
  const Vec2 w = g.waypoint(Vec2(0.0, 0.0), goal, standing({{nan, 1.0}}), bad);
  EXPECT_TRUE(w.allFinite());
  EXPECT_NEAR(w.y(), 0.0, 1e-9);
}

TEST(RouteGuidance, ALongRouteIsCoarsenedToTheGridCapacity) {
  RouteGuidanceConfig c;
  c.max_cells = 400;
  RouteGuidance g(c);
  const Vec2 w = g.waypoint(Vec2(0.0, 0.0), Vec2(500.0, 30.0), standing({}), StaticObstacles{});
  EXPECT_TRUE(g.report().route_found);
  EXPECT_LE(g.report().cells, 400);
  EXPECT_GT(g.report().cell_m, 1.0);
  EXPECT_TRUE(w.allFinite());
  EXPECT_GT(w.x(), 0.0);
  EXPECT_LT((w - Vec2(0.0, 0.0)).norm(), 3.0 + 3.0 * g.report().cell_m);
}

TEST(RouteGuidance, InvalidConfigurationNamesTheField) {
  RouteGuidanceConfig c;
  EXPECT_EQ(field_of(c), "none");
  c.cell_m = 0.0;
  EXPECT_EQ(field_of(c), "RouteGuidanceConfig::cell_m");
  c = RouteGuidanceConfig{};
  c.padding_m = -1.0;
  EXPECT_EQ(field_of(c), "RouteGuidanceConfig::padding_m");
  c = RouteGuidanceConfig{};
  c.max_cells = 3;
  EXPECT_EQ(field_of(c), "RouteGuidanceConfig::max_cells");
  c = RouteGuidanceConfig{};
  c.crowd_weight = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(field_of(c), "RouteGuidanceConfig::crowd_weight");
  c = RouteGuidanceConfig{};
  c.crowd_sigma_m = 0.0;
  EXPECT_EQ(field_of(c), "RouteGuidanceConfig::crowd_sigma_m");
  c = RouteGuidanceConfig{};
  c.lookahead_m = 0.0;
  EXPECT_EQ(field_of(c), "RouteGuidanceConfig::lookahead_m");
  c = RouteGuidanceConfig{};
  c.obstacle_clearance_m = -0.1;
  EXPECT_EQ(field_of(c), "RouteGuidanceConfig::obstacle_clearance_m");
  c = RouteGuidanceConfig{};
  c.lookahead_m = -1.0;
  EXPECT_THROW(RouteGuidance{c}, ConfigError);
}

}  // namespace
}  // namespace guidance_route_test
}  // namespace coconav
