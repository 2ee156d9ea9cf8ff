// SPDX-License-Identifier: MIT
// The full reference-composition cycle (CoCoNavPlanner<Unicycle>::step: track update, scoring,
// calibration, prediction, soft MPC, certification, contingency verification, archive) on the
// moving crowd of bench_scenes.hpp, swept over pedestrians x horizon.
//
// BM_Cycle runs the MPC iteration-limited (time budget and planner deadline +inf) so that the
// timings measure the work, not the budget; BM_CycleDefaultBudget keeps the shipped defaults
// (150 us soft budget, 50 ms deadline). BM_CycleShapedPenalty is BM_Cycle with the MPC's
// shaped pedestrian penalty (radius normalisation 0.3 m, closing-speed margin 1 s) and
// BM_CyclePaper with the paper's Algorithm 1 (paper_planner_config()), BM_CycleUnscaled the
// composition with every pedestrian scale 1, BM_CycleUnguided the composition without the route
// guidance, all at 12 pedestrians and H = 12, so that one run
// gives the cost ratios of those choices. Each iteration advances the scene
// by one step (its cost, BM_SceneAdvance, is below 0.5 % of a cycle) and executes the planner's
// command.

#include <benchmark/benchmark.h>

#include <limits>

#include "bench_scenes.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"

