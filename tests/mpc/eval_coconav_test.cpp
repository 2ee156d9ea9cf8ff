// SPDX-License-Identifier: MIT
// CoCoNav behind the evaluation interface (eval/coconav_planners.hpp) and the method registry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "coconav/eval/batch.hpp"
#include "coconav/eval/coconav_planners.hpp"
#include "coconav/eval/methods.hpp"
#include "coconav/eval/runner.hpp"
#include "coconav/eval/scenarios.hpp"

namespace eval_coconav_test {
namespace {

using coconav::eval::CoCoNavEvalConfig;
using coconav::eval::CoCoNavEvalPlanner;
using coconav::eval::CoCoNavVariant;
using coconav::eval::EpisodeOptions;
using coconav::eval::EpisodeResult;
using coconav::eval::FlowKind;
using coconav::eval::PlanMode;
using coconav::eval::ScenarioConfig;

CoCoNavEvalConfig variant(CoCoNavVariant v) {
  return coconav::eval::coconav_variant_config(v, 12, 8, 64, 0.35, 0.6);
}

EpisodeResult run(CoCoNavVariant v, FlowKind flow, int peds, std::uint64_t seed, double limit_s) {
  ScenarioConfig sc;
  sc.flow = flow;
  sc.num_pedestrians = peds;
  EpisodeOptions eo;
  eo.time_limit_s = limit_s;
  CoCoNavEvalPlanner planner(variant(v));
  return coconav::eval::run_episode(sc, seed, planner, eo);
}

coconav::eval::EpisodeContext context() {
  coconav::eval::EpisodeContext c;
  c.seed = 3;
  c.goal = coconav::Vec2(0.0, 8.0);
  c.start = coconav::eval::RobotState{0.0, 0.0, 1.5707963267948966, 0.0, 0.0};
  return c;
}

TEST(EvalCoCoNav, VariantConfigs) {
  const double inf = std::numeric_limits<double>::infinity();
  const CoCoNavEvalConfig c = variant(CoCoNavVariant::kCoCoNav);
  EXPECT_EQ(c.name, "coconav");
  EXPECT_TRUE(c.planner.verify);
  // `coconav` is the composition (PlannerConfig's defaults); `coconav-paper` is Algorithm 1.
  EXPECT_EQ(c.planner.score, coconav::JointScore::kMax);
  EXPECT_EQ(c.planner.feedback, coconav::CalibrationFeedback::kEffectiveThreshold);
  EXPECT_EQ(c.planner.certifier.pedestrian_horizon, 3);
  EXPECT_TRUE(c.planner.filter.braking_continuation);
  EXPECT_FALSE(c.oracle);
  const CoCoNavEvalConfig paper = variant(CoCoNavVariant::kCoCoNavPaper);
  EXPECT_EQ(paper.name, "coconav-paper");
  EXPECT_EQ(paper.planner.score, coconav::JointScore::kStacked);
  EXPECT_EQ(paper.planner.feedback, coconav::CalibrationFeedback::kRawThreshold);
  EXPECT_EQ(paper.planner.certifier.pedestrian_horizon, 0);
  EXPECT_FALSE(paper.planner.filter.braking_continuation);
  EXPECT_EQ(paper.planner.nominal_restarts, 0);
  EXPECT_TRUE(variant(CoCoNavVariant::kCoCoNavOracle).oracle);
  // The ablations change the paper's Algorithm 1, as in the paper's tables.
  EXPECT_EQ(variant(CoCoNavVariant::kSoftOnly).planner.score, coconav::JointScore::kStacked);
  EXPECT_EQ(c.planner.calibrator.method, coconav::CalibratorMethod::kCpi);
  // Iteration-limited only: no soft budget, no hard deadline.
  EXPECT_EQ(c.planner.mpc.time_budget_s, inf);
  EXPECT_EQ(c.planner.deadline_s, inf);
  EXPECT_FALSE(variant(CoCoNavVariant::kSoftOnly).planner.verify);
  const CoCoNavEvalConfig q = variant(CoCoNavVariant::kQuasiHard);
  EXPECT_FALSE(q.planner.verify);
  EXPECT_DOUBLE_EQ(q.planner.mpc.weights.pedestrian, 1000.0 * c.planner.mpc.weights.pedestrian);
  EXPECT_DOUBLE_EQ(q.planner.mpc.weights.obstacle, 1000.0 * c.planner.mpc.weights.obstacle);
  EXPECT_EQ(variant(CoCoNavVariant::kPControlMpc).planner.calibrator.method,
            coconav::CalibratorMethod::kQuantileTracker);
  EXPECT_EQ(variant(CoCoNavVariant::kAciMpc).planner.calibrator.method,
            coconav::CalibratorMethod::kAci);
  EXPECT_TRUE(variant(CoCoNavVariant::kAciMpc).planner.verify);
  CoCoNavEvalConfig bad = c;
  bad.desired_speed_mps = -1.0;
  EXPECT_THROW(CoCoNavEvalPlanner{bad}, coconav::ConfigError);
}

TEST(EvalCoCoNav, RegistryHasTheTableMethods) {
  const std::vector<std::string> expected = {
      "st-planner",     "mppi",      "acp-mpc",    "coconav",      "coconav-paper",
      "coconav-oracle", "soft-only", "quasi-hard", "pcontrol-mpc", "aci-mpc"};
  EXPECT_EQ(coconav::eval::method_names(false), expected);
  EXPECT_TRUE(coconav::eval::is_method("straight"));
  // The predictor variants are registered but left out of `all`.
  EXPECT_TRUE(coconav::eval::is_method("coconav-sf"));
  EXPECT_TRUE(coconav::eval::is_method("coconav-learned"));
}

// The oracle forecast: the runner steps a copy of the world ahead and the adapter plans with
// the true future positions; in a robot-blind crowd they are exact, so the matured one-step
// scores are (numerically) zero and the effective feedback keeps q^1 at 0.
TEST(EvalCoCoNav, OracleForecastsAreExactInRobotBlindCrowds) {
  for (const auto model :
       {coconav::eval::CrowdModel::kSocialForce, coconav::eval::CrowdModel::kOrca}) {
    coconav::eval::ScenarioConfig sc;
    sc.flow = coconav::eval::FlowKind::kIntersecting;
    sc.num_pedestrians = 6;
    sc.crowd_model = model;
    coconav::eval::CrowdWorld world(sc, 5);
    coconav::eval::EpisodeOptions opt;
    opt.time_limit_s = 8.0;
    opt.record_trace = true;
    CoCoNavEvalPlanner oracle(variant(CoCoNavVariant::kCoCoNavOracle));
    ASSERT_TRUE(oracle.wants_future());
    const coconav::eval::EpisodeResult r = coconav::eval::run_world_episode(world, 5, oracle, opt);
    ASSERT_FALSE(r.planner_error);
    int judged = 0;
    for (const auto& s : r.trace.steps) {
      if (s.score.empty() || !std::isfinite(s.score[0])) continue;
      ++judged;
      EXPECT_LT(s.score[0], 1e-6) << to_string(model) << " step " << s.step;
    }
    EXPECT_GT(judged, 10) << to_string(model);
    // Collision attribution is filled consistently.
    EXPECT_EQ(r.collision_active && !r.collision, false);
  }
}

// oracle_error_fraction f: the oracle's forecast is truth + f (constant velocity - truth).
TEST(EvalCoCoNav, OracleErrorFractionScalesTheForecastError) {
  coconav::TrackHistory tracks(coconav::TrackHistoryConfig{});
  for (int k = 0; k < 3; ++k) {  // walking +x at 1 m per step
    tracks.update(k, {coconav::PedestrianObservation{7, coconav::Vec2(k, 0.0), 0.25}});
  }
  coconav::ConstantVelocityConfig cv;
  cv.horizon = 2;
  coconav::eval::EvalPredictor predictor(cv, coconav::eval::EvalPredictorKind::kConstantVelocity,
                                         0.2, 8, "");
  const std::vector<coconav::eval::PredictedTrack> future = {
      {7, 0.25, {coconav::Vec2(2.0, 1.0), coconav::Vec2(2.0, 2.0)}}};  // it turns instead
  predictor.set_future(&future);
  const auto forecast_at = [&](double f) {
    predictor.set_error_fraction(f);
    coconav::Forecast out(2, 4);
    EXPECT_TRUE(predictor(tracks, out));
    return out.at(0, 2);  // constant velocity: (4, 0); truth: (2, 2)
  };
  EXPECT_EQ(forecast_at(0.0), coconav::Vec2(2.0, 2.0));
  EXPECT_EQ(forecast_at(1.0), coconav::Vec2(4.0, 0.0));
  EXPECT_EQ(forecast_at(0.5), coconav::Vec2(3.0, 1.0));
  CoCoNavEvalConfig c = variant(CoCoNavVariant::kCoCoNavOracle);
  c.oracle_error_fraction = 1.5;
  EXPECT_THROW(CoCoNavEvalPlanner{c}, coconav::ConfigError);
}

// coconav-hm: the Helbing-Molnar predictor gets the crowd's obstacles (the discs, not the
// corridor's walls) and the robot only when the crowd reacts to it; in an opposing flow its
// 2.4 s forecast error (p90 over the relevant walkers) is far below constant velocity's.
TEST(EvalCoCoNav, HelbingMolnarVariantForecastsTheCrowdModel) {
  EXPECT_TRUE(coconav::eval::is_method("coconav-hm"));
  coconav::eval::ScenarioConfig sc;
  sc.num_pedestrians = 8;
  sc.side_walls = true;
  sc.robot_aware = true;
  const coconav::eval::CrowdWorld walled(sc, 3);
  ASSERT_NE(walled.crowd_obstacles(), nullptr);
  EXPECT_TRUE(walled.crowd_reacts_to_robot());
  EXPECT_TRUE(walled.crowd_obstacles()->segments.empty());
  EXPECT_FALSE(walled.obstacles().segments.empty());
  EXPECT_EQ(walled.crowd_obstacles()->discs.size(), walled.obstacles().discs.size());

  // The predictors of coconav and coconav-hm on 100 steps of a robot-blind opposing flow
  // (the robot parked at its start, the simulator's 0.05 s sub-steps): forecast at step k,
  // compared with the walkers' positions 12 steps later.
  sc.side_walls = false;
  sc.robot_aware = false;
  sc.num_pedestrians = 12;
  coconav::eval::CrowdWorld world(sc, 3);
  const coconav::eval::ExternalAgent robot{world.robot_start(), coconav::Vec2::Zero()};
  const coconav::ConstantVelocityConfig cvc{8, 12};
  coconav::eval::EvalPredictor cv(cvc, coconav::eval::EvalPredictorKind::kConstantVelocity, 0.2, 64,
                                  "");
  coconav::eval::EvalPredictor hm(cvc, coconav::eval::EvalPredictorKind::kHelbingMolnar, 0.2, 64,
                                  "", /*crowd_reacts_to_robot=*/false);
  hm.set_crowd_obstacles(world.crowd_obstacles());
  coconav::TrackHistory tracks(coconav::TrackHistoryConfig{8, 64});
  std::vector<coconav::Forecast> fc_cv, fc_hm;
  std::vector<std::vector<coconav::PedestrianObservation>> frames;
  std::vector<coconav::PedestrianObservation> frame;
  for (int k = 0; k < 100; ++k) {
    world.pedestrians(frame);
    frames.push_back(frame);
    tracks.update(k, frame);
    fc_cv.emplace_back(12, 64);
    fc_hm.emplace_back(12, 64);
    ASSERT_TRUE(cv(tracks, fc_cv.back()));
    ASSERT_TRUE(hm(tracks, fc_hm.back()));
    for (int s = 0; s < 4; ++s) world.advance(0.05, robot);
  }
  std::vector<double> e_cv, e_hm;
  for (int k = 8; k + 12 < 100; ++k) {
    for (const auto& o : frames[static_cast<std::size_t>(k + 12)]) {
      const int j = fc_cv[static_cast<std::size_t>(k)].find(o.id);
      if (j < 0) continue;
      e_cv.push_back((fc_cv[static_cast<std::size_t>(k)].at(j, 12) - o.position).norm());
      e_hm.push_back((fc_hm[static_cast<std::size_t>(k)].at(j, 12) - o.position).norm());
    }
  }
  ASSERT_GT(e_cv.size(), 500u);
  const auto p90 = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() * 9 / 10];
  };
  EXPECT_GT(p90(e_cv), 1.0);
  EXPECT_LT(p90(e_hm), 0.3 * p90(e_cv));
}

