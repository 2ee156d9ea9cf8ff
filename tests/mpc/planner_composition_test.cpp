// SPDX-License-Identifier: MIT
// The `coconav` composition (PlannerConfig's defaults) against the paper's Algorithm 1
// (paper_planner_config()): presets, calibration feedback with exact forecasts, persistence of
// the calibration across episodes, the restart of the relaxed planner, and a solve budget
// shorter than one iteration.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "coconav/conformal/calibration_state.hpp"
#include "coconav/eval/eth_ucy_replay.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"

namespace coconav {
namespace planner_composition_test {
namespace {

using Planner = CoCoNavPlanner<Unicycle>;

// One pedestrian standing beside the robot's path: constant-velocity forecasts of it are exact
// from the first observation on, so every matured score is exactly 0.
struct Walker {
  Vec2 p0{4.0, 2.0};
  Vec2 v{0.0, 0.0};  // m/s
  std::vector<PedestrianObservation> at(double t) const {
    return {PedestrianObservation{7, p0 + t * v, 0.25}};
  }
};

PlannerConfig small(PlannerConfig c) {
  c.mpc.time_budget_s = std::numeric_limits<double>::infinity();
  c.deadline_s = std::numeric_limits<double>::infinity();
  return c;
}

// Runs `steps` cycles towards (8, 0) among the walker; returns the largest q_eff at tau = 1
// after the first matured score.
double run_exact(Planner& planner, int steps, double t0 = 0.0) {
  const Walker w;
  Planner::Input in;
  in.reference.goal = Vec2(8.0, 0.0);
  in.reference.desired_speed_mps = 0.6;
  Eigen::Matrix<double, 5, 1> x = Eigen::Matrix<double, 5, 1>::Zero();
  const Unicycle& robot = planner.dynamics();
  double worst = 0.0;
  for (int k = 0; k < steps; ++k) {
    const double t = t0 + 0.2 * k;
    const auto peds = w.at(t);
    in.time_s = t;
    in.state = x;
    in.pedestrians = &peds;
    const auto& r = planner.step(in);
    if (k >= 3) worst = std::max(worst, r.q_eff[0]);
    Eigen::Matrix<double, 5, 1> xn;
    robot.step(x.data(), r.command.data(), xn.data());
    x = xn;
  }
  return worst;
}

TEST(Presets, DefaultsAreTheCompositionAndThePaperPresetIsAlgorithm1) {
  const PlannerConfig c;
  EXPECT_EQ(c.score, JointScore::kMax);
  EXPECT_EQ(c.feedback, CalibrationFeedback::kEffectiveThreshold);
  EXPECT_EQ(c.certifier.pedestrian_horizon, 3);
  EXPECT_TRUE(c.filter.braking_continuation);
  EXPECT_EQ(c.filter.continuation_rule, ContinuationRule::kPreferred);
  EXPECT_EQ(c.filter.continuation_hold_steps, 12);
  EXPECT_TRUE(c.certifier.obstacle_recovery);
  EXPECT_EQ(c.filter.fallback, FallbackRule::kLeastViolating);
  EXPECT_TRUE(c.filter.static_obstacles_first);  // walls first in the fallback
  EXPECT_TRUE(c.contingency.include_evasive);
  EXPECT_EQ(c.contingency.w_progress, 1.0);  // goal progress in the library's ranking
  EXPECT_EQ(c.nominal_restarts, 0);
  EXPECT_TRUE(std::isinf(c.mpc.radius_weight_scale_m));  // shaped penalty measured, not adopted
  EXPECT_EQ(c.mpc.closing_margin_s, 1.0);                // the clearance set
  EXPECT_EQ(c.mpc.margin_buffer_m, 0.5);
  EXPECT_TRUE(c.calibrator.cpi.proportional_k_i);
  EXPECT_EQ(c.calibrator.cpi.k_i, 1.0);
  EXPECT_EQ(c.mpc.lattice_levels, 0);              // measured, not adopted (cycle time)
  EXPECT_EQ(c.delay_learning_rate_exponent, 0.0);  // measured, not adopted
  EXPECT_FALSE(c.filter.evasive_continuations);    // measured, not adopted
  EXPECT_EQ(c.acceleration_scale_s2pm, 1.0);       // per-pedestrian scales
  EXPECT_EQ(c.acceleration_scale_max, 2.0);
  EXPECT_TRUE(c.guidance.enabled);       // route guidance of the MPC reference
  EXPECT_EQ(c.exception_radius_m, 2.5);  // B within one step's reach
  EXPECT_EQ(c.relevance_radius_m, 5.0);
  const PlannerConfig p = paper_planner_config();
  EXPECT_TRUE(std::isinf(p.exception_radius_m));  // B within the relevance radius
  EXPECT_EQ(p.score, JointScore::kStacked);
  EXPECT_EQ(p.feedback, CalibrationFeedback::kRawThreshold);
  EXPECT_EQ(p.certifier.pedestrian_horizon, 0);
  EXPECT_FALSE(p.filter.braking_continuation);
  EXPECT_EQ(p.filter.continuation_rule, ContinuationRule::kRequired);
  EXPECT_FALSE(p.certifier.obstacle_recovery);
  EXPECT_EQ(p.filter.fallback, FallbackRule::kBrake);
  EXPECT_FALSE(p.filter.static_obstacles_first);
  EXPECT_FALSE(p.contingency.include_evasive);
  EXPECT_EQ(p.contingency.w_progress, 0.0);  // the paper's J_sec
  EXPECT_EQ(p.nominal_restarts, 0);
  EXPECT_EQ(p.mpc.q_cap_m, SoftMpcConfig{}.q_cap_m);
  // The paper's objective: every step weighs the same, no closing-speed margin.
  EXPECT_TRUE(std::isinf(p.mpc.radius_weight_scale_m));
  EXPECT_EQ(p.mpc.closing_margin_s, 0.0);
  EXPECT_EQ(p.mpc.margin_buffer_m, SoftMpcConfig{}.margin_buffer_m);
  EXPECT_FALSE(p.calibrator.cpi.proportional_k_i);  // CPI as the reference code
  EXPECT_EQ(p.calibrator.cpi.k_i, CpiConfig{}.k_i);
  EXPECT_EQ(p.delay_learning_rate_exponent, 0.0);
  EXPECT_FALSE(p.filter.evasive_continuations);
  EXPECT_EQ(p.acceleration_scale_s2pm, 0.0);
  EXPECT_FALSE(p.guidance.enabled);  // the MPC tracks the goal itself
  EXPECT_NO_THROW(c.validate());
  EXPECT_NO_THROW(p.validate());
}

// A group standing on the straight line to the goal: the composition's MPC tracks a guidance
// waypoint beside it, the paper preset the goal itself. The certificate is the same function
// of the executed roll-out either way.
TEST(Guidance, TheCompositionTracksAWaypointAroundTheCrowdAndThePaperPresetTheGoal) {
  std::vector<PedestrianObservation> group;
  TrackId id = 1;
  for (const Vec2& p :
       {Vec2(6.0, 0.0), Vec2(6.0, 0.7), Vec2(6.0, -0.7), Vec2(7.0, 0.35), Vec2(7.0, -0.35)}) {
    group.push_back(PedestrianObservation{id++, p, 0.25});
  }
  const auto first_reference = [&](const PlannerConfig& cfg) {
    Planner planner(Unicycle{}, ConstantVelocityPredictor{}, small(cfg));
    Planner::Input in;
    in.reference.goal = Vec2(14.0, 0.0);
    in.reference.desired_speed_mps = 0.8;
    in.time_s = 0.0;
    in.pedestrians = &group;
    const auto& r = planner.step(in);
    EXPECT_EQ(r.guided, cfg.guidance.enabled);
    if (r.guided) {
      EXPECT_TRUE(planner.guidance().report().route_found);
    }
    return r.reference_goal;
  };
  const Vec2 guided = first_reference(PlannerConfig{});
  EXPECT_GT(std::abs(guided.y()), 0.9) << guided.transpose();
  EXPECT_LT(guided.norm(), 5.0);  // lookahead_m = 3 m along 1 m cells
  EXPECT_EQ(first_reference(paper_planner_config()), Vec2(14.0, 0.0));
  PlannerConfig off;
  off.guidance.enabled = false;
  EXPECT_EQ(first_reference(off), Vec2(14.0, 0.0));
}

// coconav_replay_calibration --composition calibrates on recorded data as the composition
// does in the closed loop.
TEST(Presets, ReplayCompositionConfigFollowsPlannerConfig) {
  const PlannerConfig p;
  eval::ReplayConfig base;
  base.new_track_scale = 3.0;
  const eval::ReplayConfig r = eval::composition_replay_config(base);
  EXPECT_EQ(r.calibrator.method, p.calibrator.method);
  EXPECT_EQ(r.calibrator.cpi.proportional_k_i, p.calibrator.cpi.proportional_k_i);
  EXPECT_EQ(r.calibrator.cpi.k_i, p.calibrator.cpi.k_i);
  EXPECT_EQ(r.calibrator.cpi.learning_rate, p.calibrator.cpi.learning_rate);
  EXPECT_EQ(r.calibrator.cpi.alpha, p.calibrator.cpi.alpha);
  EXPECT_EQ(r.feedback_against_q_eff, p.feedback == CalibrationFeedback::kEffectiveThreshold);
  EXPECT_EQ(r.acceleration_scale_s2pm, p.acceleration_scale_s2pm);
  EXPECT_EQ(r.acceleration_scale_max, p.acceleration_scale_max);
  EXPECT_EQ(r.new_track_scale, 3.0);  // the caller's
}

TEST(Presets, BadLeverValuesNameTheirField) {
  auto field_of = [](const PlannerConfig& c) {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("none");
  };
  PlannerConfig a;
  a.nominal_restarts = 2;
  EXPECT_EQ(field_of(a), "PlannerConfig::nominal_restarts");
  PlannerConfig b;
  b.filter.continuation_hold_steps = -1;
  EXPECT_EQ(field_of(b), "PlannerConfig::filter.continuation_hold_steps");
  PlannerConfig c;
  c.feedback = static_cast<CalibrationFeedback>(7);
  EXPECT_EQ(field_of(c), "PlannerConfig::feedback");
  PlannerConfig rg;
  rg.guidance.crowd_sigma_m = -1.0;
  EXPECT_EQ(field_of(rg), "RouteGuidanceConfig::crowd_sigma_m");
  PlannerConfig d;
  d.mpc.q_cap_rate_mps = 0.0;
  EXPECT_EQ(field_of(d), "SoftMpcConfig::q_cap_rate_mps");
  PlannerConfig e;
  e.contingency.side_step_turn_steps = 0;
  EXPECT_EQ(field_of(e), "ContingencyConfig::side_step_turn_steps");
  PlannerConfig f;
  f.filter.continuation_rule = static_cast<ContinuationRule>(5);
  EXPECT_EQ(field_of(f), "PlannerConfig::filter.continuation_rule");
  PlannerConfig g;
  g.delay_learning_rate_exponent = -0.5;
  EXPECT_EQ(field_of(g), "PlannerConfig::delay_learning_rate_exponent");
  g.delay_learning_rate_exponent = std::nan("");
  EXPECT_EQ(field_of(g), "PlannerConfig::delay_learning_rate_exponent");
  PlannerConfig h;
  h.acceleration_scale_s2pm = -1.0;
  EXPECT_EQ(field_of(h), "PlannerConfig::acceleration_scale_s2pm");
  h.acceleration_scale_s2pm = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(h), "PlannerConfig::acceleration_scale_s2pm");
  h.acceleration_scale_s2pm = 1.0;
  h.acceleration_scale_max = 0.5;
  EXPECT_EQ(field_of(h), "PlannerConfig::acceleration_scale_max");
  h.acceleration_scale_max = std::nan("");
  EXPECT_EQ(field_of(h), "PlannerConfig::acceleration_scale_max");
  h.acceleration_scale_max = std::numeric_limits<double>::infinity();  // no cap
  EXPECT_NO_THROW(h.validate());
  PlannerConfig n;
  n.new_track_scale = 0.5;
  EXPECT_EQ(field_of(n), "PlannerConfig::new_track_scale");
  n.new_track_scale = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(n), "PlannerConfig::new_track_scale");
}

// Constant velocity wrapped so that it reports its own scale for every track.
struct ScaledCv {
  ConstantVelocityPredictor cv;
  double scale = 1.0;
  bool operator()(const TrackHistory& tracks, Forecast& out) {
    if (!cv(tracks, out)) return false;
    for (int j = 0; j < out.size(); ++j) out.set_scale(j, scale);
    return true;
  }
};

// Three walkers near the robot: 7 at constant velocity, 8 accelerating at 0.5 m/s^2 and 9 at
// 3 m/s^2 (x = x0 + a t^2 / 2). With c = 1 s^2/m and the default cap 2, the planner's scales are
// 1, 1.5 and 2 once four positions are stored; with c = 0 they are 1; a predictor's own scale
// multiplies them, and a predictor's non-finite scale is a predictor failure.
TEST(MotionScale, PlannerScalesEachTrackByItsAcceleration) {
  const auto run = [](PlannerConfig c, double predictor_scale, std::vector<double>* scales) {
    ScaledCv pred;
    pred.scale = predictor_scale;
    CoCoNavPlanner<Unicycle, ScaledCv> planner(Unicycle(UnicycleConfig{}), pred, small(c));
    CoCoNavPlanner<Unicycle, ScaledCv>::Input in;
    in.reference.goal = Vec2(8.0, 0.0);
    in.reference.desired_speed_mps = 0.0;
    in.state.setZero();
    std::int64_t failed = 0;
    for (int k = 0; k < 6; ++k) {
      const double t = 0.2 * k;
      const std::vector<PedestrianObservation> peds = {{7, Vec2(2.0 + 0.5 * t, 2.0), 0.25},
                                                       {8, Vec2(2.0 + 0.25 * t * t, -2.0), 0.25},
                                                       {9, Vec2(-2.0 + 1.5 * t * t, 3.0), 0.25}};
      in.time_s = t;
      in.pedestrians = &peds;
      planner.step(in);
      failed = planner.faults().predictor_failed;
    }
    scales->clear();
    for (TrackId id : {7, 8, 9}) {
      const int j = planner.forecast().find(id);
      scales->push_back(j >= 0 ? planner.forecast().scale(j) : -1.0);
    }
    return failed;
  };
  PlannerConfig c;
  c.acceleration_scale_s2pm = 1.0;
  std::vector<double> s;
  EXPECT_EQ(run(c, 1.0, &s), 0);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NEAR(s[0], 1.0, 1e-9);
  EXPECT_NEAR(s[1], 1.5, 1e-9);
  EXPECT_EQ(s[2], 2.0);  // 1 + 3 capped at acceleration_scale_max
  run(c, 3.0, &s);
  EXPECT_NEAR(s[1], 4.5, 1e-9);
  c.acceleration_scale_max = std::numeric_limits<double>::infinity();
  run(c, 1.0, &s);
  EXPECT_NEAR(s[2], 4.0, 1e-9);
  PlannerConfig off;
  off.acceleration_scale_s2pm = 0.0;
  run(off, 1.0, &s);
  EXPECT_EQ(s[0], 1.0);
  EXPECT_EQ(s[1], 1.0);
  EXPECT_EQ(s[2], 1.0);
  EXPECT_GT(run(c, std::nan(""), &s), 0);
}

// A walker seen for the first time at the third step gets new_track_scale times the
// predictor's scale for exactly that step (one position: no velocity yet), the motion factor
// afterwards, while a walker tracked since the start keeps the predictor's scale; with the
// default 1 nothing changes.
TEST(MotionScale, ATrackObservedOnceGetsTheNewTrackScale) {
  const auto run = [](PlannerConfig c, double predictor_scale, int steps) {
    ScaledCv pred;
    pred.scale = predictor_scale;
    CoCoNavPlanner<Unicycle, ScaledCv> planner(Unicycle(UnicycleConfig{}), pred, small(c));
    CoCoNavPlanner<Unicycle, ScaledCv>::Input in;
    in.reference.goal = Vec2(8.0, 0.0);
    in.reference.desired_speed_mps = 0.0;
    in.state.setZero();
    std::vector<double> seen;  // scale of track 5 at each step it is forecast
    for (int k = 0; k < steps; ++k) {
      const double t = 0.2 * k;
      std::vector<PedestrianObservation> peds = {{7, Vec2(2.0 + 0.5 * t, 2.0), 0.25}};
      if (k >= 2) peds.push_back({5, Vec2(1.0, -1.5 + 1.2 * (t - 0.4)), 0.25});
      in.time_s = t;
      in.pedestrians = &peds;
      planner.step(in);
      const int j = planner.forecast().find(5);
      if (j >= 0) seen.push_back(planner.forecast().scale(j));
      const int old = planner.forecast().find(7);  // seen since step 0
      EXPECT_GE(old, 0);
      if (old >= 0 && k >= 1) {
        EXPECT_NEAR(planner.forecast().scale(old), predictor_scale, 1e-12) << k;
      }
    }
    return seen;
  };
  PlannerConfig c;
  c.new_track_scale = 3.0;
  std::vector<double> s = run(c, 1.0, 5);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0], 3.0);           // observed once
  EXPECT_NEAR(s[1], 1.0, 1e-12);  // two positions: velocity known, no acceleration yet
  EXPECT_NEAR(s[2], 1.0, 1e-9);   // constant velocity: motion factor 1
  s = run(c, 2.0, 3);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0], 6.0);  // the predictor's own scale multiplies it
  s = run(PlannerConfig{}, 1.0, 3);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0], 1.0);  // default: no special case
}

