// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "coconav/eval/st_planner.hpp"
#include "coconav/models/unicycle.hpp"

namespace coconav::eval {
namespace baselines_st_planner_test {
namespace {

Unicycle st_sim_robot() {
  UnicycleConfig c;
  c.dt_s = 0.2;
  return Unicycle(c);
}

void advance(const Unicycle& robot, double* x, double v, double w) {
  const double u[2] = {v, w};
  double xn[5];
  robot.step(x, u, xn);
  std::copy(xn, xn + 5, x);
}

// Stationary or constant-velocity pedestrians as a horizon-12 forecast at 0.2 s per step.
Forecast forecast_of(const std::vector<Vec2>& at, const std::vector<Vec2>& vel_mps) {
  Forecast f(12, 16);
  for (std::size_t i = 0; i < at.size(); ++i) {
    const int j = f.add(static_cast<TrackId>(i + 1), 0.25);
    for (int tau = 1; tau <= 12; ++tau) f.at(j, tau) = at[i] + 0.2 * tau * vel_mps[i];
  }
  return f;
}

TEST(BaselinesStPlanner, PurePursuitConvergesOnStraightPath) {
  // Path along the x axis; the robot starts 0.5 m to the side, heading along the path. For small
  // errors pure pursuit steers the lateral error e like e'' = -(2 v^2 / L^2) e - (2 v / L) e'
  // (linearised, omega = 2 v y_local / L^2): critically damped-like with a time constant of
  // L / v = 1 s at L = 0.6 m, v = 0.6 m/s. After 16 s (80 steps) the error must be below 2 cm.
  std::vector<Vec2> path;
  for (int i = 0; i <= 400; ++i) path.emplace_back(0.1 * i, 0.0);
  const PurePursuit pp;
  const Unicycle robot = st_sim_robot();
  double x[5] = {0.0, 0.5, 0.0, 0.0, 0.0};
  double max_abs_y_late = 0.0;
  for (int k = 0; k < 100; ++k) {
    const PurePursuitCommand c =
        pp.track(x[0], x[1], x[2], path.data(), static_cast<int>(path.size()), 0.6);
    advance(robot, x, c.v_cmd, c.omega_cmd);
    if (k >= 80) max_abs_y_late = std::max(max_abs_y_late, std::abs(x[1]));
  }
  EXPECT_LT(max_abs_y_late, 0.02);
  EXPECT_LT(std::abs(x[2]), 0.05);
  EXPECT_GT(x[0], 8.0);  // 20 s at up to 0.6 m/s, most of it at speed
}

TEST(BaselinesStPlanner, PurePursuitLimitsAndTurnInPlace) {
  PurePursuitConfig cfg;
  cfg.lookahead_m = 1.0;
  cfg.omega_max_radps = 0.5;
  const PurePursuit pp(cfg);
  // Target 1 m to the left at 45 deg: local (0.707, 0.707), d = 1, kappa = 2 * 0.707 = 1.414;
  // at v = 1 omega would be 1.414 > 0.5: clamp omega = 0.5 and v = 0.5 / 1.414 = 0.354.
  const std::vector<Vec2> path{Vec2(0.0, 0.0), Vec2(std::sqrt(0.5), std::sqrt(0.5)),
                               Vec2(2.0, 2.0)};
  const PurePursuitCommand c = pp.track(0.0, 0.0, 0.0, path.data(), 3, 1.0);
  EXPECT_EQ(c.target, 1);
  EXPECT_NEAR(c.omega_cmd, 0.5, 1e-12);
  EXPECT_NEAR(c.v_cmd, 0.5 / std::sqrt(2.0), 1e-9);
  // Target behind (bearing pi > 1.2 rad): turn in place.
  const std::vector<Vec2> back{Vec2(0.0, 0.0), Vec2(-2.0, 0.1)};
  const PurePursuitCommand b = pp.track(0.0, 0.0, 0.0, back.data(), 2, 1.0);
  EXPECT_EQ(b.v_cmd, 0.0);
  EXPECT_EQ(b.omega_cmd, 0.5);
  // Empty path: stop.
  const PurePursuitCommand e = pp.track(0.0, 0.0, 0.0, nullptr, 0, 1.0);
  EXPECT_EQ(e.v_cmd, 0.0);
  EXPECT_EQ(e.target, -1);
}

struct StDriveResult {
  bool reached = false;
  double min_centre_distance = std::numeric_limits<double>::infinity();
};

StDriveResult drive(SpatiotemporalPlanner& st, const Vec2& goal, const std::vector<Vec2>& start,
                    const std::vector<Vec2>& vel, int cycles) {
  const Unicycle robot = st_sim_robot();
  double x[5] = {0.0, 0.0, M_PI / 2.0, 0.0, 0.0};
  StDriveResult r;
  for (int k = 0; k < cycles; ++k) {
    std::vector<Vec2> now;
    for (std::size_t i = 0; i < start.size(); ++i) now.push_back(start[i] + 0.2 * k * vel[i]);
    const Forecast f = forecast_of(now, vel);
    const StPlanResult& res = st.plan(x, goal, f, StaticObstacles{});
    EXPECT_FALSE(res.non_finite_input);
    advance(robot, x, res.v_cmd, res.omega_cmd);
    for (std::size_t i = 0; i < start.size(); ++i)
      r.min_centre_distance =
          std::min(r.min_centre_distance, (Vec2(x[0], x[1]) - (now[i] + 0.2 * vel[i])).norm());
    if ((Vec2(x[0], x[1]) - goal).norm() < 0.3) {
      r.reached = true;
      break;
    }
  }
  return r;
}

TEST(BaselinesStPlanner, ReachesGoalInFreeSpace) {
  // 6 m at the grid speed of 0.625 m/s: about 10 s = 50 cycles; allow 100.
  SpatiotemporalPlanner st;
  const StDriveResult r = drive(st, Vec2(0.0, 6.0), {}, {}, 100);
  EXPECT_TRUE(r.reached);
  EXPECT_TRUE(st.result().reached_target);
}

TEST(BaselinesStPlanner, AvoidsStaticPedestrianOnTheLine) {
  // Contact at a centre distance of 0.35 + 0.25 = 0.6 m; the planner inflates by 0.1 m more.
  SpatiotemporalPlanner st;
  const StDriveResult r = drive(st, Vec2(0.0, 6.0), {Vec2(0.0, 3.0)}, {Vec2::Zero()}, 150);
  EXPECT_TRUE(r.reached);
  EXPECT_GT(r.min_centre_distance, 0.6);
}

TEST(BaselinesStPlanner, AvoidsCrossingPedestrian) {
  // A pedestrian crossing the line at 0.6 m/s, timed to meet the robot near (0, 3).
  SpatiotemporalPlanner st;
  const StDriveResult r = drive(st, Vec2(0.0, 6.0), {Vec2(-3.0, 3.0)}, {Vec2(0.6, 0.0)}, 150);
  EXPECT_TRUE(r.reached);
  EXPECT_GT(r.min_centre_distance, 0.6);
}

TEST(BaselinesStPlanner, EnclosedGoalGivesPartialPath) {
  // A closed square of walls around the goal: A* cannot reach it; it returns the partial path to
  // the expanded cell closest to the goal, and the path starts at the robot.
  StaticObstacles walls;
  const Vec2 g(0.0, 4.0);
  walls.segments.push_back(SegmentObstacle{g + Vec2(-1, -1), g + Vec2(1, -1)});
  walls.segments.push_back(SegmentObstacle{g + Vec2(1, -1), g + Vec2(1, 1)});
  walls.segments.push_back(SegmentObstacle{g + Vec2(1, 1), g + Vec2(-1, 1)});
  walls.segments.push_back(SegmentObstacle{g + Vec2(-1, 1), g + Vec2(-1, -1)});
  StPlannerConfig cfg;
  cfg.max_expansions = 5000;
  SpatiotemporalPlanner st(cfg);
  const double x[5] = {0.0, 0.0, M_PI / 2.0, 0.0, 0.0};
  const StPlanResult& r = st.plan(x, g, forecast_of({}, {}), walls);
  EXPECT_FALSE(r.reached_target);
  EXPECT_LE(r.expansions, 5000);
  ASSERT_GE(st.path().size(), 2u);
  EXPECT_EQ(st.path().front(), Vec2(0.0, 0.0));
  // The partial path ends just outside the lower wall (y = 3): within 0.35 + 0.1 m + a cell.
  EXPECT_LT(st.path().back().y(), 3.0);
  EXPECT_GT(st.path().back().y(), 3.0 - 0.45 - 0.25 - 1e-9);
}

TEST(BaselinesStPlanner, NonFiniteInputAndConfig) {
  SpatiotemporalPlanner st;
  const double bad[5] = {0.0, std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 0.0};
  const StPlanResult& r = st.plan(bad, Vec2(0.0, 4.0), forecast_of({}, {}), StaticObstacles{});
  EXPECT_TRUE(r.non_finite_input);
  EXPECT_EQ(r.v_cmd, 0.0);
  StPlannerConfig cfg;
  cfg.layer_dt_s = 0.0;
  try {
    SpatiotemporalPlanner s(cfg);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "StPlannerConfig::layer_dt_s");
  }
  PurePursuitConfig pp;
  pp.lookahead_m = -1.0;
  EXPECT_THROW(PurePursuit{pp}, ConfigError);
}

TEST(BaselinesStPlanner, AdapterRunsAnEpisode) {
  StPlanner planner;
  EXPECT_EQ(planner.name(), "st-planner");
  EpisodeContext ctx;
  ctx.goal = Vec2(0.0, 5.0);
  StaticObstacles obstacles;
  ctx.obstacles = &obstacles;
  planner.reset(ctx);
  const Unicycle robot = st_sim_robot();
  double x[5] = {0.0, 0.0, M_PI / 2.0, 0.0, 0.0};
  bool reached = false;
  for (int k = 0; k < 100 && !reached; ++k) {
    std::vector<PedestrianObservation> peds(1);
    peds[0].id = 1;
    peds[0].position = Vec2(3.0 - 0.1 * k, 2.5);  // crossing right to left at 0.5 m/s
    PlanningInput in;
    in.step = k;
    in.robot = RobotState{x[0], x[1], x[2], x[3], x[4]};
    in.goal = ctx.goal;
    in.pedestrians = &peds;
    in.obstacles = &obstacles;
    const PlanningOutput out = planner.plan(in);
    EXPECT_EQ(out.mode, PlanMode::kNominal);
    EXPECT_FALSE(out.planned_path.empty());
    advance(robot, x, out.v_cmd, out.omega_cmd);
    reached = (Vec2(x[0], x[1]) - ctx.goal).norm() < 0.3;
  }
  EXPECT_TRUE(reached);
}

}  // namespace
}  // namespace baselines_st_planner_test
}  // namespace coconav::eval
