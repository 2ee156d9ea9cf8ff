// SPDX-License-Identifier: MIT
// Closed-loop evaluation: crowd model, scenarios, runner determinism, metrics, shard merge,
// recorded-crowd replay.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "coconav/eval/batch.hpp"
#include "coconav/eval/crowd_sim.hpp"
#include "coconav/eval/goal_seeking.hpp"
#include "coconav/eval/methods.hpp"
#include "coconav/eval/metrics.hpp"
#include "coconav/eval/replay.hpp"
#include "coconav/eval/results_io.hpp"
#include "coconav/eval/runner.hpp"
#include "coconav/eval/scenarios.hpp"
#include "test_skip.hpp"

namespace ev = coconav::eval;
using coconav::PedestrianObservation;
using coconav::StaticObstacles;
using coconav::Vec2;

namespace eval_sim_test {
namespace {

ev::Pedestrian make_ped(coconav::TrackId id, Vec2 p, Vec2 goal, double speed) {
  ev::Pedestrian a;
  a.id = id;
  a.position = p;
  a.goal = goal;
  a.preferred_speed_mps = speed;
  a.velocity = speed * (goal - p).normalized();
  return a;
}

bool same_metrics(const ev::EpisodeResult& a, const ev::EpisodeResult& b) {
  return a.success == b.success && a.collision == b.collision && a.time_s == b.time_s &&
         a.path_length_m == b.path_length_m && a.min_clearance_m == b.min_clearance_m &&
         a.steps == b.steps && a.substeps == b.substeps && a.start == b.start && a.goal == b.goal &&
         a.contact_substeps == b.contact_substeps;
}

}  // namespace
}  // namespace eval_sim_test
using eval_sim_test::make_ped;
using eval_sim_test::same_metrics;

TEST(SocialForce, ConfigValidation) {
  ev::SocialForceConfig c;
  EXPECT_NO_THROW(c.validate());
  c.ped_sigma_m = 0.0;
  try {
    c.validate();
    FAIL() << "expected ConfigError";
  } catch (const coconav::ConfigError& e) {
    EXPECT_EQ(e.field(), "SocialForceConfig::ped_sigma_m");
  }
}

TEST(SocialForce, PairForceMatchesPotentialGradient) {
  // f = -grad_r V0 exp(-b(r)/sigma): compare with central differences of the potential.
  ev::SocialForceCrowd crowd{ev::SocialForceConfig{}};
  const Vec2 rb(0.3, -0.2), vb(0.8, 0.5), ra(1.1, 0.4);
  auto potential = [&](const Vec2& r) {
    const Vec2 s = vb * 0.4;
    const double b = 0.5 * std::sqrt(std::pow(r.norm() + (r - s).norm(), 2) - s.squaredNorm());
    return 2.1 * std::exp(-b / 0.3);
  };
  const double h = 1e-6;
  const Vec2 r = ra - rb;
  const Vec2 numeric(-(potential(r + Vec2(h, 0)) - potential(r - Vec2(h, 0))) / (2 * h),
                     -(potential(r + Vec2(0, h)) - potential(r - Vec2(0, h))) / (2 * h));
  const Vec2 f = crowd.pair_force(ra, rb, vb);
  EXPECT_NEAR(f.x(), numeric.x(), 1e-6);
  EXPECT_NEAR(f.y(), numeric.y(), 1e-6);
  // Static neighbour: b = |r|, |f| = (V0 / sigma) exp(-|r| / sigma) = 7 exp(-1) at |r| = 0.3.
  const Vec2 f0 = crowd.pair_force(Vec2(0.3, 0.0), Vec2::Zero(), Vec2::Zero());
  EXPECT_NEAR(f0.x(), 7.0 * std::exp(-1.0), 1e-12);
  EXPECT_NEAR(f0.y(), 0.0, 1e-12);
}

TEST(SocialForce, FieldOfViewWeight) {
  ev::SocialForceCrowd crowd{ev::SocialForceConfig{}};
  const Vec2 e(1.0, 0.0);
  // Source ahead: force points back (-x), -f points at the source (+x): in view.
  EXPECT_EQ(crowd.view_weight(e, Vec2(-1.0, 0.0)), 1.0);
  // Source straight behind (180 deg > 100 deg half-angle): out of view.
  EXPECT_EQ(crowd.view_weight(e, Vec2(1.0, 0.0)), 0.5);
  // Source at 95 deg (inside the 100 deg half-angle): in view.
  const double a = 95.0 * M_PI / 180.0;
  EXPECT_EQ(crowd.view_weight(e, -Vec2(std::cos(a), std::sin(a))), 1.0);
}

