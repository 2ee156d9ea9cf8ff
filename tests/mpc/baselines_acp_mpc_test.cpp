// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include "coconav/eval/acp_mpc.hpp"

namespace coconav::eval {
namespace baselines_acp_mpc_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Forecast static_forecast(const std::vector<Vec2>& where, int horizon = 12) {
  Forecast f(horizon, 16);
  for (std::size_t i = 0; i < where.size(); ++i) {
    const int j = f.add(static_cast<TrackId>(i + 1), 0.25);
    for (int tau = 1; tau <= horizon; ++tau) f.at(j, tau) = where[i];
  }
  return f;
}

TEST(BaselinesAcpMpc, AciUpdateNumbers) {
  // alpha = 0.1, gamma = 0.05, tau = 2, dt = 0.2: physical bound 1.5 * 2 * 0.2 = 0.6 m.
  AcpAciConfig cfg;
  cfg.alpha = 0.1;
  cfg.learning_rate = 0.05;
  AcpHorizonAci aci(cfg, 1.5 * 2 * 0.2);
  // No score yet: the cap.
  EXPECT_DOUBLE_EQ(aci.radius(), 0.6);
  EXPECT_TRUE(aci.capped());
  // s = 0.3 vs issued 0.6: covered, alpha = 0.1 + 0.05 (0.1 - 0) = 0.105;
  // radius = quantile({0.3}, 0.895) = 0.3.
  EXPECT_FALSE(aci.update(0.3, 0.6));
  EXPECT_NEAR(aci.alpha_t(), 0.105, 1e-12);
  EXPECT_NEAR(aci.radius(), 0.3, 1e-12);
  // s = 0.5 vs 0.3: miss, alpha = 0.105 + 0.05 (0.1 - 1) = 0.06; linear quantile of {0.3, 0.5}
  // at 0.94: position 0.94 between 0.3 and 0.5 -> 0.5 - 0.2 * 0.06 = 0.488.
  EXPECT_TRUE(aci.update(0.5, 0.3));
  EXPECT_NEAR(aci.alpha_t(), 0.06, 1e-12);
  EXPECT_NEAR(aci.radius(), 0.488, 1e-12);
  // s = 0.9 vs 0.488: miss, alpha = 0.06 - 0.045 = 0.015; quantile of {0.3, 0.5, 0.9} at 0.985:
  // position 2 * 0.985 = 1.97 -> 0.9 - 0.4 * 0.03 = 0.888.
  EXPECT_TRUE(aci.update(0.9, 0.488));
  EXPECT_NEAR(aci.alpha_t(), 0.015, 1e-12);
  EXPECT_NEAR(aci.radius(), 0.888, 1e-12);
  EXPECT_FALSE(aci.capped());
  // s = 1.0 vs 0.888: miss, alpha = 0.015 - 0.045 = -0.03 <= 0: the radius is the cap 0.6 m
  // (below the empirical quantile: that is the ECP-MPC rule).
  EXPECT_TRUE(aci.update(1.0, 0.888));
  EXPECT_NEAR(aci.alpha_t(), -0.03, 1e-12);
  EXPECT_DOUBLE_EQ(aci.radius(), 0.6);
  EXPECT_TRUE(aci.capped());
  // s = 0.1 vs 0.6: covered, alpha = -0.03 + 0.005 = -0.025, still capped.
  EXPECT_FALSE(aci.update(0.1, 0.6));
  EXPECT_NEAR(aci.alpha_t(), -0.025, 1e-12);
  EXPECT_DOUBLE_EQ(aci.radius(), 0.6);
  // Non-finite scores are ignored.
  EXPECT_FALSE(aci.update(std::numeric_limits<double>::quiet_NaN(), 0.6));
  EXPECT_EQ(aci.steps(), 5);
  aci.reset();
  EXPECT_DOUBLE_EQ(aci.alpha_t(), 0.1);
  EXPECT_DOUBLE_EQ(aci.radius(), 0.6);
}

TEST(BaselinesAcpMpc, AciAlphaAboveOneGivesMinimumScore) {
  // gamma = 1, alpha = 0.5: a covered step adds 0.5 -> alpha_t = 1.0 >= 1: radius = min score.
  AcpAciConfig cfg;
  cfg.alpha = 0.5;
  cfg.learning_rate = 1.0;
  AcpHorizonAci aci(cfg, 0.3);
  aci.update(0.2, 0.3);
  EXPECT_NEAR(aci.alpha_t(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(aci.radius(), 0.2);
}

TEST(BaselinesAcpMpc, LatticeHas729DistinctPaths) {
  AcpMpc mpc;
  EXPECT_EQ(mpc.config().num_paths(), 729);  // (3 * 3)^(12 / 4)
  ASSERT_EQ(mpc.num_paths(), 729);
  std::set<std::vector<std::pair<double, double>>> sequences;
  for (int p = 0; p < mpc.num_paths(); ++p) {
    std::vector<std::pair<double, double>> seq;
    for (int tau = 0; tau < 12; ++tau) {
      const Vec2 u = mpc.control(p, tau);
      // Held for 4 steps: the control only changes at tau = 4 and 8.
      if (tau % 4 != 0) {
        EXPECT_EQ(u, mpc.control(p, tau - 1));
      }
      EXPECT_TRUE(u.x() == -0.8 || u.x() == 0.0 || u.x() == 0.8);
      EXPECT_TRUE(u.y() == -0.7 || u.y() == 0.0 || u.y() == 0.7);
      seq.emplace_back(u.x(), u.y());
    }
    sequences.insert(seq);
  }
  EXPECT_EQ(sequences.size(), 729u);
}

TEST(BaselinesAcpMpc, StopsWhenEveryPathIsInfeasible) {
  // Eight pedestrians on a ring of 0.8 m around the robot, radius r = 0.3 m: each constraint
  // needs 0.35 + 0.25 + 0.3 = 0.9 m. In one step the robot moves at most 0.8 * 0.2 = 0.16 m, and
  // every point within 0.16 m of the origin is closer than 0.9 m to some ring pedestrian: the
  // worst case, midway between two of them (22.5 deg) at 0.16 m, is
  // sqrt(0.8^2 + 0.16^2 - 2 0.8 0.16 cos 22.5 deg) = 0.655 m < 0.9 m. Every path fails at tau = 1.
  std::vector<Vec2> ring;
  for (int i = 0; i < 8; ++i) {
    const double a = i * M_PI / 4.0;
    ring.emplace_back(0.8 * std::cos(a), 0.8 * std::sin(a));
  }
  const Forecast f = static_forecast(ring);
  AcpMpc mpc;
  const std::vector<double> radii(12, 0.3);
  const double x0[5] = {0.0, 0.0, 0.3, 0.5, 0.1};
  const AcpMpcResult& r = mpc.solve(x0, Vec2(0.0, 5.0), f, radii.data(), StaticObstacles{});
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.feasible_paths, 0);
  EXPECT_EQ(r.path, -1);
  EXPECT_EQ(r.v_cmd, 0.0);
  EXPECT_EQ(r.omega_cmd, 0.0);
  EXPECT_EQ(r.pedestrians_used, 8);
}

TEST(BaselinesAcpMpc, InfiniteRadiusWithAnyPedestrianIsInfeasible) {
  const Forecast f = static_forecast({Vec2(50.0, 50.0)});
  AcpMpc mpc;
  const std::vector<double> radii(12, kInf);
  const double x0[5] = {0.0, 0.0, M_PI / 2, 0.0, 0.0};
  EXPECT_FALSE(mpc.solve(x0, Vec2(0.0, 5.0), f, radii.data(), StaticObstacles{}).feasible);
  // Without pedestrians the same radii constrain nothing.
  EXPECT_TRUE(
      mpc.solve(x0, Vec2(0.0, 5.0), static_forecast({}), radii.data(), StaticObstacles{}).feasible);
}

TEST(BaselinesAcpMpc, FreeSpaceDrivesTowardsTheGoal) {
  // Facing the goal 5 m ahead: the cheapest path is full speed straight, (0.8, 0) held 12 steps,
  // ending 0.8 * 2.4 = 1.92 m ahead. Its cost: sum_{tau=1..12} (5 - 0.16 tau)^2
  // + 0.001 * 12 * 0.64 + 10 (5 - 1.92)^2.
  AcpMpc mpc;
  const std::vector<double> radii(12, 0.2);
  const double x0[5] = {0.0, 0.0, M_PI / 2, 0.8, 0.0};
  const AcpMpcResult& r =
      mpc.solve(x0, Vec2(0.0, 5.0), static_forecast({}), radii.data(), StaticObstacles{});
  ASSERT_TRUE(r.feasible);
  EXPECT_EQ(r.feasible_paths, 729);
  EXPECT_DOUBLE_EQ(r.v_cmd, 0.8);
  EXPECT_DOUBLE_EQ(r.omega_cmd, 0.0);
  double expected = 0.0;
  for (int tau = 1; tau <= 12; ++tau) expected += std::pow(5.0 - 0.16 * tau, 2);
  expected += 0.001 * 12 * 0.64 + 10.0 * std::pow(5.0 - 1.92, 2);
  EXPECT_NEAR(r.cost, expected, 1e-9);
  EXPECT_NEAR(mpc.position(r.path, 12).y(), 1.92, 1e-9);
}

TEST(BaselinesAcpMpc, AvoidsPedestrianAndObstacles) {
  // A pedestrian 1.2 m straight ahead, radius 0.3: the straight path would pass through it, so
  // the chosen path must keep >= 0.9 m from (0, 1.2) at every step.
  AcpMpc mpc;
  const std::vector<double> radii(12, 0.3);
  const Forecast f = static_forecast({Vec2(0.0, 1.2)});
  StaticObstacles obstacles;
  obstacles.discs.push_back(DiscObstacle{Vec2(0.8, 1.0), 0.2});
  const double x0[5] = {0.0, 0.0, M_PI / 2, 0.8, 0.0};
  const AcpMpcResult& r = mpc.solve(x0, Vec2(0.0, 5.0), f, radii.data(), obstacles);
  ASSERT_TRUE(r.feasible);
  EXPECT_LT(r.feasible_paths, 729);
  for (int tau = 1; tau <= 12; ++tau) {
    EXPECT_GE((mpc.position(r.path, tau) - Vec2(0.0, 1.2)).norm(), 0.9 - 1e-12);
    EXPECT_GE((mpc.position(r.path, tau) - Vec2(0.8, 1.0)).norm(), 0.55 - 1e-12);
  }
}

TEST(BaselinesAcpMpc, NonFiniteInputStops) {
  AcpMpc mpc;
  std::vector<double> radii(12, 0.2);
  const double bad[5] = {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 0.0, 0.0};
  EXPECT_TRUE(mpc.solve(bad, Vec2(0.0, 5.0), static_forecast({}), radii.data(), StaticObstacles{})
                  .non_finite_input);
  const double x0[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
  radii[3] = std::numeric_limits<double>::quiet_NaN();
  const AcpMpcResult& r =
      mpc.solve(x0, Vec2(0.0, 5.0), static_forecast({}), radii.data(), StaticObstacles{});
  EXPECT_TRUE(r.non_finite_input);
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.v_cmd, 0.0);
}

TEST(BaselinesAcpMpc, ConfigValidationNamesField) {
  AcpMpcConfig cfg;
  cfg.hold_steps = 5;  // does not divide 12
  try {
    AcpMpc m(cfg);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "AcpMpcConfig::hold_steps");
  }
  AcpAciConfig aci;
  aci.alpha = 1.0;
  EXPECT_THROW(AcpHorizonAci(aci, 0.3), ConfigError);
  EXPECT_THROW(AcpHorizonAci(AcpAciConfig{}, -1.0), ConfigError);
}

TEST(BaselinesAcpMpc, PlannerCalibratesOnLaggedScores) {
  // A pedestrian walking at a constant 0.1 m per step far from the robot. The constant-velocity
  // forecast issued at step k is exact once the track has 2 points (k >= 1); the one issued at
  // k = 0 (a single point, zero velocity) misses by 0.1 tau. After 30 steps every horizon has
  // consumed scores; the horizon-1 scores are {0.1, 0, 0, ...} and its radius is a high quantile
  // of them, i.e. small (<= 0.1).
  AcpMpcPlanner planner;
  EXPECT_EQ(planner.name(), "acp-mpc");
  EpisodeContext ctx;
  ctx.goal = Vec2(0.0, 5.0);
  StaticObstacles obstacles;
  ctx.obstacles = &obstacles;
  ctx.limits.v_min_mps = -0.8;
  ctx.limits.v_max_mps = 0.8;
  ctx.limits.omega_max_radps = 0.7;
  ctx.limits.a_max_mps2 = 10.0;
  ctx.limits.alpha_max_radps2 = 10.0;
  planner.reset(ctx);
  EXPECT_EQ(planner.mpc().num_paths(), 729);
  PlanningOutput out;
  for (int k = 0; k < 30; ++k) {
    std::vector<PedestrianObservation> peds(1);
    peds[0].id = 3;
    peds[0].position = Vec2(-8.0 + 0.1 * k, 8.0);
    PlanningInput in;
    in.step = k;
    in.robot.theta = M_PI / 2;
    in.goal = ctx.goal;
    in.pedestrians = &peds;
    in.obstacles = &obstacles;
    out = planner.plan(in);
  }
  EXPECT_EQ(out.mode, PlanMode::kNominal);
  EXPECT_FALSE(out.no_certified_action);
  EXPECT_DOUBLE_EQ(out.v_cmd, 0.8);
  ASSERT_EQ(out.q_eff.size(), 12u);
  EXPECT_EQ(planner.aci(1).steps(), 29);   // scores at k = 1..29
  EXPECT_EQ(planner.aci(12).steps(), 18);  // scores at k = 12..29
  EXPECT_LE(out.q_eff[0], 0.1 + 1e-9);
  EXPECT_FALSE(planner.aci(1).capped());
  EXPECT_NEAR(out.calibration.score[0], 0.0, 1e-9);
}

TEST(BaselinesAcpMpc, PlannerStopsWhenSurrounded) {
  AcpMpcPlanner planner;
  EpisodeContext ctx;
  ctx.goal = Vec2(0.0, 5.0);
  StaticObstacles obstacles;
  ctx.obstacles = &obstacles;
  planner.reset(ctx);
  std::vector<PedestrianObservation> peds;
  for (int i = 0; i < 8; ++i) {
    PedestrianObservation o;
    o.id = i;
    o.position = Vec2(0.8 * std::cos(i * M_PI / 4.0), 0.8 * std::sin(i * M_PI / 4.0));
    peds.push_back(o);
  }
  PlanningInput in;
  in.goal = ctx.goal;
  in.pedestrians = &peds;
  in.obstacles = &obstacles;
  // First step: no scores yet, every radius is the physical cap 1.5 tau dt >= 0.3 m.
  const PlanningOutput out = planner.plan(in);
  EXPECT_EQ(out.mode, PlanMode::kBraking);
  EXPECT_TRUE(out.no_certified_action);
  EXPECT_EQ(out.v_cmd, 0.0);
  EXPECT_EQ(out.omega_cmd, 0.0);
  EXPECT_NEAR(out.q_eff[0], 0.3, 1e-12);
  EXPECT_NEAR(out.q_eff[11], 3.6, 1e-12);
}

}  // namespace
}  // namespace baselines_acp_mpc_test
}  // namespace coconav::eval