// --continuous: one planner runs a configuration's trials in seed order and its calibrators
// carry over; without it every episode starts cold.
TEST(EvalCoCoNav, ContinuousDeploymentCarriesTheCalibration) {
  CoCoNavEvalConfig c = variant(CoCoNavVariant::kCoCoNav);
  c.carry_calibration = true;
  CoCoNavEvalPlanner p(c);
  coconav::eval::ScenarioConfig sc;
  sc.num_pedestrians = 4;
  coconav::eval::EpisodeOptions opt;
  opt.time_limit_s = 6.0;
  coconav::eval::run_episode(sc, 1, p, opt);
  const auto steps1 = p.pipeline()->calibration().at(1).steps();
  ASSERT_GT(steps1, 0);
  coconav::eval::run_episode(sc, 2, p, opt);
  EXPECT_GT(p.pipeline()->calibration().at(1).steps(), steps1);
  CoCoNavEvalPlanner cold(variant(CoCoNavVariant::kCoCoNav));
  coconav::eval::run_episode(sc, 1, cold, opt);
  coconav::eval::run_episode(sc, 2, cold, opt);
  EXPECT_LT(cold.pipeline()->calibration().at(1).steps(),
            p.pipeline()->calibration().at(1).steps());
  // The batch groups a configuration's trials into one chain, in seed order.
  const auto jobs = coconav::eval::make_jobs({"opposing"}, {}, {4}, {"coconav", "mppi"}, 3, 10);
  const auto chains = coconav::eval::job_chains(jobs);
  ASSERT_EQ(chains.size(), 2u);
  EXPECT_EQ(chains[0].size(), 3u);
  EXPECT_EQ(jobs[chains[0][0]].seed, 10u);
  EXPECT_EQ(jobs[chains[0][2]].seed, 12u);
}