TEST(DelayLearningRate, LongHorizonsLearnSlowerAndTheFirstIsUntouched) {
  PlannerConfig c;
  c.delay_learning_rate_exponent = 1.0;
  const std::vector<CalibratorConfig> plain = planner_calibrator_configs(PlannerConfig{}, 0.2);
  const std::vector<CalibratorConfig> scaled = planner_calibrator_configs(c, 0.2);
  ASSERT_EQ(scaled.size(), static_cast<std::size_t>(c.horizon));
  ASSERT_EQ(plain.size(), scaled.size());
  EXPECT_EQ(scaled[0].cpi.learning_rate, c.calibrator.cpi.learning_rate);  // Theorem 1's tau
  for (int tau = 1; tau <= c.horizon; ++tau) {
    const std::size_t i = static_cast<std::size_t>(tau - 1);
    EXPECT_EQ(plain[i].cpi.learning_rate, c.calibrator.cpi.learning_rate) << tau;
    EXPECT_DOUBLE_EQ(scaled[i].cpi.learning_rate, c.calibrator.cpi.learning_rate / tau) << tau;
    EXPECT_DOUBLE_EQ(scaled[i].quantile_tracker.learning_rate,
                     c.calibrator.quantile_tracker.learning_rate / tau);
    EXPECT_DOUBLE_EQ(scaled[i].aci.learning_rate, c.calibrator.aci.learning_rate / tau);
    // The prior thresholds are unchanged by it: 0.3 m/s x tau x dt.
    EXPECT_DOUBLE_EQ(scaled[i].cpi.initial_threshold, 0.3 * tau * 0.2);
    EXPECT_EQ(scaled[i].cpi.k_i, plain[i].cpi.k_i);
  }
  c.delay_learning_rate_exponent = 0.5;
  EXPECT_DOUBLE_EQ(planner_calibrator_configs(c, 0.2)[3].cpi.learning_rate,
                   c.calibrator.cpi.learning_rate / 2.0);
  // The planner runs them: after the same scores, a slower long horizon has moved less.
  PlannerConfig a = small(PlannerConfig{});
  PlannerConfig b = small(PlannerConfig{});
  b.delay_learning_rate_exponent = 1.0;
  Planner pa(Unicycle{}, ConstantVelocityPredictor{}, a);
  Planner pb(Unicycle{}, ConstantVelocityPredictor{}, b);
  run_exact(pa, 30);
  run_exact(pb, 30);
  const double q0 = 0.3 * 12 * 0.2;
  EXPECT_GT(std::abs(pa.calibrator().q_raw(12) - q0), std::abs(pb.calibrator().q_raw(12) - q0));
  EXPECT_EQ(pa.calibrator().q_raw(1), pb.calibrator().q_raw(1));
}

