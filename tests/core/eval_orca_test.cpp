// SPDX-License-Identifier: MIT
// The ORCA pedestrians of the evaluation (eval/orca.hpp, CrowdModel::kOrca): the half-plane of
// one pair, the linear program, and crowds that keep clear where social forces touch.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "coconav/eval/crowd_sim.hpp"
#include "coconav/eval/orca.hpp"
#include "coconav/eval/scenarios.hpp"

namespace coconav {
namespace eval {
namespace eval_orca_test {
namespace {

bool inside(const VelocityHalfPlane& h, const Vec2& v, double tol = 1e-9) {
  return h.normal.dot(v - h.point) >= -tol;
}

// Smallest centre distance of a and b over [0, horizon] when both keep their velocities.
double closest_approach(const Vec2& pa, const Vec2& va, const Vec2& pb, const Vec2& vb,
                        double horizon) {
  const Vec2 dp = pb - pa, dv = vb - va;
  const double vv = dv.squaredNorm();
  const double t = vv > 0.0 ? std::clamp(-dp.dot(dv) / vv, 0.0, horizon) : 0.0;
  return (dp + t * dv).norm();
}

TEST(OrcaHalfPlane, HeadOnPairSharesTheAvoidance) {
  // a at the origin walks +x at 1 m/s towards b 4 m ahead walking -x: a collision course.
  const Vec2 pa(0, 0), va(1, 0), pb(4, 0), vb(-1, 0);
  const double R = 0.6, tau = 5.0, dt = 0.05;
  const VelocityHalfPlane ha = orca_half_plane(pa, va, pb, vb, R, tau, dt, 0.5);
  const VelocityHalfPlane hb = orca_half_plane(pb, vb, pa, va, R, tau, dt, 0.5);
  EXPECT_NEAR(ha.normal.norm(), 1.0, 1e-12);
  EXPECT_FALSE(inside(ha, va));  // the current velocity is on a collision course
  EXPECT_FALSE(inside(hb, vb));
  // Velocities that each move to the boundary of its own half-plane are collision-free
  // within the horizon: each takes half the change.
  const auto project = [](const VelocityHalfPlane& h, const Vec2& v) {
    return Vec2(v - h.normal.dot(v - h.point) * h.normal);
  };
  const Vec2 va2 = project(ha, va), vb2 = project(hb, vb);
  EXPECT_GE(closest_approach(pa, va2, pb, vb2, tau), R - 1e-6);
  // A velocity away from b is always allowed.
  EXPECT_TRUE(inside(ha, Vec2(-1, 0)));
}

TEST(OrcaHalfPlane, DivergingPairIsUnconstrained) {
  const Vec2 pa(0, 0), va(-1, 0), pb(4, 0), vb(1, 0);
  const VelocityHalfPlane h = orca_half_plane(pa, va, pb, vb, 0.6, 5.0, 0.05, 0.5);
  EXPECT_TRUE(inside(h, va));
}

TEST(OrcaHalfPlane, OverlappingPairIsPushedApartWithinOneStep) {
  const Vec2 pa(0, 0), pb(0.3, 0);  // overlapping: radii sum 0.6
  const VelocityHalfPlane h =
      orca_half_plane(pa, Vec2::Zero(), pb, Vec2::Zero(), 0.6, 5.0, 0.05, 1.0);
  EXPECT_FALSE(inside(h, Vec2::Zero()));
  EXPECT_LT(h.normal.x(), 0.0);  // allowed velocities point away from b
}

TEST(OrcaSolver, PreferredVelocityWhenFeasible) {
  OrcaVelocitySolver solver;
  const std::vector<VelocityHalfPlane> none;
  const Vec2 v = solver.solve(none, Vec2(1.0, 0.5), 2.0);
  EXPECT_NEAR(v.x(), 1.0, 1e-12);
  EXPECT_NEAR(v.y(), 0.5, 1e-12);
  // The speed disc clips it.
  const Vec2 w = solver.solve(none, Vec2(3.0, 4.0), 1.0);
  EXPECT_NEAR(w.norm(), 1.0, 1e-12);
}

TEST(OrcaSolver, NearestPointOfTheFeasibleSet) {
  OrcaVelocitySolver solver;
  // x >= 0.5 and y >= 0.25, preferred (0, 0), disc of 2: the corner (0.5, 0.25).
  const std::vector<VelocityHalfPlane> planes = {{Vec2(0.5, 0.0), Vec2(1.0, 0.0)},
                                                 {Vec2(0.0, 0.25), Vec2(0.0, 1.0)}};
  const Vec2 v = solver.solve(planes, Vec2::Zero(), 2.0);
  EXPECT_NEAR(v.x(), 0.5, 1e-9);
  EXPECT_NEAR(v.y(), 0.25, 1e-9);
}

TEST(OrcaSolver, InfeasibleHalfPlanesGiveTheLeastViolatingVelocity) {
  OrcaVelocitySolver solver;
  // x >= 1 and x <= -1 cannot both hold: the least violation is 1 each, at x = 0.
  const std::vector<VelocityHalfPlane> planes = {{Vec2(1.0, 0.0), Vec2(1.0, 0.0)},
                                                 {Vec2(-1.0, 0.0), Vec2(-1.0, 0.0)}};
  const Vec2 v = solver.solve(planes, Vec2(0.0, 0.7), 2.0);
  EXPECT_NEAR(v.x(), 0.0, 1e-5);
  EXPECT_NEAR(v.y(), 0.7, 1e-5);
  EXPECT_TRUE(v.allFinite());
}

// Four walkers swapping places through one point never touch under ORCA (they may stall in
// the middle: the symmetric crossing is ORCA's known deadlock); two walking head-on pass.
TEST(OrcaCrowd, WalkersSwappingPlacesNeverTouch) {
  SocialForceCrowd crowd(SocialForceConfig{}, CrowdModel::kOrca, OrcaConfig{});
  const std::vector<Vec2> starts = {Vec2(0, 0), Vec2(8, 0.05), Vec2(4, -4), Vec2(4.05, 4)};
  const std::vector<Vec2> goals = {Vec2(8, 0), Vec2(0, 0), Vec2(4, 4), Vec2(4, -4)};
  for (std::size_t i = 0; i < starts.size(); ++i) {
    Pedestrian p;
    p.id = static_cast<TrackId>(i + 1);
    p.position = starts[i];
    p.goal = goals[i];
    p.preferred_speed_mps = 1.2;
    crowd.pedestrians().push_back(p);
  }
  const StaticObstacles none;
  double closest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 400; ++k) {
    crowd.step(0.05, none, std::nullopt);
    const auto& ps = crowd.pedestrians();
    for (std::size_t a = 0; a < ps.size(); ++a)
      for (std::size_t b = a + 1; b < ps.size(); ++b)
        closest = std::min(closest, (ps[a].position - ps[b].position).norm());
  }
  EXPECT_GE(closest, 0.5);  // bodies of 0.25 m never overlap