TEST(SocialForce, HeadOnPedestriansDeflectWithoutDeepOverlap) {
  ev::SocialForceCrowd crowd{ev::SocialForceConfig{}};
  // Slightly offset (0.1 m) head-on encounter at 1.2 m/s each.
  crowd.pedestrians().push_back(make_ped(1, Vec2(0.0, 0.05), Vec2(10.0, 0.05), 1.2));
  crowd.pedestrians().push_back(make_ped(2, Vec2(10.0, -0.05), Vec2(0.0, -0.05), 1.2));
  const StaticObstacles none;
  double min_d = 1e9, max_lateral = 0.0;
  for (int k = 0; k < 240; ++k) {
    crowd.step(0.05, none, std::nullopt);
    const auto& p = crowd.pedestrians();
    min_d = std::min(min_d, (p[0].position - p[1].position).norm());
    max_lateral = std::max(max_lateral, std::fabs(p[0].position.y() - 0.05));
  }
  // They pass each other: ped 1 ends up right of ped 2 in x.
  EXPECT_GT(crowd.pedestrians()[0].position.x(), crowd.pedestrians()[1].position.x());
  EXPECT_GT(max_lateral, 0.1);  // visible deflection
  EXPECT_GT(min_d, 0.3);        // bodies (0.5 m summed) overlap by less than 0.2 m
}

TEST(SocialForce, SpeedCapHolds) {
  ev::SocialForceCrowd crowd{ev::SocialForceConfig{}};
  // Strongly pushed from behind by a very close neighbour: the cap 1.3 * 1.0 m/s must hold.
  crowd.pedestrians().push_back(make_ped(1, Vec2(0.0, 0.0), Vec2(10.0, 0.0), 1.0));
  crowd.pedestrians().push_back(make_ped(2, Vec2(-0.05, 0.0), Vec2(10.0, 0.0), 1.0));
  const StaticObstacles none;
  for (int k = 0; k < 40; ++k) {
    crowd.step(0.05, none, std::nullopt);
    for (const ev::Pedestrian& p : crowd.pedestrians())
      EXPECT_LE(p.velocity.norm(), 1.3 * 1.0 + 1e-12);
  }
}

TEST(SocialForce, ObstacleRepulsion) {
  ev::SocialForceCrowd crowd{ev::SocialForceConfig{}};
  StaticObstacles obs;
  obs.discs.push_back({Vec2(0.0, 0.0), 0.5});
  // Point 0.2 m from the disc surface on +x: (U0 / R) exp(-0.2 / 0.2) = 50 / e along +x.
  const Vec2 f = crowd.obstacle_force(Vec2(0.7, 0.0), obs);
  EXPECT_NEAR(f.x(), 50.0 * std::exp(-1.0), 1e-9);
  EXPECT_NEAR(f.y(), 0.0, 1e-12);
  obs.discs.clear();
  obs.segments.push_back({Vec2(-1.0, 0.0), Vec2(1.0, 0.0)});
  const Vec2 g = crowd.obstacle_force(Vec2(0.3, 0.4), obs);  // 0.4 m above: 50 e^-2 along +y
  EXPECT_NEAR(g.y(), 50.0 * std::exp(-2.0), 1e-9);
  EXPECT_NEAR(g.x(), 0.0, 1e-12);
}