// The robot starts 0.03 m inside the certificate margin of a disc on its left, goal ahead, no
// pedestrian, and the paper's brake fallback (so that only the certificate decides whether the
// robot moves). Without the certifier's obstacle recovery nothing can be certified from there
// (no roll-out leaves the margin in one step) and the robot brakes for good; with it the
// composition drives on and leaves the margin.
TEST(ObstacleRecovery, ARobotInsideAnObstacleMarginIsNotStuckForGood) {
  StaticObstacles obstacles;
  obstacles.discs.push_back(DiscObstacle{Vec2(0.0, 0.62), 0.25});  // residual -0.03 m
  const auto run = [&](bool recovery, int* no_cert) {
    PlannerConfig c = small(PlannerConfig{});
    c.certifier.obstacle_recovery = recovery;
    c.filter.fallback = FallbackRule::kBrake;
    Planner p(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor{}, c);
    Planner::Input in;
    in.reference.goal = Vec2(6.0, 0.0);
    in.reference.desired_speed_mps = 0.8;
    in.obstacles = &obstacles;
    Eigen::Matrix<double, 5, 1> x = Eigen::Matrix<double, 5, 1>::Zero();
    *no_cert = 0;
    for (int k = 0; k < 30; ++k) {
      in.time_s = 0.2 * k;
      in.state = x;
      const auto& r = p.step(in);
      *no_cert += r.no_certified_action ? 1 : 0;
      Eigen::Matrix<double, 5, 1> xn;
      p.dynamics().step(x.data(), r.command.data(), xn.data());
      x = xn;
    }
    return Vec2(x[0], x[1]);
  };
  int stuck_n = 0, free_n = 0;
  const Vec2 stuck = run(false, &stuck_n);
  const Vec2 freed = run(true, &free_n);
  EXPECT_EQ(stuck_n, 30);
  EXPECT_LT(stuck.norm(), 1e-9);
  EXPECT_EQ(free_n, 0);
  EXPECT_GT(freed.x(), 1.5);
}

