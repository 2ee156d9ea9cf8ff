// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "coconav/eval/mppi.hpp"

namespace coconav::eval {
namespace baselines_mppi_test {
namespace {

// Simulated robot: the planning step of the evaluation (0.2 s) with the default limits.
Unicycle sim_robot() {
  UnicycleConfig c;
  c.dt_s = 0.2;
  return Unicycle(c);
}

// A forecast of stationary pedestrians at `where` over horizon 12.
Forecast static_forecast(const std::vector<Vec2>& where) {
  Forecast f(12, 16);
  for (std::size_t i = 0; i < where.size(); ++i) {
    const int j = f.add(static_cast<TrackId>(i + 1), 0.25);
    for (int tau = 1; tau <= 12; ++tau) f.at(j, tau) = where[i];
  }
  return f;
}

struct DriveResult {
  bool reached = false;
  double min_centre_distance = std::numeric_limits<double>::infinity();
  double final_distance = 0.0;
};

// Closed loop: MPPI command held for one 0.2 s planning step, up to `cycles` steps.
DriveResult drive(MppiController& mppi, const Vec2& goal, const std::vector<Vec2>& peds,
                  int cycles) {
  const Unicycle robot = sim_robot();
  double x[5] = {0.0, 0.0, M_PI / 2.0, 0.0, 0.0};
  const Forecast f = static_forecast(peds);
  const StaticObstacles none;
  DriveResult run;
  for (int k = 0; k < cycles; ++k) {
    const MppiResult& r = mppi.compute(x, goal, f, none);
    EXPECT_EQ(r.status, MppiStatus::kOk);
    const double u[2] = {r.v_cmd, r.omega_cmd};
    double xn[5];
    robot.step(x, u, xn);
    std::copy(xn, xn + 5, x);
    const Vec2 p(x[0], x[1]);
    for (const Vec2& y : peds)
      run.min_centre_distance = std::min(run.min_centre_distance, (p - y).norm());
    run.final_distance = (p - goal).norm();
    if (run.final_distance < 0.3) {
      run.reached = true;
      break;
    }
  }
  return run;
}

TEST(BaselinesMppi, ReachesGoalInFreeSpace) {
  // 5 m at up to 1 m/s: about 5-8 s, i.e. 25-40 cycles; 75 cycles (15 s) leaves ample margin.
  MppiController mppi;
  const DriveResult run = drive(mppi, Vec2(0.0, 5.0), {}, 75);
  EXPECT_TRUE(run.reached) << "final distance " << run.final_distance;
}

TEST(BaselinesMppi, AvoidsStaticPedestrianOnTheLine) {
  // A pedestrian at (0, 2.5) blocks the straight line to (0, 5). Contact happens at a centre
  // distance of R_r + R_j = 0.35 + 0.25 = 0.6 m; MPPI must keep above it and still arrive.
  MppiController mppi;
  const DriveResult run = drive(mppi, Vec2(0.0, 5.0), {Vec2(0.0, 2.5)}, 100);
  EXPECT_TRUE(run.reached) << "final distance " << run.final_distance;
  EXPECT_GT(run.min_centre_distance, 0.6);
}

TEST(BaselinesMppi, DeterministicForFixedSeed) {
  MppiController a, b;
  MppiConfig other_seed;
  other_seed.seed = 7;
  MppiController c(other_seed);
  const double x[5] = {0.0, 0.0, M_PI / 2.0, 0.3, 0.0};
  const Forecast f = static_forecast({Vec2(0.3, 2.0)});
  const StaticObstacles none;
  bool differs = false;
  for (int k = 0; k < 5; ++k) {
    const MppiResult ra = a.compute(x, Vec2(0.0, 5.0), f, none);
    const MppiResult rb = b.compute(x, Vec2(0.0, 5.0), f, none);
    const MppiResult rc = c.compute(x, Vec2(0.0, 5.0), f, none);
    EXPECT_EQ(ra.v_cmd, rb.v_cmd);
    EXPECT_EQ(ra.omega_cmd, rb.omega_cmd);
    differs = differs || ra.omega_cmd != rc.omega_cmd;
  }
  EXPECT_TRUE(differs);
  // reset() restarts the noise stream and forgets the warm start: the first cycle repeats.
  MppiController d;
  const double first = d.compute(x, Vec2(0.0, 5.0), f, none).omega_cmd;
  d.compute(x, Vec2(0.0, 5.0), f, none);
  d.reset();
  EXPECT_EQ(d.compute(x, Vec2(0.0, 5.0), f, none).omega_cmd, first);
}

TEST(BaselinesMppi, NoiseIsStandardNormal) {
  // 200000 samples: the standard error of the mean is 1/sqrt(2e5) = 0.0022 and of the variance
  // sqrt(2/2e5) = 0.0032; tolerances of 5 standard errors.
  detail::Xoshiro256Plus rng(123);
  Eigen::ArrayXf out(200000), u1(100000), u2(100000);
  detail::fill_standard_normal(out, u1, u2, rng);
  const double mean = out.cast<double>().mean();
  const double var = (out.cast<double>() - mean).square().mean();
  EXPECT_NEAR(mean, 0.0, 0.011);
  EXPECT_NEAR(var, 1.0, 0.016);
  EXPECT_TRUE(out.allFinite());
}

TEST(BaselinesMppi, CommandRespectsLimits) {
  MppiController mppi;
  const double x[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
  const Forecast f = static_forecast({});
  const MppiResult& r = mppi.compute(x, Vec2(5.0, 0.0), f, StaticObstacles{});
  // The command is the sequence's velocity after one control period (shift_steps() = 4 model
  // steps of 0.05 s). From rest the limits allow at most 4 * a_max * 0.05 = 0.2 m/s and
  // 4 * alpha_max * 0.05 = 0.4 rad/s. With the goal straight ahead MPPI accelerates: the weighted
  // average of the sampled ramps is well above one step's worth (0.05 m/s).
  EXPECT_GT(r.v_cmd, 0.05);
  EXPECT_LE(r.v_cmd, 0.2 + 1e-12);
  EXPECT_LE(std::abs(r.omega_cmd), 0.4 + 1e-12);
  EXPECT_GE(r.effective_samples, 1.0);
  EXPECT_LE(r.effective_samples, 2000.0 + 1e-9);
  EXPECT_EQ(r.collision_free_samples, 2000);
  EXPECT_EQ(static_cast<int>(mppi.optimal_positions().size()), 57);
  // The optimal roll-out starts at x0 and moves forward (+x); after a single iteration from a
  // zero warm start it is still slow, so only the direction is checked.
  EXPECT_EQ(mppi.optimal_positions().front(), Vec2(0.0, 0.0));
  EXPECT_GT(mppi.optimal_positions().back().x(), 0.05);
  EXPECT_LT(std::abs(mppi.optimal_positions().back().y()), mppi.optimal_positions().back().x());
}

TEST(BaselinesMppi, NonFiniteStateStops) {
  MppiController mppi;
  const double x[5] = {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 0.0, 0.0};
  const MppiResult& r = mppi.compute(x, Vec2(0.0, 5.0), static_forecast({}), StaticObstacles{});
  EXPECT_EQ(r.status, MppiStatus::kNonFiniteInput);
  EXPECT_EQ(r.v_cmd, 0.0);
  EXPECT_EQ(r.omega_cmd, 0.0);
}

TEST(BaselinesMppi, RejectsNonFiniteForecastAndOverCapacity) {
  MppiConfig cfg;
  cfg.max_pedestrians = 1;
  MppiController mppi(cfg);
  Forecast f = static_forecast({Vec2(3.0, 3.0), Vec2(-3.0, 3.0), Vec2(0.0, 9.0)});
  f.at(0, 5) = Vec2(std::numeric_limits<double>::quiet_NaN(), 0.0);
  const double x[5] = {0.0, 0.0, M_PI / 2.0, 0.0, 0.0};
  const MppiResult& r = mppi.compute(x, Vec2(0.0, 5.0), f, StaticObstacles{});
  // Track 1 is non-finite, track 2 fills the capacity of 1, track 3 is over capacity.
  EXPECT_EQ(r.pedestrians_used, 1);
  EXPECT_EQ(r.pedestrians_rejected, 2);
}

TEST(BaselinesMppi, ConfigValidationNamesField) {
  MppiConfig cfg;
  cfg.temperature = 0.0;
  try {
    MppiController m(cfg);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "MppiConfig::temperature");
  }
  MppiConfig cfg2;
  cfg2.pedestrians.influence_m = -1.0;
  EXPECT_THROW(MppiController{cfg2}, ConfigError);
  // shift_steps = round(0.2 / 0.05) = 4.
  EXPECT_EQ(MppiConfig{}.shift_steps(), 4);
}

TEST(BaselinesMppi, PlannerAdapterRunsAnEpisode) {
  MppiPlanner planner;
  EXPECT_EQ(planner.name(), "mppi");
  EpisodeContext ctx;
  ctx.goal = Vec2(0.0, 4.0);
  ctx.start.theta = M_PI / 2.0;
  StaticObstacles obstacles;
  ctx.obstacles = &obstacles;
  planner.reset(ctx);
  const Unicycle robot = sim_robot();
  double x[5] = {0.0, 0.0, M_PI / 2.0, 0.0, 0.0};
  bool reached = false;
  for (int k = 0; k < 80 && !reached; ++k) {
    // One pedestrian walking across at 0.5 m/s, far ahead of the robot at first.
    std::vector<PedestrianObservation> peds(1);
    peds[0].id = 1;
    peds[0].position = Vec2(-3.0 + 0.1 * k, 6.0);
    PlanningInput in;
    in.step = k;
    in.robot = RobotState{x[0], x[1], x[2], x[3], x[4]};
    in.goal = ctx.goal;
    in.pedestrians = &peds;
    in.obstacles = &obstacles;
    const PlanningOutput out = planner.plan(in);
    EXPECT_EQ(out.mode, PlanMode::kNominal);
    EXPECT_FALSE(out.planned_path.empty());
    const double u[2] = {out.v_cmd, out.omega_cmd};
    double xn[5];
    robot.step(x, u, xn);
    std::copy(xn, xn + 5, x);
    reached = Vec2(x[0] - ctx.goal.x(), x[1] - ctx.goal.y()).norm() < 0.3;
  }
  EXPECT_TRUE(reached);
}

}  // namespace
}  // namespace baselines_mppi_test
}  // namespace coconav::eval