  SocialForceCrowd pair(SocialForceConfig{}, CrowdModel::kOrca, OrcaConfig{});
  for (std::size_t i = 0; i < 2; ++i) {
    Pedestrian p;
    p.id = static_cast<TrackId>(i + 1);
    p.position = starts[i];
    p.goal = goals[i];
    pair.pedestrians().push_back(p);
  }
  double pair_closest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 300; ++k) {
    pair.step(0.05, none, std::nullopt);
    pair_closest = std::min(
        pair_closest, (pair.pedestrians()[0].position - pair.pedestrians()[1].position).norm());
  }
  EXPECT_GE(pair_closest, 0.5);
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_LT((pair.pedestrians()[i].position - goals[i]).norm(), 0.5) << "walker " << i;
}

// A robot-aware ORCA walker steps aside for a robot standing in its way; a robot-blind one
// walks into it.
TEST(OrcaCrowd, RobotAwareWalkerAvoidsAStandingRobot) {
  for (const bool aware : {false, true}) {
    SocialForceCrowd crowd(SocialForceConfig{}, CrowdModel::kOrca, OrcaConfig{});
    Pedestrian p;
    p.id = 1;
    p.position = Vec2(0, 0);
    p.goal = Vec2(8, 0.02);
    p.preferred_speed_mps = 1.2;
    crowd.pedestrians().push_back(p);
    std::optional<ExternalAgent> robot;
    if (aware) robot = ExternalAgent{Vec2(4, 0), Vec2::Zero()};
    double closest = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 200; ++k) {
      crowd.step(0.05, StaticObstacles{}, robot);
      closest = std::min(closest, (crowd.pedestrians()[0].position - Vec2(4, 0)).norm());
    }
    if (aware) {
      EXPECT_GE(closest, 0.6);  // 0.35 m robot + 0.25 m body
    } else {
      EXPECT_LT(closest, 0.1);
    }
  }
}

TEST(OrcaCrowd, StaticDiscIsWalkedAround) {
  SocialForceCrowd crowd(SocialForceConfig{}, CrowdModel::kOrca, OrcaConfig{});
  Pedestrian p;
  p.position = Vec2(0, 0);
  p.goal = Vec2(8, 0.01);
  crowd.pedestrians().push_back(p);
  StaticObstacles obstacles;
  obstacles.discs.push_back({Vec2(4, 0), 0.5});
  double clearance = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 200; ++k) {
    crowd.step(0.05, obstacles, std::nullopt);
    clearance = std::min(clearance, (crowd.pedestrians()[0].position - Vec2(4, 0)).norm() - 0.5);
  }
  EXPECT_GE(clearance, 0.25 - 1e-6);
}

TEST(OrcaConfigTest, BadFieldsAreNamed) {
  OrcaConfig c;
  c.time_horizon_s = 0.0;
  try {
    c.validate();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("OrcaConfig::time_horizon_s"), std::string::npos);
  }
  OrcaConfig r;
  r.robot_responsibility = 1.5;
  EXPECT_THROW(r.validate(), ConfigError);
  ScenarioConfig s;
  s.orca.max_neighbors = -1;
  EXPECT_THROW(s.validate(), ConfigError);
}

// The same seed gives the same ORCA episode, and ORCA differs from social forces.
TEST(OrcaCrowd, ScenarioIsDeterministicAndDiffersFromSocialForce) {
  ScenarioConfig c;
  c.flow = FlowKind::kOpposing;
  c.num_pedestrians = 12;
  c.crowd_model = CrowdModel::kOrca;
  CrowdWorld a(c, 7), b(c, 7);
  ScenarioConfig sf = c;
  sf.crowd_model = CrowdModel::kSocialForce;
  CrowdWorld s(sf, 7);
  for (int k = 0; k < 100; ++k) {
    a.advance(0.05, ExternalAgent{});
    b.advance(0.05, ExternalAgent{});
    s.advance(0.05, ExternalAgent{});
  }
  std::vector<PedestrianObservation> pa, pb, ps;
  a.pedestrians(pa);
  b.pedestrians(pb);
  s.pedestrians(ps);
  ASSERT_EQ(pa.size(), pb.size());
  double diff = 0.0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i].position, pb[i].position);
    diff = std::max(diff, (pa[i].position - ps[i].position).norm());
  }
  EXPECT_GT(diff, 1e-3);
}

}  // namespace
}  // namespace eval_orca_test
}  // namespace eval
}  // namespace coconav