// With exact forecasts every score is 0. The paper's feedback counts a score of 0 as a miss once
// q_raw < 0 and pumps the radius; the effective feedback keeps it at 0.
TEST(Feedback, ExactForecastsDoNotSpikeTheRadiusWithTheEffectiveRule) {
  PlannerConfig eff = small(PlannerConfig{});
  eff.initial_radius_rate_mps = 0.0;    // q_0 = 0, the reference's start
  eff.calibrator = CalibratorConfig{};  // the reference CPI (fixed integrator gain K_I = 5 m)
  PlannerConfig raw = eff;
  raw.feedback = CalibrationFeedback::kRawThreshold;
  Planner a(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor{}, eff);
  Planner b(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor{}, raw);
  const double q_eff_rule = run_exact(a, 40);
  const double q_raw_rule = run_exact(b, 40);
  EXPECT_LT(q_eff_rule, 1e-9);
  EXPECT_GT(q_raw_rule, 0.5);
}

TEST(Persistence, StartEpisodeKeepsTheCalibrationResetForgetsIt) {
  Planner p(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor{}, small(PlannerConfig{}));
  run_exact(p, 30);
  const auto before = p.calibration().snapshot();
  ASSERT_GT(before.front().steps, 0);
  p.start_episode();
  EXPECT_EQ(p.calibration().snapshot().front().steps, before.front().steps);
  EXPECT_EQ(p.ledger().report().steps, 0);
  EXPECT_TRUE(p.tracks().empty());
  // Time may restart after start_episode().
  run_exact(p, 5, 0.0);
  EXPECT_EQ(p.faults().time_rejected, 0);
  p.reset();
  EXPECT_EQ(p.calibration().snapshot().front().steps, 0);
}

