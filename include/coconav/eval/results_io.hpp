// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Result files of the closed-loop evaluation: per-episode records and per-run aggregates as
/// JSON (exact round trip, so merged shard files aggregate to the same numbers as one run), runs
/// as CSV, and per-episode traces as CSV for scripts/plot_figures.py.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "coconav/eval/json.hpp"
#include "coconav/eval/methods.hpp"
#include "coconav/eval/metrics.hpp"

namespace coconav::eval {

/// Table order of scenarios: the three flows, then replays by name.
inline int scenario_rank(const std::string& s) {
  if (s == "opposing") return 0;
  if (s == "intersecting") return 1;
  if (s == "unstructured") return 2;
  return 3;
}

/// Canonical episode order: scenario, peds, method (registry order), shift, seed.
inline bool episode_less(const EpisodeResult& a, const EpisodeResult& b) {
  const auto ka = std::make_tuple(scenario_rank(a.scenario), a.scenario, a.peds,
                                  method_rank(a.method), a.method, a.shift, a.seed);
  const auto kb = std::make_tuple(scenario_rank(b.scenario), b.scenario, b.peds,
                                  method_rank(b.method), b.method, b.shift, b.seed);
  return ka < kb;
}

inline bool same_group(const EpisodeResult& a, const EpisodeResult& b) {
  return a.scenario == b.scenario && a.peds == b.peds && a.method == b.method && a.shift == b.shift;
}

/// Sorts canonically. @throws std::runtime_error on a duplicated episode (same key and seed).
inline void sort_episodes(std::vector<EpisodeResult>& eps) {
  std::sort(eps.begin(), eps.end(), episode_less);
  for (std::size_t i = 1; i < eps.size(); ++i) {
    if (same_group(eps[i - 1], eps[i]) && eps[i - 1].seed == eps[i].seed) {
      throw std::runtime_error("duplicate episode " + eps[i].scenario + "/" +
                               std::to_string(eps[i].peds) + "/" + eps[i].method + "/seed " +
                               std::to_string(eps[i].seed));
    }
  }
}

/// Aggregates canonically sorted episodes into one RunSummary per group.
inline std::vector<RunSummary> summarize_all(const std::vector<EpisodeResult>& sorted) {
  std::vector<RunSummary> runs;
  std::size_t i = 0;
  while (i < sorted.size()) {
    std::vector<const EpisodeResult*> group;
    std::size_t j = i;
    while (j < sorted.size() && same_group(sorted[i], sorted[j])) group.push_back(&sorted[j++]);
    runs.push_back(summarize(group));
    i = j;
  }
  return runs;
}

namespace detail {

template <class T>
std::string json_int_array(const std::vector<T>& v) {
  // Appends piecewise: GCC 12 in C++20 mode reports a false -Wstringop-overflow for
  // `const char* + std::string&&`.
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += ',';
    s += std::to_string(v[i]);
  }
  s += ']';
  return s;
}

inline std::string json_double_array(const std::vector<double>& v) {
  std::string s = "[";  // piecewise, as above
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += ',';
    s += json_number(v[i]);
  }
  s += ']';
  return s;
}

inline std::string b(bool v) { return v ? "true" : "false"; }

}  // namespace detail