TEST(EvalCoCoNav, EveryMethodConstructsAndPlansOneStep) {
  const coconav::eval::MethodOptions options;
  const std::vector<coconav::PedestrianObservation> peds = {{1, coconav::Vec2(1.5, 4.0), 0.25},
                                                            {2, coconav::Vec2(-2.0, 6.0), 0.25}};
  const coconav::StaticObstacles obstacles;
  for (const std::string& name : coconav::eval::method_names(true)) {
    SCOPED_TRACE(name);
    std::unique_ptr<coconav::eval::Planner> p = coconav::eval::make_planner(name, options);
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(p->name(), name);
    coconav::eval::EpisodeContext ctx = context();
    ctx.obstacles = &obstacles;
    p->reset(ctx);
    coconav::eval::PlanningInput in;
    in.robot = ctx.start;
    in.goal = ctx.goal;
    in.pedestrians = &peds;
    in.obstacles = &obstacles;
    const coconav::eval::PlanningOutput out = p->plan(in);
    EXPECT_TRUE(std::isfinite(out.v_cmd));
    EXPECT_TRUE(std::isfinite(out.omega_cmd));
  }
  EXPECT_THROW(coconav::eval::make_planner("no-such-method", options), std::invalid_argument);
}

TEST(EvalCoCoNav, OutputsDiagnostics) {
  CoCoNavEvalPlanner p(variant(CoCoNavVariant::kCoCoNav));
  const coconav::StaticObstacles obstacles;
  coconav::eval::EpisodeContext ctx = context();
  ctx.obstacles = &obstacles;
  // Before reset(): brake with N = B = 1, never throw.
  coconav::eval::PlanningInput in;
  const coconav::eval::PlanningOutput pre = p.plan(in);
  EXPECT_EQ(pre.mode, PlanMode::kBraking);
  EXPECT_TRUE(pre.no_certified_action);
  EXPECT_FALSE(p.ledger().has_value());
  p.reset(ctx);
  std::vector<coconav::PedestrianObservation> peds = {{7, coconav::Vec2(0.5, 3.0), 0.25}};
  in.robot = ctx.start;
  in.goal = ctx.goal;
  in.pedestrians = &peds;
  in.obstacles = &obstacles;
  for (int k = 0; k < 3; ++k) {
    in.step = k;
    in.time_s = 0.2 * k;
    peds[0].position.x() += 0.2;  // walks +x at 1 m/s
    const coconav::eval::PlanningOutput out = p.plan(in);
    ASSERT_EQ(out.calibration.q_eff.size(), 12u);
    ASSERT_EQ(out.calibration.score.size(), 12u);
    ASSERT_EQ(out.calibration.issued_q_raw.size(), 12u);
    EXPECT_EQ(out.q_eff, out.calibration.q_eff);
    // Prior radius 0.3 m/s * tau * 0.2 s before the first score of tau matures (initial rate).
    EXPECT_NEAR(out.calibration.q_eff[11], 0.3 * 12 * 0.2, 1e-12);
    // The delayed score of horizon tau exists from step tau on: tau = 1 at k >= 1 only.
    EXPECT_EQ(std::isnan(out.calibration.score[0]), k == 0);
    EXPECT_TRUE(std::isnan(out.calibration.score[11]));
    ASSERT_EQ(out.predictions.size(), 1u);  // the one pedestrian, within 5 m (about 3 m)
    EXPECT_EQ(out.predictions[0].id, 7);
    EXPECT_EQ(out.predictions[0].positions.size(), 12u);
    EXPECT_EQ(out.planned_path.size(), 13u);  // H + 1 positions of Z_sel
  }
}

