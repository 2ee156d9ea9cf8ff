// SPDX-License-Identifier: MIT
// Per-stage costs of one planning cycle, measured on inputs recorded from the reference
// composition running closed loop on the crowd scenes of bench_scenes.hpp (so each stage sees
// the forecasts, thresholds, roll-outs and scores it sees inside BM_Cycle). The recording is
// setup, outside the timed loop; the timed loop replays one recorded frame per iteration,
// cycling through kFrames frames.

#include <benchmark/benchmark.h>

#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include "bench_scenes.hpp"
#include "coconav/certify/certifier.hpp"
#include "coconav/conformal/horizon_calibrator.hpp"
#include "coconav/contingency/library.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/guidance/route_guidance.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/mpc/soft_mpc.hpp"
#include "coconav/planner.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/scoring/forecast_archive.hpp"
#include "coconav/scoring/score.hpp"

namespace {

using coconav::Forecast;
using coconav::Rollout;
using coconav::Unicycle;
using coconav::Vec2;
using Planner = coconav::CoCoNavPlanner<Unicycle>;

constexpr int kFrames = 512;
constexpr int kWarmup = 50;

/// One planning step as the composition saw it.
struct Frame {
  std::vector<coconav::PedestrianObservation> pedestrians;
  Eigen::Matrix<double, 5, 1> state;
  Eigen::Matrix<double, 2, 1> u_prev;
  Vec2 goal;
  Forecast forecast;  // J_k
  std::vector<double> q_eff, q_raw;
  Rollout nominal;  // Z_nom (the MPC's roll-out, valid when nominal_usable)
  bool nominal_usable = false;
  std::vector<coconav::HorizonScore> scores;  // s_k^tau as the archive produced them
};

struct Trace {
  std::vector<Frame> frames;
  coconav::StaticObstacles obstacles;
  coconav::PlannerConfig config;
};

/// Runs the composition (iteration-limited MPC) for kWarmup + kFrames cycles and records the
/// last kFrames. Cached per (pedestrians, horizon): recording is setup.
const Trace& trace(int peds, int horizon) {
  static std::map<std::pair<int, int>, std::unique_ptr<Trace>> cache;
  auto& slot = cache[{peds, horizon}];
  if (slot) return *slot;
  slot = std::make_unique<Trace>();
  Trace& t = *slot;
  const Unicycle robot;
  t.config.horizon = horizon;
  t.config.max_pedestrians = 128;
  t.config.mpc.time_budget_s = std::numeric_limits<double>::infinity();
  t.config.deadline_s = std::numeric_limits<double>::infinity();
  Planner planner(robot,
                  coconav::ConstantVelocityPredictor(coconav::ConstantVelocityConfig{8, horizon}),
                  t.config);
  coconav::bench::CrowdSceneConfig sc;
  sc.pedestrians = peds;
  coconav::bench::CrowdScene scene(sc);
  coconav::bench::Shuttle shuttle(robot);
  t.obstacles = scene.obstacles();
  Planner::Input in;
  in.pedestrians = &scene.observations();
  in.obstacles = &scene.obstacles();
  Eigen::Matrix<double, 2, 1> u_prev = Eigen::Matrix<double, 2, 1>::Zero();
  for (int k = 0; k < kWarmup + kFrames; ++k) {
    in.time_s = k * robot.dt();
    in.state = shuttle.state();
    in.reference.goal = shuttle.goal();
    if (k >= kWarmup) {
      Frame f;
      f.pedestrians = scene.observations();
      f.state = shuttle.state();
      f.u_prev = u_prev;
      f.goal = shuttle.goal();
      t.frames.push_back(std::move(f));
    }
    const Planner::Report& r = planner.step(in);
    if (k >= kWarmup) {
      Frame& f = t.frames.back();
      f.forecast = planner.forecast();
      f.q_eff.assign(r.q_eff, r.q_eff + horizon);
      f.q_raw.assign(r.q_raw, r.q_raw + horizon);
      f.nominal = planner.nominal_planner().rollout();
      f.nominal_usable = r.solver.usable;
      f.scores = planner.archive().report().per_tau;
    }
    u_prev = r.command;
    shuttle.execute(r.command.data());
    scene.advance(shuttle.position());
  }
  return t;
}

// --- calibration -------------------------------------------------------------------------------

/// HorizonCalibrator::update for every tau with a matured score (the calibration of one cycle).
void BM_CalibratorUpdate(benchmark::State& state) {
  const int horizon = static_cast<int>(state.range(0));
  const Trace& t = trace(12, horizon);
  coconav::HorizonCalibrator cal(horizon, t.config.calibrator);
  std::size_t i = 0;
  for (auto _ : state) {
    const Frame& f = t.frames[i++ % t.frames.size()];
    for (int tau = 1; tau <= horizon; ++tau) {
      const coconav::HorizonScore& s = f.scores[static_cast<std::size_t>(tau - 1)];
      if (!s.available) continue;
      benchmark::DoNotOptimize(cal.update(tau, s.score, cal.q_raw(tau)));
    }
  }
}
BENCHMARK(BM_CalibratorUpdate)->ArgName("horizon")->Arg(12)->Arg(24);

// --- scores and archive ------------------------------------------------------------------------

/// Joint score s_k^tau (Eq. compact_joint_score) of n individual errors, stacked and max.
void BM_JointScore(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto kind = state.range(1) == 0 ? coconav::JointScore::kStacked : coconav::JointScore::kMax;
  std::vector<double> errors(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) errors[static_cast<std::size_t>(j)] = 0.1 + 0.037 * j;
  for (auto _ : state) {
    benchmark::DoNotOptimize(errors.data());
    benchmark::DoNotOptimize(coconav::joint_score(errors.data(), n, kind));
  }
}
BENCHMARK(BM_JointScore)->ArgNames({"peds", "max"})->ArgsProduct({{4, 12, 48}, {0, 1}});

/// One cycle of the scoring stage: TrackHistory::update, ForecastArchive::evaluate (scores of all
/// H horizons and B_k), constant-velocity prediction and ForecastArchive::issue.
void BM_ScoresAndArchive(benchmark::State& state) {
  const int peds = static_cast<int>(state.range(0));
  const int horizon = 12;
  const Trace& t = trace(peds, horizon);
  coconav::TrackHistory history(coconav::TrackHistoryConfig{8, 128});
  coconav::ArchiveConfig ac;
  ac.horizon = horizon;
  ac.max_tracks = 128;
  ac.relevance_radius_m = t.config.relevance_radius_m;
  coconav::ForecastArchive archive(ac);
  const coconav::ConstantVelocityPredictor predictor(coconav::ConstantVelocityConfig{8, horizon});
  Forecast forecast(horizon, 128);
  // Replaying past the last frame restarts the recording; its tracks get new ids (offset by
  // 10^7 per lap) so that the jump reads as deaths and births, not as a forecast error.
  std::vector<coconav::PedestrianObservation> observed = t.frames[0].pedestrians;
  std::int64_t k = 0;
  double matched = 0;
  for (auto _ : state) {
    const auto n = static_cast<std::int64_t>(t.frames.size());
    const Frame& f = t.frames[static_cast<std::size_t>(k % n)];
    for (std::size_t j = 0; j < observed.size(); ++j) {
      observed[j] = f.pedestrians[j];
      observed[j].id += 10000000 * (k / n);
    }
    const Vec2 p(f.state[0], f.state[1]);
    history.update(k, observed);
    const coconav::ArchiveReport& r = archive.evaluate(k, history, p);
    matched += r.per_tau[horizon - 1].matched;
    forecast.clear();
    predictor(history, forecast);
    archive.issue(k, forecast, f.q_raw.data(), p);
    ++k;
  }
  state.counters["matched_tau_H"] = benchmark::Counter(matched, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_ScoresAndArchive)
    ->ArgName("peds")
    ->Arg(4)
    ->Arg(12)
    ->Arg(48)
    ->Unit(benchmark::kMicrosecond);

// --- certification -----------------------------------------------------------------------------

/// Certifier::certify (exact m_k, Gamma_k, argmin) of the recorded nominal roll-out, and
/// Certifier::is_certified (early exit) on the same input.
void BM_Certify(benchmark::State& state) {
  const int peds = static_cast<int>(state.range(0));
  const bool early_exit = state.range(1) != 0;
  const Trace& t = trace(peds, 12);
  const coconav::Certifier certifier(t.config.certifier);
  std::size_t i = 0;
  double certified = 0;
  for (auto _ : state) {
    const Frame& f = t.frames[i++ % t.frames.size()];
    bool ok;
    if (early_exit) {
      ok = certifier.is_certified(f.nominal, f.forecast, f.q_eff.data(), t.obstacles);
    } else {
      ok = certifier.certify(f.nominal, f.forecast, f.q_eff.data(), t.obstacles).certified;
    }
    benchmark::DoNotOptimize(ok);
    certified += ok ? 1 : 0;
  }
  state.counters["certified"] = benchmark::Counter(certified, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_Certify)
    ->ArgNames({"peds", "early_exit"})
    ->ArgsProduct({{4, 12, 48}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

/// RouteGuidance::waypoint (the composition's defaults: 1 m cells, 5 m padding) on the recorded
/// frames: the forecast over J_k at steps 1, H/2 and H priced on the grid, Dijkstra from the
/// goal, descent from the robot. The planner prices every track (not only J_k), so this is the
/// cost for that many tracks.
void BM_RouteGuidance(benchmark::State& state) {
  const int peds = static_cast<int>(state.range(0));
  const Trace& t = trace(peds, 12);
  coconav::RouteGuidance guidance(t.config.guidance);
  const Unicycle robot;
  std::size_t i = 0;
  double cells = 0;
  for (auto _ : state) {
    const Frame& f = t.frames[i++ % t.frames.size()];
    const Vec2 w =
        guidance.waypoint(robot.position(f.state.data()), f.goal, f.forecast, t.obstacles);
    benchmark::DoNotOptimize(w.data());
    cells += guidance.report().cells;
  }
  state.counters["cells"] = benchmark::Counter(cells, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_RouteGuidance)->ArgName("peds")->Arg(12)->Arg(48)->Unit(benchmark::kMicrosecond);

/// Contingency verification (Algorithm 1 lines 10-15): ContingencyLibrary::generate from x_k and
/// u_{k-1}, then select_fallback (certify every candidate, argmax m - J_sec, else Z_br).
void BM_ContingencyVerify(benchmark::State& state) {
  const int peds = static_cast<int>(state.range(0));
  const Trace& t = trace(peds, 12);
  const Unicycle robot;
  const coconav::Certifier certifier(t.config.certifier);
  coconav::ContingencyLibrary<Unicycle> library(robot, t.config.contingency, 12);
  std::size_t i = 0;
  double certified = 0, candidates = 0;
  for (auto _ : state) {
    const Frame& f = t.frames[i++ % t.frames.size()];
    library.generate(f.state.data(), f.u_prev.data());
    const coconav::FallbackSelection s =
        coconav::select_fallback(library, certifier, f.forecast, f.q_eff.data(), t.obstacles);
    benchmark::DoNotOptimize(s.candidate);
    certified += s.no_certified_action ? 0 : 1;
    candidates += s.candidates_certified;
  }
  using benchmark::Counter;
  state.counters["certified"] = Counter(certified, Counter::kAvgIterations);
  state.counters["candidates_certified"] = Counter(candidates, Counter::kAvgIterations);
}
BENCHMARK(BM_ContingencyVerify)
    ->ArgName("peds")
    ->Arg(4)
    ->Arg(12)
    ->Arg(48)
    ->Unit(benchmark::kMicrosecond);

// --- soft MPC ----------------------------------------------------------------------------------

/// SoftMpc::solve on the recorded frames, iteration-limited (time budget +inf). warm:1 keeps the
/// warm start from the previous frame (as in the closed loop), warm:0 resets before each solve.
void BM_SoftMpcSolve(benchmark::State& state) {
  const int peds = static_cast<int>(state.range(0));
  const int horizon = static_cast<int>(state.range(1));
  const bool warm = state.range(2) != 0;
  const Trace& t = trace(peds, horizon);
  const Unicycle robot;
  coconav::SoftMpcConfig cfg = t.config.mpc;
  cfg.horizon = horizon;
  cfg.robot_radius_m = t.config.certifier.robot_radius_m;
  cfg.d_safe_m = t.config.certifier.d_safe_m;
  coconav::SoftMpc<Unicycle> mpc(robot, cfg);
  std::size_t i = 0;
  double iterations = 0, usable = 0;
  for (auto _ : state) {
    const Frame& f = t.frames[i++ % t.frames.size()];
    if (!warm) mpc.reset();
    const coconav::MpcReport& r = mpc.solve(f.state.data(), coconav::MpcReference{f.goal, 0.8},
                                            f.forecast, f.q_eff.data(), t.obstacles);
    benchmark::DoNotOptimize(r.final_cost);
    iterations += r.iterations;
    usable += r.usable ? 1 : 0;
  }
  using benchmark::Counter;
  state.counters["iterations"] = Counter(iterations, Counter::kAvgIterations);
  state.counters["usable"] = Counter(usable, Counter::kAvgIterations);
}
BENCHMARK(BM_SoftMpcSolve)
    ->ArgNames({"peds", "horizon", "warm"})
    ->ArgsProduct({{4, 12, 48}, {12}, {1, 0}})
    ->Args({12, 8, 1})
    ->Args({12, 20, 1})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