/// One run aggregate as a JSON object (the fields of the app's "runs" array).
inline std::string run_to_json(const RunSummary& r) {
  using detail::b;
  std::ostringstream o;
  o << "{\"scenario\":" << json_string(r.scenario) << ",\"peds\":" << r.peds
    << ",\"method\":" << json_string(r.method) << ",\"shift\":" << b(r.shift)
    << ",\"seed\":" << r.seed << ",\"trials\":" << r.trials << ",\"SR\":" << json_number(r.SR)
    << ",\"MD_mean\":" << json_number(r.MD.mean) << ",\"MD_std\":" << json_number(r.MD.stddev)
    << ",\"MD_min\":" << json_number(r.min_MD) << ",\"CR\":" << json_number(r.CR)
    << ",\"NT_mean\":" << json_number(r.NT.mean) << ",\"NT_std\":" << json_number(r.NT.stddev)
    << ",\"PL_mean\":" << json_number(r.PL.mean) << ",\"PL_std\":" << json_number(r.PL.stddev)
    << ",\"NT_all_mean\":" << json_number(r.NT_all.mean)
    << ",\"NT_all_std\":" << json_number(r.NT_all.stddev)
    << ",\"PL_all_mean\":" << json_number(r.PL_all.mean)
    << ",\"PL_all_std\":" << json_number(r.PL_all.stddev)
    << ",\"CR_obstacle\":" << json_number(r.CR_obstacle)
    << ",\"timeout_rate\":" << json_number(r.timeout_rate)
    << ",\"planner_errors\":" << r.planner_errors
    << ",\"violation_rate\":" << json_number(r.violation_rate)
    << ",\"violation_rate_max\":" << json_number(r.violation_rate_max)
    << ",\"bound\":" << json_number(r.bound) << ",\"no_cert_rate\":" << json_number(r.no_cert_rate)
    << ",\"bound_exceeded_episodes\":" << r.bound_exceeded_episodes
    << ",\"ledger_episodes\":" << r.ledger_episodes
    << ",\"frac_nominal\":" << json_number(r.frac_nominal)
    << ",\"frac_contingency\":" << json_number(r.frac_contingency)
    << ",\"frac_braking\":" << json_number(r.frac_braking)
    << ",\"frac_other\":" << json_number(r.frac_other) << ",\"N_rate\":" << json_number(r.N_rate)
    << ",\"B_rate\":" << json_number(r.B_rate)
    << ",\"intimate_frac\":" << json_number(r.intimate_frac)
    << ",\"personal_frac\":" << json_number(r.personal_frac)
    << ",\"social_frac\":" << json_number(r.social_frac)
    << ",\"coverage\":" << detail::json_double_array(r.coverage)
    << ",\"cov_judged\":" << detail::json_int_array(r.cov_judged)
    << ",\"cycle_ms_mean\":" << json_number(r.cycle_ms_mean)
    << ",\"cycle_ms_p99\":" << json_number(r.cycle_ms_p99)
    << ",\"cycle_ms_p99_max\":" << json_number(r.cycle_ms_p99_max) << "}";
  return o.str();
}

/// One episode record as a JSON object (every field of EpisodeResult except the trace).
inline std::string episode_to_json(const EpisodeResult& e) {
  using detail::b;
  std::ostringstream o;
  o << "{\"scenario\":" << json_string(e.scenario) << ",\"peds\":" << e.peds
    << ",\"method\":" << json_string(e.method) << ",\"seed\":" << e.seed
    << ",\"shift\":" << b(e.shift) << ",\"success\":" << b(e.success)
    << ",\"timeout\":" << b(e.timeout) << ",\"collision\":" << b(e.collision)
    << ",\"obstacle_collision\":" << b(e.obstacle_collision)
    << ",\"planner_error\":" << b(e.planner_error) << ",\"time_s\":" << json_number(e.time_s)
    << ",\"path_length_m\":" << json_number(e.path_length_m)
    << ",\"min_clearance_m\":" << json_number(e.min_clearance_m)
    << ",\"min_obstacle_clearance_m\":" << json_number(e.min_obstacle_clearance_m)
    << ",\"contact_substeps\":" << e.contact_substeps << ",\"substeps\":" << e.substeps
    << ",\"steps\":" << e.steps << ",\"mode_counts\":[" << e.mode_counts[0] << ","
    << e.mode_counts[1] << "," << e.mode_counts[2] << "," << e.mode_counts[3] << "]"
    << ",\"no_cert_steps\":" << e.no_cert_steps << ",\"exception_steps\":" << e.exception_steps
    << ",\"cycle_ms_mean\":" << json_number(e.cycle_ms_mean)
    << ",\"cycle_ms_p99\":" << json_number(e.cycle_ms_p99)
    << ",\"cycle_ms_max\":" << json_number(e.cycle_ms_max)
    << ",\"intimate_substeps\":" << e.intimate_substeps
    << ",\"personal_substeps\":" << e.personal_substeps
    << ",\"social_substeps\":" << e.social_substeps
    << ",\"cov_judged\":" << detail::json_int_array(e.cov_judged)
    << ",\"cov_miss\":" << detail::json_int_array(e.cov_miss) << ",\"ledger\":";
  if (e.ledger) {
    const LedgerSummary& l = *e.ledger;
    o << "{\"steps\":" << l.steps << ",\"violation_rate\":" << json_number(l.violation_rate)
      << ",\"miss_rate\":" << json_number(l.miss_rate)
      << ",\"exception_rate\":" << json_number(l.exception_rate)
      << ",\"r_T\":" << json_number(l.r_T) << ",\"bound\":" << json_number(l.bound)
      << ",\"nominal\":" << l.nominal << ",\"contingency\":" << l.contingency
      << ",\"braking\":" << l.braking << ",\"no_certified\":" << l.no_certified
      << ",\"perception_exceptions\":" << l.perception_exceptions
      << ",\"pathwise_failures\":" << l.pathwise_failures << "}";
  } else {
    o << "null";
  }
  o << ",\"start\":[" << json_number(e.start.x()) << "," << json_number(e.start.y()) << "]"
    << ",\"goal\":[" << json_number(e.goal.x()) << "," << json_number(e.goal.y()) << "]"
    << ",\"replay_start_s\":" << json_number(e.replay_start_s) << "}";
  return o.str();
}

