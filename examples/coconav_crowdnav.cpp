// SPDX-License-Identifier: MIT
/// @file
/// Closed-loop crowd-navigation benchmark (paper Section V): runs the registered methods through
/// the simulated flows and/or recorded ETH/UCY crowds and writes the Table I metrics.
/// Usage: see `coconav_crowdnav --help` and docs/evaluation.md.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "coconav/eval/batch.hpp"
#include "coconav/eval/methods.hpp"
#include "coconav/eval/results_io.hpp"

namespace {

namespace ev = coconav::eval;

const char* kUsage =
    "usage: coconav_crowdnav [options]\n"
    "  --scenario LIST   opposing,intersecting,unstructured or all (default: all, unless only\n"
    "                    --replay is given)\n"
    "  --replay FILES    ETH/UCY scene file(s), comma separated (recorded-crowd replay)\n"
    "  --peds LIST       pedestrian counts (default 4,8,12)\n"
    "  --trials T        trials per configuration (default 10); trial i uses seed S+i\n"
    "  --seed S          base seed (default 1)\n"
    "  --method LIST     comma separated method names or all (default all)\n"
    "  --shift           mid-episode crowd distribution shift (t = 10 s)\n"
    "  --robot-aware     pedestrians react to the robot (default: robot-blind)\n"
    "  --crowd MODEL     how the pedestrians move: social-force (default; Helbing & Molnar)\n"
    "                    or orca (optimal reciprocal collision avoidance, as in CrowdNav)\n"
    "  --exit-clearance M  flows: a pedestrian leaving the area within M metres of the robot\n"
    "                    walks on and respawns only once M metres away (default 0: respawn\n"
    "                    on crossing the exit line)\n"
    "  --spawn-clearance M  a pedestrian (re)spawns where it keeps M metres of surface\n"
    "                    clearance to the robot where the entry line allows (default 1)\n"
    "  --side-walls      the robot's map is a walled corridor: x = 0 and x = 10, closed 1 m\n"
    "                    behind the start and 1 m past the goal; the robot must traverse the\n"
    "                    crowd instead of walking around it; the pedestrians ignore the walls\n"
    "  --continuous      one deployment per configuration: the trials run in seed order and\n"
    "                    the CoCoNav-family calibrators carry over from episode to episode\n"
    "  --time-limit SEC  episode time limit (default 90)\n"
    "  --set KEY=VALUE   override one pipeline parameter of the CoCoNav-family methods\n"
    "                    (repeatable, applied in order; the baselines ignore it); keys below\n"
    "  --threads J       worker threads (default 1); results do not depend on J\n"
    "  --shard i/n       run only the i-th (0-based) of n round-robin slices of the job list\n"
    "  --merge A,B,...   merge result JSON files (shards) instead of running\n"
    "  --json FILE       write runs and per-episode records as JSON\n"
    "  --csv FILE        write runs as CSV\n"
    "  --figures DIR     write per-episode traces (CSV) for scripts/plot_figures.py\n"
    "  --quiet           no progress bar\n"
    "exit status: 0 done; 1 run-time failure (e.g. an output file cannot be written); 2 bad\n"
    "  arguments or a bad input file (--replay scene, --merge result file): one line on stderr\n"
    "  naming the file, the line, byte or JSON pointer, and what is wrong\n";

/// kUsage followed by the `--set` keys with the evaluation default of each.
std::string usage_text() {
  std::string u = kUsage;
  u += "keys of --set (evaluation defaults in docs/evaluation.md):\n";
  for (const ev::PlannerOverrideKey& k : ev::planner_override_keys()) {
    std::string line = "  ";
    line += k.key;
    if (line.size() < 32) line.resize(32, ' ');
    u += line + " " + k.description + (k.integer ? " (integer)" : "") + "\n";
  }
  return u;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

[[noreturn]] void usage_error(const std::string& msg) {
  std::cerr << "coconav_crowdnav: " << msg << "\n" << usage_text();
  std::exit(2);
}

/// A bad `--set`: one line on stderr, exit status 2.
[[noreturn]] void override_error(const std::string& msg) {
  std::cerr << "coconav_crowdnav: --set: " << msg << " (see --help for the keys)\n";
  std::exit(2);
}

/// Parses "KEY=VALUE" and checks the key and the value against a scratch configuration.
ev::PlannerOverride parse_override(const std::string& s) {
  const auto eq = s.find('=');
  if (eq == std::string::npos || eq == 0) override_error("expected KEY=VALUE, got '" + s + "'");
  ev::PlannerOverride o;
  o.key = s.substr(0, eq);
  const std::string v = s.substr(eq + 1);
  char* end = nullptr;
  o.value = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0') override_error("'" + o.key + "': bad number '" + v + "'");
  coconav::PlannerConfig scratch = ev::evaluation_planner_config();
  try {
    ev::apply_planner_override(scratch, o.key, o.value);
  } catch (const coconav::ConfigError& e) {
    override_error(e.what());
  }
  return o;
}

long parse_long(const std::string& s, const char* what) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0') usage_error(std::string("bad ") + what + " '" + s + "'");
  return v;
}

void progress_bar(std::size_t done, std::size_t total) {
  const int width = 40;
  const int filled = total ? static_cast<int>(width * done / total) : width;
  std::fprintf(stderr, "\r[%s%s] %zu/%zu",
               std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, total);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

std::string fmt(double v, const char* f = "%.2f") {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> flows, replay_files, methods, merge_files;
  std::vector<int> peds = {4, 8, 12};
  int trials = 10, threads = 1, shard_i = 0, shard_n = 1;
  std::uint64_t seed = 1;
  bool shift = false, robot_aware = false, quiet = false, scenario_given = false,
       continuous = false;
  double time_limit = 90.0;
  double exit_clearance = 0.0;
  double spawn_clearance = 1.0;
  bool side_walls = false;
  coconav::eval::CrowdModel crowd_model = coconav::eval::CrowdModel::kSocialForce;
  std::string json_path, csv_path, figures_dir;
  std::string method_arg = "all";
  std::vector<ev::PlannerOverride> overrides;

  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc) usage_error("missing value for " + arg);
      return argv[++a];
    };
    if (arg == "--help" || arg == "-h") {
      std::cout << usage_text();
      return 0;
    } else if (arg == "--scenario") {
      scenario_given = true;
      const std::string v = value();
      flows = v == "all" ? std::vector<std::string>{"opposing", "intersecting", "unstructured"}
                         : split(v);
    } else if (arg == "--replay") {
      for (const std::string& f : split(value())) replay_files.push_back(f);
    } else if (arg == "--peds") {
      peds.clear();
      for (const std::string& p : split(value())) {
        const long n = parse_long(p, "--peds");
        if (n < 0) usage_error("--peds must be non-negative");
        peds.push_back(static_cast<int>(n));
      }
    } else if (arg == "--trials") {
      trials = static_cast<int>(parse_long(value(), "--trials"));
      if (trials < 1) usage_error("--trials must be at least 1");
    } else if (arg == "--seed") {
      const std::string v = value();
      char* end = nullptr;
      seed = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0') usage_error("bad --seed '" + v + "'");
    } else if (arg == "--method") {
      method_arg = value();
    } else if (arg == "--shift") {
      shift = true;
    } else if (arg == "--robot-aware") {
      robot_aware = true;
    } else if (arg == "--exit-clearance") {
      const std::string v = value();
      char* end = nullptr;
      exit_clearance = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(exit_clearance) || exit_clearance < 0.0)
        usage_error("--exit-clearance must be a finite number >= 0, got '" + v + "'");
    } else if (arg == "--spawn-clearance") {
      const std::string v = value();
      char* end = nullptr;
      spawn_clearance = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(spawn_clearance) || spawn_clearance <= 0.0)
        usage_error("--spawn-clearance must be a finite number > 0, got '" + v + "'");
    } else if (arg == "--crowd") {
      const std::string v = value();
      if (v == "social-force") {
        crowd_model = coconav::eval::CrowdModel::kSocialForce;
      } else if (v == "orca") {
        crowd_model = coconav::eval::CrowdModel::kOrca;
      } else {
        usage_error("--crowd must be social-force or orca, got '" + v + "'");
      }
    } else if (arg == "--side-walls") {
      side_walls = true;
    } else if (arg == "--continuous") {
      continuous = true;
    } else if (arg == "--time-limit") {
      time_limit = std::strtod(value().c_str(), nullptr);
      if (!(time_limit > 0.0)) usage_error("--time-limit must be positive");
    } else if (arg == "--set") {
      overrides.push_back(parse_override(value()));
    } else if (arg == "--threads") {
      threads = static_cast<int>(parse_long(value(), "--threads"));
      if (threads < 1) usage_error("--threads must be at least 1");
    } else if (arg == "--shard") {
      const std::string v = value();
      const auto slash = v.find('/');
      if (slash == std::string::npos) usage_error("--shard must be i/n");
      shard_i = static_cast<int>(parse_long(v.substr(0, slash), "--shard"));
      shard_n = static_cast<int>(parse_long(v.substr(slash + 1), "--shard"));
      if (shard_n < 1 || shard_i < 0 || shard_i >= shard_n)
        usage_error("--shard i/n needs 0 <= i < n");
    } else if (arg == "--merge") {
      merge_files = split(value());
    } else if (arg == "--json") {
      json_path = value();
    } else if (arg == "--csv") {
      csv_path = value();
    } else if (arg == "--figures") {
      figures_dir = value();
    } else if (arg == "--quiet") {
      quiet = true;
    } else {
      usage_error("unknown option " + arg);
    }
  }

  try {
    std::vector<ev::EpisodeResult> episodes;
    std::ostringstream cfg;
    if (!merge_files.empty()) {
      episodes = ev::merge_result_files(merge_files);
      cfg << "{\"merged_from\":[";
      for (std::size_t i = 0; i < merge_files.size(); ++i)
        cfg << (i ? "," : "") << ev::json_string(merge_files[i]);
      cfg << "]}";
    } else {
      if (!scenario_given && replay_files.empty())
        flows = {"opposing", "intersecting", "unstructured"};
      for (const std::string& f : flows)
        if (!ev::parse_flow(f)) usage_error("unknown scenario '" + f + "'");
      methods = method_arg == "all" ? ev::method_names() : split(method_arg);
      if (methods.empty()) usage_error("no method selected");
      for (const std::string& m : methods)
        if (!ev::is_method(m)) {
          std::string known;
          for (const std::string& k : ev::method_names(true)) known += " " + k;
          usage_error("unknown method '" + m + "' (registered:" + known + ")");
        }
      std::vector<std::shared_ptr<const ev::ReplayScene>> replays;
      for (const std::string& f : replay_files) replays.push_back(ev::load_replay_scene(f));

      ev::BatchConfig batch;
      batch.scenario.shift.enabled = shift;
      batch.scenario.robot_aware = robot_aware;
      batch.scenario.exit_clearance_m = exit_clearance;
      batch.scenario.spawn_robot_clearance_m = spawn_clearance;
      batch.scenario.side_walls = side_walls;
      batch.scenario.crowd_model = crowd_model;
      batch.episode.time_limit_s = time_limit;
      batch.episode.record_trace = !figures_dir.empty();
      batch.episode.record_predictions = !figures_dir.empty();
      batch.method.dt_s = batch.episode.planning_dt_s;
      batch.method.horizon = batch.episode.horizon;
      batch.method.robot_radius_m = batch.episode.robot_radius_m;
      batch.method.goal_tolerance_m = batch.episode.goal_tolerance_m;
      batch.method.limits = batch.episode.limits;
      batch.method.planner_overrides = overrides;
      batch.method.continuous = continuous;
      batch.scenario.validate();
      // Overridden values are validated with the whole configuration (for example d_safe < 0,
      // or an MPC horizon the backend cannot take) before any episode runs.
      bool any_coconav = false;
      for (const std::string& m : methods) {
        if (!ev::uses_planner_config(m)) continue;
        any_coconav = true;
        try {
          (void)ev::make_planner(m, batch.method);
        } catch (const coconav::ConfigError& e) {
          override_error(m + ": " + e.what());
        }
      }
      if (!overrides.empty() && !any_coconav)
        std::cerr << "coconav_crowdnav: note: --set has no effect on the selected methods\n";

      const auto all_jobs = ev::make_jobs(flows, replays, peds, methods, trials, seed);
      const auto jobs = continuous ? ev::shard_job_chains(all_jobs, shard_i, shard_n)
                                   : ev::shard_jobs(all_jobs, shard_i, shard_n);
      episodes = ev::run_jobs(jobs, batch, threads,
                              quiet ? std::function<void(std::size_t, std::size_t)>{}
                                    : std::function<void(std::size_t, std::size_t)>(progress_bar));
      if (!figures_dir.empty()) {
        for (ev::EpisodeResult& e : episodes) {
          ev::write_trace_files(figures_dir, e);
          e.trace = ev::EpisodeTrace{};
        }
      }
      ev::sort_episodes(episodes);
      cfg << "{\"seed\":" << seed << ",\"trials\":" << trials
          << ",\"shift\":" << (shift ? "true" : "false")
          << ",\"robot_aware\":" << (robot_aware ? "true" : "false")
          << ",\"continuous\":" << (continuous ? "true" : "false")
          << ",\"exit_clearance_m\":" << ev::json_number(exit_clearance)
          << ",\"spawn_clearance_m\":" << ev::json_number(spawn_clearance)
          << ",\"side_walls\":" << (side_walls ? "true" : "false") << ",\"crowd\":\""
          << coconav::eval::to_string(crowd_model) << "\""
          << ",\"time_limit_s\":" << ev::json_number(time_limit)
          << ",\"planning_dt_s\":" << ev::json_number(batch.episode.planning_dt_s)
          << ",\"substeps\":" << batch.episode.substeps << ",\"shard\":\"" << shard_i << "/"
          << shard_n << "\",\"jobs\":" << jobs.size() << ",\"jobs_total\":" << all_jobs.size()
          << ",\"overrides\":[";
      for (std::size_t i = 0; i < overrides.size(); ++i)
        cfg << (i ? "," : "") << "{\"key\":" << ev::json_string(overrides[i].key)
            << ",\"value\":" << ev::json_number(overrides[i].value) << "}";
      cfg << "]}";
    }

    const auto runs = ev::summarize_all(episodes);
    std::printf("%-14s %4s %-15s %5s %11s %5s %6s %13s %13s %6s %6s %8s %8s\n", "scenario", "peds",
                "method", "SR", "MD(m)", "CR", "CRact", "NT(s)", "PL(m)", "brake", "N", "ms/cyc",
                "p99");
    for (const ev::RunSummary& r : runs)
      std::printf(
          "%-14s %4d %-15s %4.0f%% %5s±%-5s %4.0f%% %5.0f%% %6s±%-6s %6s±%-6s %5.0f%% %5.0f%% %8s "
          "%8s\n",
          r.scenario.c_str(), r.peds, r.method.c_str(), 100.0 * r.SR, fmt(r.MD.mean).c_str(),
          fmt(r.MD.stddev).c_str(), 100.0 * r.CR, 100.0 * r.CR_active, fmt(r.NT.mean).c_str(),
          fmt(r.NT.stddev).c_str(), fmt(r.PL.mean).c_str(), fmt(r.PL.stddev).c_str(),
          100.0 * r.frac_braking, 100.0 * r.N_rate, fmt(r.cycle_ms_mean, "%.3f").c_str(),
          fmt(r.cycle_ms_p99, "%.3f").c_str());
    if (!quiet) {
      std::printf(
          "SR success rate, MD mean minimum clearance (surface to surface), CR episodes with a "
          "contact,\nCRact contacts with the robot moving (> 0.1 m/s), NT/PL time and path length "
          "of the successful\nepisodes, brake share of steps braking, N share of steps with no "
          "certified action,\nms/cyc mean planning time per cycle, p99 its 99th percentile.\n");
    }
    if (!json_path.empty())
      ev::write_text_file(json_path, ev::results_to_json(episodes, cfg.str()));
    if (!csv_path.empty()) ev::write_text_file(csv_path, ev::runs_to_csv(runs));
  } catch (const ev::InputError& e) {  // a bad --replay or --merge file (already names it)
    std::cerr << "coconav_crowdnav: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "coconav_crowdnav: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "coconav_crowdnav: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