namespace {

using coconav::bench::CrowdScene;
using coconav::bench::CrowdSceneConfig;
using coconav::bench::Shuttle;
using Planner = coconav::CoCoNavPlanner<coconav::Unicycle>;

constexpr int kWarmupCycles = 50;

enum class Variant {
  kComposition,
  kShapedPenalty,
  kPaper,
  kEvasiveContinuations,
  kUnscaled,
  kLattice,
  kUnguided
};

coconav::PlannerConfig bench_planner_config(int horizon, bool default_budget,
                                            Variant variant = Variant::kComposition) {
  coconav::PlannerConfig cfg =
      variant == Variant::kPaper ? coconav::paper_planner_config() : coconav::PlannerConfig{};
  if (variant == Variant::kShapedPenalty) {
    cfg.mpc.radius_weight_scale_m = 0.3;
    cfg.mpc.closing_margin_s = 1.0;
  }
  if (variant == Variant::kEvasiveContinuations) cfg.filter.evasive_continuations = true;
  if (variant == Variant::kUnscaled) cfg.acceleration_scale_s2pm = 0.0;  // every scale 1
  if (variant == Variant::kUnguided) cfg.guidance.enabled = false;       // the MPC tracks the goal
  if (variant == Variant::kLattice) {  // the MPC's lattice of initial guesses: 3^4 two-phase
    cfg.mpc.lattice_levels = 3;
    cfg.mpc.lattice_split_steps = 4;
  }
  cfg.horizon = horizon;
  cfg.max_pedestrians = 128;  // track capacity above the largest crowd: no overflow exceptions
  if (!default_budget) {
    cfg.mpc.time_budget_s = std::numeric_limits<double>::infinity();
    cfg.deadline_s = std::numeric_limits<double>::infinity();
  }
  return cfg;
}

void run_cycles(benchmark::State& state, bool default_budget,
                Variant variant = Variant::kComposition) {
  const int peds = static_cast<int>(state.range(0));
  const int horizon = static_cast<int>(state.range(1));
  const coconav::Unicycle robot;
  Planner planner(robot,
                  coconav::ConstantVelocityPredictor(coconav::ConstantVelocityConfig{8, horizon}),
                  bench_planner_config(horizon, default_budget, variant));
  CrowdSceneConfig scene_cfg;
  scene_cfg.pedestrians = peds;
  CrowdScene scene(scene_cfg);
  Shuttle shuttle(robot);
  Planner::Input in;
  in.pedestrians = &scene.observations();
  in.obstacles = &scene.obstacles();
  in.reference.desired_speed_mps = 0.8;
  std::int64_t k = 0;
  const auto cycle = [&]() -> const Planner::Report& {
    in.time_s = static_cast<double>(k++) * robot.dt();
    in.state = shuttle.state();
    in.reference.goal = shuttle.goal();
    const Planner::Report& r = planner.step(in);
    shuttle.execute(r.command.data());
    scene.advance(shuttle.position());
    return r;
  };
  for (int i = 0; i < kWarmupCycles; ++i) cycle();

  double iterations = 0, certified = 0, nominal = 0, contingency = 0, braking = 0, tracked = 0;
  double no_certified = 0, exceptions = 0, continuation = 0;
  for (auto _ : state) {
    const Planner::Report& r = cycle();
    benchmark::DoNotOptimize(r.command.data());
    iterations += r.solver.iterations;
    certified += r.nominal.certified ? 1 : 0;
    nominal += r.mode == coconav::Mode::kNominal ? 1 : 0;
    contingency += r.mode == coconav::Mode::kContingency ? 1 : 0;
    braking += r.mode == coconav::Mode::kBraking ? 1 : 0;
    no_certified += r.no_certified_action ? 1 : 0;
    exceptions += r.perception_exception ? 1 : 0;
    continuation += planner.filter().decision().continuation_certified ? 1 : 0;
    tracked += r.tracked;
  }
  using benchmark::Counter;
  state.counters["mpc_iterations"] = Counter(iterations, Counter::kAvgIterations);
  state.counters["certified"] = Counter(certified, Counter::kAvgIterations);
  state.counters["nominal"] = Counter(nominal, Counter::kAvgIterations);
  state.counters["contingency"] = Counter(contingency, Counter::kAvgIterations);
  state.counters["braking"] = Counter(braking, Counter::kAvgIterations);
  state.counters["no_certified"] = Counter(no_certified, Counter::kAvgIterations);
  state.counters["exceptions"] = Counter(exceptions, Counter::kAvgIterations);
  state.counters["continuation"] = Counter(continuation, Counter::kAvgIterations);
  state.counters["tracked"] = Counter(tracked, Counter::kAvgIterations);
}

void BM_Cycle(benchmark::State& state) { run_cycles(state, false); }
BENCHMARK(BM_Cycle)
    ->ArgNames({"peds", "horizon"})
    ->ArgsProduct({{4, 8, 12, 24, 48, 96}, {8, 12, 20}})
    ->Unit(benchmark::kMicrosecond);

void BM_CycleDefaultBudget(benchmark::State& state) { run_cycles(state, true); }
BENCHMARK(BM_CycleDefaultBudget)
    ->ArgNames({"peds", "horizon"})
    ->ArgsProduct({{12, 48}, {12}})
    ->Unit(benchmark::kMicrosecond);

void BM_CycleShapedPenalty(benchmark::State& state) {
  run_cycles(state, false, Variant::kShapedPenalty);
}
BENCHMARK(BM_CycleShapedPenalty)
    ->ArgNames({"peds", "horizon"})
    ->Args({12, 12})
    ->Unit(benchmark::kMicrosecond);

void BM_CycleEvasiveContinuations(benchmark::State& state) {
  run_cycles(state, false, Variant::kEvasiveContinuations);
}
BENCHMARK(BM_CycleEvasiveContinuations)
    ->ArgNames({"peds", "horizon"})
    ->Args({12, 12})
    ->Unit(benchmark::kMicrosecond);

// The composition without per-pedestrian scales (as before they were adopted).
void BM_CycleUnscaled(benchmark::State& state) { run_cycles(state, false, Variant::kUnscaled); }
BENCHMARK(BM_CycleUnscaled)
    ->ArgNames({"peds", "horizon"})
    ->Args({12, 12})
    ->Unit(benchmark::kMicrosecond);

// The MPC with the lattice of initial guesses (SoftMpcConfig::lattice_levels).
void BM_CycleLattice(benchmark::State& state) { run_cycles(state, false, Variant::kLattice); }
BENCHMARK(BM_CycleLattice)
    ->ArgNames({"peds", "horizon"})
    ->Args({12, 12})
    ->Unit(benchmark::kMicrosecond);

// The composition without the route guidance of the MPC reference (RouteGuidance).
void BM_CycleUnguided(benchmark::State& state) { run_cycles(state, false, Variant::kUnguided); }
BENCHMARK(BM_CycleUnguided)
    ->ArgNames({"peds", "horizon"})
    ->Args({12, 12})
    ->Unit(benchmark::kMicrosecond);

void BM_CyclePaper(benchmark::State& state) { run_cycles(state, false, Variant::kPaper); }
BENCHMARK(BM_CyclePaper)
    ->ArgNames({"peds", "horizon"})
    ->Args({12, 12})
    ->Unit(benchmark::kMicrosecond);

void BM_SceneAdvance(benchmark::State& state) {
  CrowdSceneConfig cfg;
  cfg.pedestrians = static_cast<int>(state.range(0));
  CrowdScene scene(cfg);
  const coconav::Vec2 robot(1.0, 0.0);
  for (auto _ : state) {
    scene.advance(robot);
    benchmark::DoNotOptimize(scene.observations().data());
  }
}
BENCHMARK(BM_SceneAdvance)->ArgName("peds")->Arg(12)->Arg(96)->Unit(benchmark::kMicrosecond);

}  // namespace