/// Inverse of episode_to_json. @throws std::runtime_error on missing fields.
inline EpisodeResult episode_from_json(const JsonValue& v) {
  EpisodeResult e;
  e.scenario = v.at("scenario").as_string();
  e.peds = static_cast<int>(v.at("peds").as_int());
  e.method = v.at("method").as_string();
  e.seed = v.at("seed").as_uint();
  e.shift = v.at("shift").as_bool();
  e.success = v.at("success").as_bool();
  e.timeout = v.at("timeout").as_bool();
  e.collision = v.at("collision").as_bool();
  e.obstacle_collision = v.at("obstacle_collision").as_bool();
  e.planner_error = v.at("planner_error").as_bool();
  auto num = [&](const char* k) {
    const double d = v.at(k).as_double();
    // Infinite minima (no pedestrian ever) are written as null and read back as +inf.
    return std::isnan(d) && (std::string(k).find("min_") == 0)
               ? std::numeric_limits<double>::infinity()
               : d;
  };
  e.time_s = num("time_s");
  e.path_length_m = num("path_length_m");
  e.min_clearance_m = num("min_clearance_m");
  e.min_obstacle_clearance_m = num("min_obstacle_clearance_m");
  e.contact_substeps = v.at("contact_substeps").as_int();
  e.substeps = v.at("substeps").as_int();
  e.steps = v.at("steps").as_int();
  const JsonValue& mc = v.at("mode_counts");
  for (std::size_t i = 0; i < 4 && i < mc.items.size(); ++i)
    e.mode_counts[i] = mc.items[i].as_int();
  e.no_cert_steps = v.at("no_cert_steps").as_int();
  e.exception_steps = v.at("exception_steps").as_int();
  e.cycle_ms_mean = num("cycle_ms_mean");
  e.cycle_ms_p99 = num("cycle_ms_p99");
  e.cycle_ms_max = num("cycle_ms_max");
  e.intimate_substeps = v.at("intimate_substeps").as_int();
  e.personal_substeps = v.at("personal_substeps").as_int();
  e.social_substeps = v.at("social_substeps").as_int();
  for (const JsonValue& x : v.at("cov_judged").items) e.cov_judged.push_back(x.as_int());
  for (const JsonValue& x : v.at("cov_miss").items) e.cov_miss.push_back(x.as_int());
  const JsonValue& l = v.at("ledger");
  if (!l.is_null()) {
    LedgerSummary s;
    s.steps = l.at("steps").as_int();
    s.violation_rate = l.at("violation_rate").as_double();
    s.miss_rate = l.at("miss_rate").as_double();
    s.exception_rate = l.at("exception_rate").as_double();
    s.r_T = l.at("r_T").as_double();
    s.bound = l.at("bound").as_double();
    s.nominal = l.at("nominal").as_int();
    s.contingency = l.at("contingency").as_int();
    s.braking = l.at("braking").as_int();
    s.no_certified = l.at("no_certified").as_int();
    s.perception_exceptions = l.at("perception_exceptions").as_int();
    s.pathwise_failures = l.at("pathwise_failures").as_int();
    e.ledger = s;
  }
  const JsonValue& st = v.at("start");
  const JsonValue& gl = v.at("goal");
  e.start = Vec2(st.items.at(0).as_double(), st.items.at(1).as_double());
  e.goal = Vec2(gl.items.at(0).as_double(), gl.items.at(1).as_double());
  e.replay_start_s = v.at("replay_start_s").as_double();
  return e;
}