TEST(Scenarios, GeometryAndDensity) {
  for (ev::FlowKind f :
       {ev::FlowKind::kOpposing, ev::FlowKind::kIntersecting, ev::FlowKind::kUnstructured}) {
    ev::ScenarioConfig c;
    c.flow = f;
    c.num_pedestrians = 12;
    ev::CrowdWorld w(c, 42);
    EXPECT_DOUBLE_EQ(w.robot_start().y(), -2.5);
    EXPECT_DOUBLE_EQ(w.robot_goal().y(), 12.5);
    const double len = (w.robot_goal() - w.robot_start()).norm();
    EXPECT_GE(len, 15.0);
    EXPECT_LE(len, std::sqrt(15.0 * 15.0 + 4.0 * 4.0));
    ASSERT_EQ(w.obstacles().discs.size(), 3u);
    const Vec2 dir = (w.robot_goal() - w.robot_start()).normalized();
    for (const auto& d : w.obstacles().discs) {
      const Vec2 rel = d.center - w.robot_start();
      const double lateral = std::fabs(rel.x() * dir.y() - rel.y() * dir.x());
      EXPECT_GE(lateral, 1.0 - 1e-9);  // off the straight line
      EXPECT_LE(lateral, 2.5 + 1e-9);
    }
    std::vector<PedestrianObservation> peds;
    for (int k = 0; k < 600; ++k) w.advance(0.05, ev::ExternalAgent{w.robot_start(), Vec2::Zero()});
    w.pedestrians(peds);
    EXPECT_EQ(peds.size(), 12u);  // constant density
    for (const auto& p : peds) {
      EXPECT_GT(p.position.x(), -1.0);
      EXPECT_LT(p.position.x(), 11.0);
      EXPECT_GT(p.position.y(), -1.0);
      EXPECT_LT(p.position.y(), 11.0);
    }
    if (f != ev::FlowKind::kUnstructured) {
      EXPECT_GT(w.respawns(), 0);
    }
  }
}

// Robot parked on the opposing flow's exit line: with exit_clearance_m = 3 no track vanishes
// within 3 m of it (the walkers go on and respawn farther away); with the default they do.
TEST(Scenarios, ExitClearanceKeepsWalkersFromVanishingNextToTheRobot) {
  const auto closest_vanishing = [](double exit_clearance, int* respawns) {
    ev::ScenarioConfig c;
    c.flow = ev::FlowKind::kOpposing;
    c.num_pedestrians = 12;
    c.exit_clearance_m = exit_clearance;
    ev::CrowdWorld w(c, 7);
    const ev::ExternalAgent robot{Vec2(5.0, 0.0), Vec2::Zero()};
    std::vector<PedestrianObservation> prev, cur;
    w.pedestrians(prev);
    double closest = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 1200; ++k) {
      w.advance(0.05, robot);
      w.pedestrians(cur);
      EXPECT_EQ(cur.size(), 12u);
      for (const auto& p : prev) {
        const bool kept = std::any_of(cur.begin(), cur.end(),
                                      [&](const PedestrianObservation& q) { return q.id == p.id; });
        if (!kept) closest = std::min(closest, (p.position - robot.position).norm());
      }
      prev = cur;
    }
    *respawns = w.respawns();
    return closest;
  };
  int respawns_default = 0, respawns_clear = 0;
  EXPECT_LT(closest_vanishing(0.0, &respawns_default), 3.0);
  EXPECT_GE(closest_vanishing(3.0, &respawns_clear), 3.0 - 0.1);  // one step of walking
  EXPECT_GT(respawns_default, 0);
  EXPECT_GT(respawns_clear, 0);
  ev::ScenarioConfig bad;
  bad.exit_clearance_m = -1.0;
  try {
    bad.validate();
    ADD_FAILURE() << "negative exit clearance accepted";
  } catch (const coconav::ConfigError& e) {
    EXPECT_EQ(e.field(), "ScenarioConfig::exit_clearance_m");
  }
}

// A larger spawn clearance brings respawned walkers in farther from a robot standing just below
// the opposing flow's entry line (the walkers who respawn 1-2 m in front of a robot and walk at
// it, docs/results.md "Can the corridor be crossed"); a clearance <= 0 is a configuration error.
TEST(Scenarios, SpawnClearanceKeepsNewWalkersAwayFromTheRobot) {
  const auto closest_appearance = [](double clearance) {
    ev::ScenarioConfig c;
    c.flow = ev::FlowKind::kOpposing;
    c.num_pedestrians = 12;
    c.spawn_robot_clearance_m = clearance;
    ev::CrowdWorld w(c, 5);
    const ev::ExternalAgent robot{Vec2(5.0, 8.5), Vec2::Zero()};
    std::vector<PedestrianObservation> prev, cur;
    w.pedestrians(prev);
    double closest = std::numeric_limits<double>::infinity();
    int appeared = 0;
    for (int k = 0; k < 1200; ++k) {
      w.advance(0.05, robot);
      w.pedestrians(cur);
      for (const auto& q : cur) {
        const bool seen = std::any_of(prev.begin(), prev.end(),
                                      [&](const PedestrianObservation& p) { return p.id == q.id; });
        if (seen) continue;
        ++appeared;
        closest = std::min(closest, (q.position - robot.position).norm());
      }
      prev = cur;
    }
    EXPECT_GT(appeared, 5);
    return closest;
  };
  const double near = closest_appearance(1.0), far = closest_appearance(4.0);
  EXPECT_LT(near, 2.5);
  EXPECT_GT(far, near + 1.0);
  ev::ScenarioConfig bad;
  bad.spawn_robot_clearance_m = 0.0;
  try {
    bad.validate();
    ADD_FAILURE() << "zero spawn clearance accepted";
  } catch (const coconav::ConfigError& e) {
    EXPECT_EQ(e.field(), "ScenarioConfig::spawn_robot_clearance_m");
  }
}

