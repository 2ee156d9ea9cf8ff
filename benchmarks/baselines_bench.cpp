// SPDX-License-Identifier: MIT
// Per-cycle cost of the evaluation baselines. BM_MppiCycle runs closed loop on the crowd scenes
// of BM_Cycle (bench_scenes.hpp) so that BM_Cycle / BM_MppiCycle is a like-for-like ratio.
// ACP-MPC and the ST-Planner stand-in are measured on one fixed input: the robot at the origin
// heading +y towards a goal 8 m away, pedestrians at fixed pseudo-random positions (seed 5)
// walking at up to 0.2 m per step.

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "bench_scenes.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/eval/acp_mpc.hpp"
#include "coconav/eval/mppi.hpp"
#include "coconav/eval/st_planner.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/predict/constant_velocity.hpp"

namespace {

using coconav::Forecast;
using coconav::Vec2;

coconav::Forecast crowd_forecast(int peds, int horizon = 12) {
  Forecast f(horizon, 64);
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> pos(-4.0, 4.0);
  std::uniform_real_distribution<double> vel(-0.2, 0.2);
  for (int j = 0; j < peds; ++j) {
    const int id = f.add(j, 0.25);
    const Vec2 p(pos(gen), 3.0 + pos(gen));
    const Vec2 v(vel(gen), vel(gen));
    for (int tau = 1; tau <= horizon; ++tau) f.at(id, tau) = p + tau * v;
  }
  return f;
}

// MPPI as the evaluation runs it (TrackHistory -> constant-velocity forecast, H = 12 -> one
// MPPI iteration), closed loop on the crowd scenes of BM_Cycle: the robot executes MPPI's
// command and the scene advances every iteration.
void BM_MppiCycle(benchmark::State& state) {
  coconav::eval::MppiConfig cfg;
  cfg.batch_size = static_cast<int>(state.range(0));
  cfg.time_steps = 56;
  cfg.max_pedestrians = 128;
  coconav::eval::MppiController mppi(cfg);
  coconav::bench::CrowdSceneConfig scene_cfg;
  scene_cfg.pedestrians = static_cast<int>(state.range(1));
  coconav::bench::CrowdScene scene(scene_cfg);
  const coconav::Unicycle robot;
  coconav::bench::Shuttle shuttle(robot);
  coconav::TrackHistory tracks(coconav::TrackHistoryConfig{8, 128});
  const coconav::ConstantVelocityPredictor predictor(coconav::ConstantVelocityConfig{8, 12});
  Forecast forecast(12, 128);
  mppi.set_reference_path(shuttle.position());
  std::int64_t k = 0;
  const auto cycle = [&]() -> const coconav::eval::MppiResult& {
    tracks.update(k++, scene.observations());
    forecast.clear();
    predictor(tracks, forecast);
    const auto& r = mppi.compute(shuttle.state().data(), shuttle.goal(), forecast,
                                 scene.obstacles(), &scene.observations());
    const double u[2] = {r.v_cmd, r.omega_cmd};
    shuttle.execute(u);
    scene.advance(shuttle.position());
    return r;
  };
  for (int i = 0; i < 5; ++i) cycle();
  double collision_free = 0;
  for (auto _ : state) {
    const auto& r = cycle();
    benchmark::DoNotOptimize(r.v_cmd);
    collision_free += r.collision_free_samples;
  }
  state.counters["rollout_steps"] =
      benchmark::Counter(static_cast<double>(cfg.batch_size) * cfg.time_steps,
                         benchmark::Counter::kIsIterationInvariantRate);
  state.counters["collision_free"] =
      benchmark::Counter(collision_free / cfg.batch_size, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_MppiCycle)
    ->ArgNames({"samples", "peds"})
    ->ArgsProduct({{1000, 2000}, {4, 8, 12, 24, 48, 96}})
    ->Unit(benchmark::kMillisecond);

void BM_AcpMpcSolve(benchmark::State& state) {
  coconav::eval::AcpMpc mpc;
  const Forecast f = crowd_forecast(static_cast<int>(state.range(0)));
  const std::vector<double> radii(12, 0.2);
  const coconav::StaticObstacles obstacles;
  const double x0[5] = {0.0, 0.0, M_PI / 2.0, 0.5, 0.0};
  for (auto _ : state) {
    const auto& r = mpc.solve(x0, Vec2(0.0, 8.0), f, radii.data(), obstacles);
    benchmark::DoNotOptimize(r.cost);
  }
}
BENCHMARK(BM_AcpMpcSolve)->ArgName("peds")->Arg(0)->Arg(12)->Unit(benchmark::kMillisecond);

void BM_StPlannerCycle(benchmark::State& state) {
  coconav::eval::SpatiotemporalPlanner st;
  const Forecast f = crowd_forecast(static_cast<int>(state.range(0)));
  const coconav::StaticObstacles obstacles;
  const double x0[5] = {0.0, 0.0, M_PI / 2.0, 0.5, 0.0};
  for (auto _ : state) {
    const auto& r = st.plan(x0, Vec2(0.0, 8.0), f, obstacles);
    benchmark::DoNotOptimize(r.v_cmd);
  }
}
BENCHMARK(BM_StPlannerCycle)->ArgName("peds")->Arg(0)->Arg(12)->Unit(benchmark::kMillisecond);

}  // namespace