/// The whole result document: {"format", "config", "runs", "episodes"}. `config_json` is an
/// already-serialised JSON object (or "null").
inline std::string results_to_json(const std::vector<EpisodeResult>& sorted,
                                   const std::string& config_json) {
  const std::vector<RunSummary> runs = summarize_all(sorted);
  std::string s = "{\"format\":\"coconav-crowdnav-1\",\"config\":" + config_json + ",\n\"runs\":[";
  for (std::size_t i = 0; i < runs.size(); ++i) s += (i ? ",\n" : "\n") + run_to_json(runs[i]);
  s += "],\n\"episodes\":[";
  for (std::size_t i = 0; i < sorted.size(); ++i)
    s += (i ? ",\n" : "\n") + episode_to_json(sorted[i]);
  return s + "]}\n";
}

/// Episode records of a result document.
inline std::vector<EpisodeResult> episodes_from_json(const std::string& text) {
  const JsonValue doc = parse_json(text);
  std::vector<EpisodeResult> eps;
  for (const JsonValue& e : doc.at("episodes").items) eps.push_back(episode_from_json(e));
  return eps;
}

inline std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << text;
  if (!out) throw std::runtime_error(path + ": write failed");
}

/// Merges the episodes of several result documents (shards) into one canonically sorted list.
/// @throws std::runtime_error on unreadable files or duplicated episodes.
inline std::vector<EpisodeResult> merge_result_files(const std::vector<std::string>& paths) {
  std::vector<EpisodeResult> all;
  for (const std::string& p : paths) {
    std::vector<EpisodeResult> eps;
    try {
      eps = episodes_from_json(read_text_file(p));
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(p + ": " + e.what());
    }
    all.insert(all.end(), eps.begin(), eps.end());
  }
  sort_episodes(all);
  return all;
}

/// Runs as CSV (one row per run; the JSON's main fields).
inline std::string runs_to_csv(const std::vector<RunSummary>& runs) {
  std::ostringstream o;
  o << "scenario,peds,method,shift,seed,trials,SR,MD_mean,MD_std,CR,NT_mean,NT_std,PL_mean,"
       "PL_std,NT_all_mean,PL_all_mean,CR_obstacle,timeout_rate,violation_rate,bound,"
       "no_cert_rate,frac_nominal,frac_contingency,frac_braking,N_rate,B_rate,intimate_frac,"
       "cycle_ms_mean,cycle_ms_p99\n";
  auto n = [](double v) { return std::isfinite(v) ? json_number(v) : std::string(); };
  for (const RunSummary& r : runs) {
    o << r.scenario << "," << r.peds << "," << r.method << "," << (r.shift ? 1 : 0) << "," << r.seed
      << "," << r.trials << "," << n(r.SR) << "," << n(r.MD.mean) << "," << n(r.MD.stddev) << ","
      << n(r.CR) << "," << n(r.NT.mean) << "," << n(r.NT.stddev) << "," << n(r.PL.mean) << ","
      << n(r.PL.stddev) << "," << n(r.NT_all.mean) << "," << n(r.PL_all.mean) << ","
      << n(r.CR_obstacle) << "," << n(r.timeout_rate) << "," << n(r.violation_rate) << ","
      << n(r.bound) << "," << n(r.no_cert_rate) << "," << n(r.frac_nominal) << ","
      << n(r.frac_contingency) << "," << n(r.frac_braking) << "," << n(r.N_rate) << ","
      << n(r.B_rate) << "," << n(r.intimate_frac) << "," << n(r.cycle_ms_mean) << ","
      << n(r.cycle_ms_p99) << "\n";
  }
  return o.str();
}

/// File stem of an episode's trace files: `<scenario>_p<peds>_<method>[_shift]_s<seed>`.
inline std::string trace_stem(const EpisodeResult& e) {
  std::string sc = e.scenario;
  std::replace(sc.begin(), sc.end(), ':', '-');
  return sc + "_p" + std::to_string(e.peds) + "_" + e.method + (e.shift ? "_shift" : "") + "_s" +
         std::to_string(e.seed);
}