// The side walls are segments of the robot's map on the area's side edges, closed by end walls
// side_wall_overhang_m behind the start and past the goal; the crowd does not see them, so that
// it moves exactly as in the open scene of the same seed.
TEST(Scenarios, SideWallsBoundTheRobotsMapAndLeaveTheCrowdAlone) {
  for (const ev::FlowKind f :
       {ev::FlowKind::kOpposing, ev::FlowKind::kIntersecting, ev::FlowKind::kUnstructured}) {
    ev::ScenarioConfig open;
    open.flow = f;
    open.num_pedestrians = 12;
    ev::ScenarioConfig walled = open;
    walled.side_walls = true;
    walled.side_wall_overhang_m = 1.5;
    ev::CrowdWorld a(open, 3), b(walled, 3);
    EXPECT_TRUE(a.obstacles().segments.empty());
    ASSERT_EQ(b.obstacles().segments.size(), 4u);
    ASSERT_EQ(b.obstacles().discs.size(), a.obstacles().discs.size());
    // The four walls are the sides of the rectangle [0, area] x [y0, y1].
    const double y0 = open.start_y_m - 1.5, y1 = open.goal_y_m + 1.5;
    double length = 0.0;
    for (const auto& s : b.obstacles().segments) {
      length += (s.b - s.a).norm();
      for (const Vec2& e : {s.a, s.b}) {
        EXPECT_TRUE(e.x() == 0.0 || e.x() == open.area_size_m) << e.transpose();
        EXPECT_TRUE(e.y() == y0 || e.y() == y1) << e.transpose();
      }
    }
    EXPECT_DOUBLE_EQ(length, 2.0 * (open.area_size_m + (y1 - y0)));
    // Start and goal inside, at least 1 m from every wall.
    for (const Vec2& p : {b.robot_start(), b.robot_goal()})
      for (const auto& s : b.obstacles().segments)
        EXPECT_GE(coconav::distance_to_segment(p, s.a, s.b), 1.0 - 1e-12);
    EXPECT_EQ(a.robot_start(), b.robot_start());
    EXPECT_EQ(a.robot_goal(), b.robot_goal());
    const ev::ExternalAgent robot{Vec2(5.0, 5.0), Vec2(0.0, 0.5)};
    std::vector<PedestrianObservation> pa, pb;
    for (int k = 0; k < 600; ++k) {
      a.advance(0.05, robot);
      b.advance(0.05, robot);
      a.pedestrians(pa);
      b.pedestrians(pb);
      ASSERT_EQ(pa.size(), pb.size());
      for (std::size_t i = 0; i < pa.size(); ++i) {
        ASSERT_EQ(pa[i].id, pb[i].id);
        ASSERT_EQ(pa[i].position, pb[i].position) << "step " << k;
      }
    }
  }
  ev::ScenarioConfig bad;
  for (const double v : {-0.1, std::numeric_limits<double>::infinity()}) {
    bad.side_wall_overhang_m = v;
    try {
      bad.validate();
      ADD_FAILURE() << "side_wall_overhang_m = " << v << " accepted";
    } catch (const coconav::ConfigError& e) {
      EXPECT_EQ(e.field(), "ScenarioConfig::side_wall_overhang_m");
    }
  }
}

