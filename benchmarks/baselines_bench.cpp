// SPDX-License-Identifier: MIT
// Per-cycle cost of the evaluation baselines (MPPI, ACP-MPC, ST-Planner stand-in), measured on
// the same inputs: the robot at the origin heading +y towards a goal 8 m away, pedestrians at
// fixed pseudo-random positions (seed 5) walking at up to 0.2 m per step.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "coconav/eval/acp_mpc.hpp"
#include "coconav/eval/mppi.hpp"
#include "coconav/eval/st_planner.hpp"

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

void BM_MppiCycle(benchmark::State& state) {
  coconav::eval::MppiConfig cfg;
  cfg.batch_size = static_cast<int>(state.range(0));
  coconav::eval::MppiController mppi(cfg);
  const Forecast f = crowd_forecast(static_cast<int>(state.range(1)));
  const coconav::StaticObstacles obstacles;
  const double x0[5] = {0.0, 0.0, M_PI / 2.0, 0.5, 0.0};
  for (auto _ : state) {
    const auto& r = mppi.compute(x0, Vec2(0.0, 8.0), f, obstacles);
    benchmark::DoNotOptimize(r.v_cmd);
  }
  state.counters["rollout_steps"] =
      benchmark::Counter(static_cast<double>(cfg.batch_size) * cfg.time_steps,
                         benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_MppiCycle)
    ->ArgNames({"samples", "peds"})
    ->ArgsProduct({{1000, 2000}, {0, 4, 12}})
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