TEST(Persistence, SavedStateWarmStartsAnotherPlannerExactly) {
  PlannerConfig cfg = small(PlannerConfig{});
  Planner a(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor{}, cfg);
  run_exact(a, 30);
  std::stringstream file;
  save_calibration_state(file, a.calibration());
  Planner b(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor{}, cfg);
  HorizonCalibrator loaded(cfg.horizon, cfg.calibrator);
  load_calibration_state(file, loaded);
  b.restore_calibration(loaded.snapshot());
  for (int tau = 1; tau <= cfg.horizon; ++tau) {
    EXPECT_EQ(a.calibration().q_raw(tau), b.calibration().q_raw(tau)) << "tau " << tau;
    EXPECT_EQ(a.calibration().at(tau).steps(), b.calibration().at(tau).steps());
  }
  // A state of another horizon is refused and leaves the calibration unchanged.
  PlannerConfig other = cfg;
  other.horizon = 8;
  HorizonCalibrator short_h(8, other.calibrator);
  EXPECT_THROW(b.restore_calibration(short_h.snapshot()), ConfigError);
  EXPECT_EQ(a.calibration().q_raw(1), b.calibration().q_raw(1));
}

// Behind a pedestrian standing on the straight line the nominal cannot be certified; the
// restart from the selected contingency runs and its report is filled.
TEST(Restart, RelaxedPlannerIsReSolvedFromTheSelectedContingency) {
  PlannerConfig cfg = small(PlannerConfig{});
  cfg.nominal_restarts = 1;
  Planner p(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor{}, cfg);
  const std::vector<PedestrianObservation> peds = {PedestrianObservation{3, Vec2(0.9, 0.0), 0.25}};
  Planner::Input in;
  in.reference.goal = Vec2(8.0, 0.0);
  in.pedestrians = &peds;
  in.state << 0.0, 0.0, 0.0, 0.6, 0.0;
  bool restarted = false;
  for (int k = 0; k < 5; ++k) {
    in.time_s = 0.2 * k;
    const auto& r = p.step(in);
    if (r.mode != Mode::kNominal || r.restart_selected) {
      restarted = restarted || r.restarted;
      if (r.restarted) {
        EXPECT_GE(r.restart_solver.iterations, 1);
      }
    }
    EXPECT_TRUE(r.command.allFinite());
  }
  EXPECT_TRUE(restarted);
  PlannerConfig none = cfg;
  none.nominal_restarts = 0;
  Planner q(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor{}, none);
  for (int k = 0; k < 5; ++k) {
    in.time_s = 0.2 * k;
    EXPECT_FALSE(q.step(in).restarted);
  }
}

// A budget shorter than one iteration still makes progress: the first iteration always runs.
TEST(Budget, FirstIterationRunsWhateverTheBudget) {
  SoftMpcConfig m;
  m.time_budget_s = 1e-12;
  SoftMpc<Unicycle> mpc(Unicycle(UnicycleConfig{}), m);
  const double x0[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
  MpcReference ref;
  ref.goal = Vec2(5.0, 0.0);
  const Forecast none(m.horizon, 4);
  const std::vector<double> q(static_cast<std::size_t>(m.horizon), 0.0);
  const MpcReport& r = mpc.solve(x0, ref, none, q.data(), StaticObstacles{});
  EXPECT_TRUE(r.usable);
  EXPECT_EQ(r.status, MpcStatus::kTimeBudget);
  EXPECT_GE(r.iterations, 1);
  EXPECT_LT(r.final_cost, r.initial_cost);
  EXPECT_GT(mpc.rollout().controls(0, 0), 0.05);  // it commands motion towards the goal
}

}  // namespace
}  // namespace planner_composition_test
}  // namespace coconav