TEST(Scenarios, FlowDirections) {
  // Opposing: mean velocity points down (-y); intersecting: to the right (+x).
  for (auto [f, axis, sign] : {std::tuple{ev::FlowKind::kOpposing, 1, -1.0},
                               std::tuple{ev::FlowKind::kIntersecting, 0, 1.0}}) {
    ev::ScenarioConfig c;
    c.flow = f;
    c.num_pedestrians = 8;
    ev::CrowdWorld w(c, 3);
    for (int k = 0; k < 100; ++k) w.advance(0.05, ev::ExternalAgent{});
    double v = 0.0;
    for (const auto& p : w.crowd().pedestrians()) v += p.velocity[axis];
    EXPECT_GT(sign * v / 8.0, 0.8);
  }
}

TEST(Scenarios, ShiftChangesCrowdSpeed) {
  ev::ScenarioConfig c;
  c.flow = ev::FlowKind::kIntersecting;
  c.num_pedestrians = 8;
  c.shift.enabled = true;
  c.shift.time_s = 1.0;
  ev::ScenarioConfig base = c;
  base.shift.enabled = false;
  ev::CrowdWorld w(c, 9), w0(base, 9);
  for (int k = 0; k < 40; ++k) {
    w.advance(0.05, ev::ExternalAgent{});
    w0.advance(0.05, ev::ExternalAgent{});
  }
  // Preferred speeds are x1.5 after t = 1 s (same seed: same draws before the shift).
  const auto& a = w.crowd().pedestrians();
  const auto& b = w0.crowd().pedestrians();
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].id == b[i].id) {
      EXPECT_NEAR(a[i].preferred_speed_mps, 1.5 * b[i].preferred_speed_mps, 1e-12);
    }
}

TEST(Runner, DeterministicFromSeed) {
  ev::ScenarioConfig c;
  c.flow = ev::FlowKind::kUnstructured;
  c.num_pedestrians = 8;
  ev::EpisodeOptions o;
  ev::GoalSeekingPlanner p1, p2, p3;
  const ev::EpisodeResult a = ev::run_episode(c, 17, p1, o);
  const ev::EpisodeResult b = ev::run_episode(c, 17, p2, o);
  const ev::EpisodeResult d = ev::run_episode(c, 18, p3, o);
  EXPECT_TRUE(same_metrics(a, b));
  EXPECT_FALSE(same_metrics(a, d));
  // The straight driver at 0.6 m/s covers 15-15.5 m in about 26 s (plus turn-in).
  EXPECT_TRUE(a.success);
  EXPECT_GT(a.time_s, 24.0);
  EXPECT_LT(a.time_s, 30.0);
  EXPECT_EQ(a.steps * 4, a.substeps - 1);  // 4 sub-steps per step, plus the final check
}

TEST(Runner, TimeoutAndPlannerError) {
  struct Still final : ev::Planner {
    std::string name() const override { return "still"; }
    void reset(const ev::EpisodeContext&) override {}
    ev::PlanningOutput plan(const ev::PlanningInput&) override { return {}; }
  };
  struct Thrower final : ev::Planner {
    std::string name() const override { return "thrower"; }
    void reset(const ev::EpisodeContext&) override {}
    ev::PlanningOutput plan(const ev::PlanningInput& in) override {
      if (in.step == 3) throw std::runtime_error("boom");
      return {};
    }
  };
  ev::ScenarioConfig c;
  c.num_pedestrians = 0;
  ev::EpisodeOptions o;
  o.time_limit_s = 5.0;
  Still still;
  const auto r = ev::run_episode(c, 1, still, o);
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(r.timeout);
  EXPECT_EQ(r.steps, 25);  // 5 s / 0.2 s
  EXPECT_DOUBLE_EQ(r.time_s, 5.0);
  EXPECT_FALSE(std::isfinite(r.min_clearance_m));  // nobody there
  Thrower thrower;
  const auto t = ev::run_episode(c, 1, thrower, o);
  EXPECT_TRUE(t.planner_error);
  EXPECT_FALSE(t.success);
  EXPECT_EQ(t.steps, 3);
}