TEST(EvalCoCoNav, EpisodeIsDeterministic) {
  const EpisodeResult a = run(CoCoNavVariant::kCoCoNav, FlowKind::kIntersecting, 4, 11, 15.0);
  const EpisodeResult b = run(CoCoNavVariant::kCoCoNav, FlowKind::kIntersecting, 4, 11, 15.0);
  ASSERT_GT(a.steps, 10);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.path_length_m, b.path_length_m);  // bit-identical, not approximately
  EXPECT_EQ(a.min_clearance_m, b.min_clearance_m);
  for (int m = 0; m < 4; ++m) EXPECT_EQ(a.mode_counts[m], b.mode_counts[m]);
  EXPECT_EQ(a.no_cert_steps, b.no_cert_steps);
  ASSERT_TRUE(a.ledger.has_value() && b.ledger.has_value());
  EXPECT_EQ(a.ledger->violation_rate, b.ledger->violation_rate);
  EXPECT_GT(a.path_length_m, 0.5);  // it moved
}

TEST(EvalCoCoNav, SoftOnlyNeverReportsVerification) {
  const EpisodeResult s = run(CoCoNavVariant::kSoftOnly, FlowKind::kOpposing, 8, 5, 20.0);
  ASSERT_GT(s.steps, 0);
  // Verification off: the nominal is executed at every step (the solver never fails here).
  EXPECT_EQ(s.mode_counts[static_cast<int>(PlanMode::kNominal)], s.steps);
  EXPECT_EQ(s.mode_counts[static_cast<int>(PlanMode::kContingency)], 0);
  EXPECT_EQ(s.mode_counts[static_cast<int>(PlanMode::kBraking)], 0);
  // The same pipeline with verification on (the paper preset, which soft-only differs from in
  // `verify` only) falls back in this crowd, so the check above can fail.
  const EpisodeResult v = run(CoCoNavVariant::kCoCoNavPaper, FlowKind::kOpposing, 8, 5, 20.0);
  EXPECT_GT(v.mode_counts[static_cast<int>(PlanMode::kContingency)] +
                v.mode_counts[static_cast<int>(PlanMode::kBraking)],
            0);
}

