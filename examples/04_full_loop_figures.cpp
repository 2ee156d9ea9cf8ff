// SPDX-License-Identifier: MIT
// Example 04: the full loop in the simulator, written out for figures.
//
// What it shows: one closed-loop episode of the project's crowd simulator (opposing flow, six
// pedestrians, three static discs) driven by CoCoNav through the evaluation adapter, with the
// per-step trace recorded and written as the CSV/JSON files that scripts/plot_figures.py reads:
//   <dir>/<stem>_steps.csv   step, t, robot x, y, theta, v, omega, commands, mode (PlanMode as
//                            an integer), N, B, min clearance, q1..qH (q_eff per tau),
//                            s1..sH (matured scores), iq1..iqH (their issued thresholds)
//   <dir>/<stem>_peds.csv    step, id, x, y, radius of every pedestrian
//   <dir>/<stem>_pred.csv    step, id, tau, x, y of the forecasts (J_k only)
//   <dir>/<stem>_meta.json   start, goal, robot radius, obstacles and the episode outcome
//
// Usage: 04_full_loop_figures [DIR]   (default ./figures_04; created if missing)
// Check: the steps CSV exists and has one row per planning step. Exits 0 when it does.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "coconav/eval/coconav_planners.hpp"
#include "coconav/eval/results_io.hpp"
#include "coconav/eval/runner.hpp"
#include "coconav/eval/scenarios.hpp"

int main(int argc, char** argv) {
  namespace ev = coconav::eval;
  const std::string dir = argc > 1 ? argv[1] : "figures_04";

  // 1) The scenario: a seeded world, so every run draws the same crowd.
  ev::ScenarioConfig scenario;
  scenario.flow = ev::FlowKind::kOpposing;
  scenario.num_pedestrians = 6;
  const std::uint64_t seed = 7;

  // 2) The planner: Algorithm 1 with the evaluation parameters (iteration-limited MPC, no wall
  // clock deadline, so the result does not depend on the machine's load).
  ev::CoCoNavEvalConfig cfg;
  cfg.planner = ev::evaluation_planner_config();
  ev::CoCoNavEvalPlanner planner(cfg);

  // 3) The episode: 0.2 s planning steps, 90 s limit, with the trace and forecasts recorded.
  ev::EpisodeOptions options;
  options.record_trace = true;
  options.record_predictions = true;
  ev::EpisodeResult result;
  try {
    result = ev::run_episode(scenario, seed, planner, options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "episode failed: %s\n", e.what());
    return 1;
  }
  std::printf("episode %s/%d peds/seed %llu: %s in %.1f s, path %.2f m, min clearance %.2f m\n",
              result.scenario.c_str(), result.peds, static_cast<unsigned long long>(seed),
              result.success ? "success" : (result.timeout ? "timeout" : "failure"), result.time_s,
              result.path_length_m, result.min_clearance_m);
  std::printf("steps %lld: nominal %lld, contingency %lld, braking %lld; N_k = 1 on %lld\n",
              static_cast<long long>(result.steps), static_cast<long long>(result.mode_counts[0]),
              static_cast<long long>(result.mode_counts[1]),
              static_cast<long long>(result.mode_counts[2]),
              static_cast<long long>(result.no_cert_steps));

  // 4) Write the trace files (the directory is created first).
  std::string steps_csv;
  try {
    std::filesystem::create_directories(dir);
    ev::write_trace_files(dir, result);
    steps_csv = dir + "/" + ev::trace_stem(result) + "_steps.csv";
  } catch (const std::exception& e) {
    std::fprintf(stderr, "could not write the trace: %s\n", e.what());
    return 1;
  }

  // 5) Check: header plus one row per recorded step.
  std::ifstream in(steps_csv);
  std::string line;
  long long rows = -1;  // the header is not a row
  while (std::getline(in, line)) ++rows;
  const long long expected = static_cast<long long>(result.trace.steps.size());
  const bool ok = rows > 0 && rows == expected;
  std::printf("wrote %s (%lld rows, expected %lld)\n", steps_csv.c_str(), rows, expected);
  std::printf("plot it with:\n  scripts/plot_figures.py %s\n", dir.c_str());
  std::printf("%s\n", ok ? "check passed" : "check FAILED");
  return ok ? 0 : 1;
}