TEST(Metrics, CrowdContactIsTwoPedestriansTouching) {
  ev::EpisodeMetrics m(0.35);
  ev::EpisodeResult r;
  const StaticObstacles none;
  // Radii 0.25 and 0.3: contact below a centre distance of 0.55 m. The robot is far away.
  std::vector<PedestrianObservation> peds = {
      {1, Vec2(0.0, 0.0), 0.25}, {2, Vec2(0.56, 0.0), 0.3}, {3, Vec2(5.0, 0.0), 0.25}};
  m.substep(Vec2(0, 10), peds, none, r);
  EXPECT_FALSE(r.crowd_contact);
  peds[1].position = Vec2(0.0, 0.54);
  m.substep(Vec2(0, 10), peds, none, r);
  EXPECT_TRUE(r.crowd_contact);
  EXPECT_FALSE(r.collision);  // the robot touched nobody
  // A later sub-step without contact does not clear it; the summary counts the episode.
  peds[1].position = Vec2(3.0, 0.0);
  m.substep(Vec2(0, 10), peds, none, r);
  EXPECT_TRUE(r.crowd_contact);
  ev::EpisodeResult clean;
  m.substep(Vec2(0, 10), peds, none, clean);
  EXPECT_FALSE(clean.crowd_contact);
  const ev::RunSummary s = ev::summarize({&r, &clean});
  EXPECT_DOUBLE_EQ(s.CR_crowd, 0.5);
  EXPECT_DOUBLE_EQ(s.CR, 0.0);
}

TEST(Metrics, HandMadeTrace) {
  ev::EpisodeMetrics m(0.35);
  ev::EpisodeResult r;
  const StaticObstacles obs{{{Vec2(0.0, 5.0), 0.5}}, {}};
  std::vector<PedestrianObservation> peds = {{1, Vec2(2.0, 0.0), 0.25}};
  // Sub-step 1: robot at origin, ped at 2 m: clearance 2 - 0.6 = 1.4 (social band);
  // obstacle clearance 5 - 0.5 - 0.35 = 4.15.
  EXPECT_NEAR(m.substep(Vec2(0, 0), peds, obs, r), 1.4, 1e-12);
  // Sub-step 2: ped at 0.9 m: clearance 0.3 (intimate band), no contact.
  peds[0].position = Vec2(0.9, 0.0);
  m.substep(Vec2(0, 0), peds, obs, r);
  // Sub-step 3: ped at 0.5 m: clearance -0.1, a contact.
  peds[0].position = Vec2(0.5, 0.0);
  m.substep(Vec2(0, 0), peds, obs, r);
  // Sub-step 4: robot at (0, 4.2): obstacle clearance 0.8 - 0.85 = -0.05 (obstacle contact),
  // ped clearance sqrt(0.25 + 17.64) - 0.6 = 3.63 (outside all bands).
  peds[0].position = Vec2(0.5, 0.0);
  m.substep(Vec2(0, 4.2), peds, obs, r);
  EXPECT_NEAR(r.min_clearance_m, -0.1, 1e-12);
  EXPECT_TRUE(r.collision);
  EXPECT_EQ(r.contact_substeps, 1);
  EXPECT_TRUE(r.obstacle_collision);
  EXPECT_NEAR(r.min_obstacle_clearance_m, -0.05, 1e-12);
  EXPECT_EQ(r.intimate_substeps, 2);  // 0.3 and -0.1
  EXPECT_EQ(r.personal_substeps, 0);
  EXPECT_EQ(r.social_substeps, 1);  // 1.4
  EXPECT_EQ(r.substeps, 4);
  // Path 3-4-5 triangle legs: 3 + 4 = 7 m.
  ev::EpisodeMetrics::moved(Vec2(0, 0), Vec2(3, 0), r);
  ev::EpisodeMetrics::moved(Vec2(3, 0), Vec2(3, 4), r);
  EXPECT_DOUBLE_EQ(r.path_length_m, 7.0);
  // Cycle times 1..100 ms: mean 50.5, p99 = 99th smallest = 99, max 100.
  for (int i = 1; i <= 100; ++i) {
    ev::PlanningOutput out;
    out.mode = i <= 70 ? ev::PlanMode::kNominal
                       : (i <= 90 ? ev::PlanMode::kContingency : ev::PlanMode::kBraking);
    out.no_certified_action = i > 90;
    out.calibration.score = {0.1 * (i % 10), std::nan("")};
    out.calibration.issued_q_raw = {0.45, 1.0};
    m.plan_step(out, static_cast<double>(i), r);
  }
  m.finish(r);
  EXPECT_DOUBLE_EQ(r.cycle_ms_mean, 50.5);
  EXPECT_DOUBLE_EQ(r.cycle_ms_p99, 99.0);
  EXPECT_DOUBLE_EQ(r.cycle_ms_max, 100.0);
  EXPECT_EQ(r.mode_counts[0], 70);
  EXPECT_EQ(r.mode_counts[1], 20);
  EXPECT_EQ(r.mode_counts[2], 10);
  EXPECT_EQ(r.no_cert_steps, 10);
  // tau = 1 scores 0.0..0.9 (i % 10): misses when > 0.45, i.e. 0.5..0.9: 5 of every 10.
  ASSERT_EQ(r.cov_judged.size(), 2u);
  EXPECT_EQ(r.cov_judged[0], 100);
  EXPECT_EQ(r.cov_miss[0], 50);
  EXPECT_EQ(r.cov_judged[1], 0);  // NaN scores are not judged
}