TEST(EvalCoCoNav, LedgerSummaryIsConsistent) {
  for (const CoCoNavVariant v :
       {CoCoNavVariant::kCoCoNav, CoCoNavVariant::kPControlMpc, CoCoNavVariant::kAciMpc}) {
    SCOPED_TRACE(coconav::eval::to_string(v));
    const EpisodeResult r = run(v, FlowKind::kUnstructured, 8, 2, 20.0);
    ASSERT_TRUE(r.ledger.has_value());
    const coconav::eval::LedgerSummary& l = *r.ledger;
    // The ledger pairs V_{k}, e_k, B_k with N_{k-1}: one entry per step after the first.
    EXPECT_EQ(l.steps, r.steps - 1);
    EXPECT_EQ(l.nominal + l.contingency + l.braking, l.steps);
    EXPECT_GE(l.violation_rate, 0.0);
    EXPECT_LE(l.violation_rate, 1.0);
    // Theorem 1 pathwise: V <= e + B + N on every step, hence on the means.
    EXPECT_EQ(l.pathwise_failures, 0);
    EXPECT_LE(l.violation_rate, l.miss_rate + l.exception_rate + 1e-12);
    if (v == CoCoNavVariant::kCoCoNav) {
      // CPI: bound = delta + r_T + mean(B + N), with delta = 0.1, and it holds here.
      EXPECT_TRUE(std::isfinite(l.bound));
      EXPECT_NEAR(l.bound, 0.1 + l.r_T + l.exception_rate, 1e-12);
      EXPECT_LE(l.violation_rate, l.bound);
    } else {
      EXPECT_FALSE(std::isfinite(l.bound));  // no Proposition 1 for the other calibrators
    }
  }
}

}  // namespace
}  // namespace eval_coconav_test