/// Writes `<dir>/<stem>_steps.csv` (robot, command, mode, q_eff/score/issued per tau),
/// `<stem>_peds.csv` (step,id,x,y,radius), `<stem>_pred.csv` (step,id,tau,x,y) when predictions
/// were recorded, and `<stem>_meta.json` (start, goal, radii, obstacles, outcome).
inline void write_trace_files(const std::string& dir, const EpisodeResult& e) {
  const std::string stem = dir + "/" + trace_stem(e);
  const EpisodeTrace& t = e.trace;
  std::size_t H = 0;
  for (const TraceStep& s : t.steps)
    H = std::max({H, s.q_eff.size(), s.score.size(), s.issued_q_raw.size()});
  std::ostringstream st;
  st << "step,t,x,y,theta,v,omega,v_cmd,omega_cmd,mode,N,B,min_clearance";
  for (std::size_t i = 1; i <= H; ++i) st << ",q" << i;
  for (std::size_t i = 1; i <= H; ++i) st << ",s" << i;
  for (std::size_t i = 1; i <= H; ++i) st << ",iq" << i;
  st << "\n";
  auto at = [](const std::vector<double>& v, std::size_t i) {
    return i < v.size() && std::isfinite(v[i]) ? json_number(v[i]) : std::string();
  };
  for (const TraceStep& s : t.steps) {
    st << s.step << "," << json_number(s.time_s) << "," << json_number(s.robot.x) << ","
       << json_number(s.robot.y) << "," << json_number(s.robot.theta) << ","
       << json_number(s.robot.v) << "," << json_number(s.robot.omega) << "," << json_number(s.v_cmd)
       << "," << json_number(s.omega_cmd) << "," << static_cast<int>(s.mode) << ","
       << (s.no_certified_action ? 1 : 0) << "," << (s.perception_exception ? 1 : 0) << ","
       << (std::isfinite(s.min_clearance_m) ? json_number(s.min_clearance_m) : std::string());
    for (std::size_t i = 0; i < H; ++i) st << "," << at(s.q_eff, i);
    for (std::size_t i = 0; i < H; ++i) st << "," << at(s.score, i);
    for (std::size_t i = 0; i < H; ++i) st << "," << at(s.issued_q_raw, i);
    st << "\n";
  }
  write_text_file(stem + "_steps.csv", st.str());
  std::ostringstream pd;
  pd << "step,id,x,y,radius\n";
  bool any_pred = false;
  for (const TraceStep& s : t.steps) {
    for (const PedestrianObservation& p : s.pedestrians) {
      pd << s.step << "," << p.id << "," << json_number(p.position.x()) << ","
         << json_number(p.position.y()) << "," << json_number(p.radius_m) << "\n";
    }
    any_pred = any_pred || !s.predictions.empty();
  }
  write_text_file(stem + "_peds.csv", pd.str());
  if (any_pred) {
    std::ostringstream pr;
    pr << "step,id,tau,x,y\n";
    for (const TraceStep& s : t.steps) {
      for (const PredictedTrack& p : s.predictions) {
        for (std::size_t i = 0; i < p.positions.size(); ++i) {
          pr << s.step << "," << p.id << "," << (i + 1) << "," << json_number(p.positions[i].x())
             << "," << json_number(p.positions[i].y()) << "\n";
        }
      }
    }
    write_text_file(stem + "_pred.csv", pr.str());
  }
  std::ostringstream m;
  m << "{\"episode\":" << episode_to_json(e)
    << ",\"robot_radius_m\":" << json_number(t.robot_radius_m) << ",\"discs\":[";
  for (std::size_t i = 0; i < t.obstacles.discs.size(); ++i) {
    const DiscObstacle& d = t.obstacles.discs[i];
    m << (i ? "," : "") << "[" << json_number(d.center.x()) << "," << json_number(d.center.y())
      << "," << json_number(d.radius_m) << "]";
  }
  m << "],\"segments\":[";
  for (std::size_t i = 0; i < t.obstacles.segments.size(); ++i) {
    const SegmentObstacle& g = t.obstacles.segments[i];
    m << (i ? "," : "") << "[" << json_number(g.a.x()) << "," << json_number(g.a.y()) << ","
      << json_number(g.b.x()) << "," << json_number(g.b.y()) << "]";
  }
  m << "]}\n";
  write_text_file(stem + "_meta.json", m.str());
}

}  // namespace coconav::eval