TEST(Metrics, Summarize) {
  // Three episodes: success (NT 30, PL 15, MD 0.5), success with contact (NT 40, PL 16,
  // MD -0.1), timeout (NT 90, PL 5, MD 0.9).
  std::vector<ev::EpisodeResult> eps(3);
  const double nt[] = {30, 40, 90}, pl[] = {15, 16, 5}, md[] = {0.5, -0.1, 0.9};
  for (int i = 0; i < 3; ++i) {
    eps[i].scenario = "opposing";
    eps[i].method = "straight";
    eps[i].seed = static_cast<std::uint64_t>(10 + i);
    eps[i].time_s = nt[i];
    eps[i].path_length_m = pl[i];
    eps[i].min_clearance_m = md[i];
    eps[i].success = i < 2;
    eps[i].timeout = i == 2;
    eps[i].collision = i == 1;
    eps[i].steps = 100;
    eps[i].mode_counts[0] = 100;
  }
  ev::LedgerSummary l;
  l.steps = 100;
  l.violation_rate = 0.02;
  l.bound = 0.15;
  l.no_certified = 5;
  eps[0].ledger = l;
  std::vector<const ev::EpisodeResult*> ptr = {&eps[0], &eps[1], &eps[2]};
  const ev::RunSummary s = ev::summarize(ptr);
  EXPECT_DOUBLE_EQ(s.SR, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.CR, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.timeout_rate, 1.0 / 3.0);
  // MD mean (0.5 - 0.1 + 0.9) / 3 = 0.4333..; sample std sqrt(((0.0667)^2 + 0.5333^2 +
  // 0.4667^2) / 2) = sqrt(0.2533) = 0.50332.
  EXPECT_NEAR(s.MD.mean, 1.3 / 3.0, 1e-12);
  EXPECT_NEAR(s.MD.stddev, 0.503322295, 1e-8);
  // NT over successes: mean 35, std sqrt((25 + 25) / 1) = 7.0711.
  EXPECT_DOUBLE_EQ(s.NT.mean, 35.0);
  EXPECT_NEAR(s.NT.stddev, std::sqrt(50.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.PL.mean, 15.5);
  EXPECT_NEAR(s.NT_all.mean, 160.0 / 3.0, 1e-12);
  EXPECT_EQ(s.ledger_episodes, 1);
  EXPECT_DOUBLE_EQ(s.violation_rate, 0.02);
  EXPECT_DOUBLE_EQ(s.bound, 0.15);
  EXPECT_DOUBLE_EQ(s.no_cert_rate, 0.05);
  EXPECT_DOUBLE_EQ(s.frac_nominal, 1.0);
}

TEST(Batch, ShardMergeEqualsSingleRunAndThreadsDoNotMatter) {
  ev::BatchConfig cfg;
  const auto jobs = ev::make_jobs({"opposing", "unstructured"}, {}, {4, 8}, {"straight"}, 3, 5);
  ASSERT_EQ(jobs.size(), 12u);
  auto one = ev::run_jobs(jobs, cfg, 1);
  auto two = ev::run_jobs(jobs, cfg, 2);
  ev::sort_episodes(one);
  ev::sort_episodes(two);
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) EXPECT_TRUE(same_metrics(one[i], two[i]));

  // Three shards written to JSON, read back and merged.
  const std::string dir = ::testing::TempDir();
  std::vector<std::string> files;
  std::size_t total = 0;
  for (int s = 0; s < 3; ++s) {
    auto part = ev::run_jobs(ev::shard_jobs(jobs, s, 3), cfg, 1);
    total += part.size();
    ev::sort_episodes(part);
    files.push_back(dir + "/coconav_shard" + std::to_string(s) + ".json");
    ev::write_text_file(files.back(), ev::results_to_json(part, "null"));
  }
  EXPECT_EQ(total, jobs.size());
  const auto merged = ev::merge_result_files(files);
  ASSERT_EQ(merged.size(), one.size());
  const auto ra = ev::summarize_all(one), rb = ev::summarize_all(merged);
  ASSERT_EQ(ra.size(), 4u);
  ASSERT_EQ(rb.size(), 4u);
  for (std::size_t i = 0; i < ra.size(); ++i) {
    // Deterministic fields are bit-identical (timings differ between runs).
    EXPECT_EQ(ra[i].scenario, rb[i].scenario);
    EXPECT_EQ(ra[i].peds, rb[i].peds);
    EXPECT_EQ(ra[i].trials, 3);
    EXPECT_EQ(ra[i].SR, rb[i].SR);
    EXPECT_EQ(ra[i].CR, rb[i].CR);
    EXPECT_EQ(ra[i].MD.mean, rb[i].MD.mean);
    EXPECT_EQ(ra[i].MD.stddev, rb[i].MD.stddev);
    EXPECT_EQ(ra[i].NT.mean, rb[i].NT.mean);
    EXPECT_EQ(ra[i].PL.mean, rb[i].PL.mean);
    EXPECT_EQ(ra[i].intimate_frac, rb[i].intimate_frac);
  }
  // Merging a shard twice is an error (duplicate episodes).
  EXPECT_THROW(ev::merge_result_files({files[0], files[0]}), std::runtime_error);
}

TEST(Methods, RegistryAndUnknownName) {
  EXPECT_TRUE(ev::is_method("straight"));
  EXPECT_FALSE(ev::is_method("no-such-method"));
  EXPECT_THROW(ev::make_planner("no-such-method", ev::MethodOptions{}), std::invalid_argument);
  const auto p = ev::make_planner("straight", ev::MethodOptions{});
  EXPECT_EQ(p->name(), "straight");
  const auto all = ev::method_names();
  EXPECT_EQ(std::count(all.begin(), all.end(), "straight"), 0);  // reference left out of "all"
}

TEST(Replay, StartGoalAndTimeAreDeterministic) {
  const std::string dir = ev::eth_ucy_dir(COCONAV_ETH_UCY_DEFAULT_DIR);
  const std::string path = dir + "/zara1.txt";
  if (!std::ifstream(path)) COCONAV_SKIP(coconav::testing::eth_ucy_missing(path));
  const auto scene = ev::load_replay_scene(path);
  ev::ReplayWorld a(scene, 7), b(scene, 7), c(scene, 8);
  EXPECT_EQ(a.robot_start(), b.robot_start());
  EXPECT_EQ(a.robot_goal(), b.robot_goal());
  EXPECT_EQ(a.start_time_s(), b.start_time_s());
  EXPECT_NE(a.robot_start(), c.robot_start());
  // Start and goal are 2 * 6 m apart and symmetric about the busiest cell centre.
  EXPECT_NEAR((a.robot_goal() - a.robot_start()).norm(), 12.0, 1e-9);
  EXPECT_LT((0.5 * (a.robot_goal() + a.robot_start()) - scene->busiest_center()).norm(), 1e-9);
  // Interpolation: half-way between two annotated steps of one track.
  const auto& t = scene->tracks().front();
  ASSERT_GE(t.positions.size(), 2u);
  std::vector<PedestrianObservation> peds;
  scene->at_time((static_cast<double>(t.first_step) + 0.5) * 0.4, peds);
  bool found = false;
  for (const auto& p : peds)
    if (p.id == t.id) {
      found = true;
      EXPECT_LT((p.position - 0.5 * (t.positions[0] + t.positions[1])).norm(), 1e-9);
    }
  EXPECT_TRUE(found);
  // A whole replay episode is deterministic as well.
  ev::GoalSeekingPlanner p1, p2;
  ev::EpisodeOptions o;
  const auto r1 = ev::run_world_episode(a, 7, p1, o);
  const auto r2 = ev::run_world_episode(b, 7, p2, o);
  EXPECT_TRUE(same_metrics(r1, r2));
}
