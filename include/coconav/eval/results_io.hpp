// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Result files of the closed-loop evaluation: per-episode records and per-run aggregates as
/// JSON (exact round trip, so merged shard files aggregate to the same numbers as one run), runs
/// as CSV, and per-episode traces as CSV for scripts/plot_figures.py. JSON is read and written
/// with nlohmann-json (Debian: nlohmann-json3-dev), which this header needs and the library's
/// CMake targets do not carry: link nlohmann_json::nlohmann_json yourself (the evaluation
/// targets do). A hostile result file is an InputError (ResultsReadLimits).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <istream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <streambuf>
#include <string>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "coconav/eval/input_error.hpp"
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

/// The JSON document type of the result files (nlohmann-json): an ordered object keeps the
/// fields in the order written, so files stay readable and diffable.
using Json = nlohmann::ordered_json;

/// Compact text of a JSON value. Strings that are not valid UTF-8 (a file name, say) are
/// written with U+FFFD instead of throwing.
inline std::string json_dump(const Json& v) {
  return v.dump(-1, ' ', false, Json::error_handler_t::replace);
}

/// Exact text for a double: the shortest decimal that reads back to the same double ("null"
/// when not finite; NaN and infinities read back as NaN).
inline std::string json_number(double v) { return json_dump(Json(v)); }

/// JSON string literal with the required escapes.
inline std::string json_string(const std::string& s) { return json_dump(Json(s)); }

/// Limits of the result-file reader (docs/reliability.md, "Hostile files"): a file beyond one
/// of them is an InputError, never a crash or an unbounded allocation. A full Table I run
/// (720 episodes) is under 1 MB, with about 60 000 values nested 4 deep.
struct ResultsReadLimits {
  std::size_t max_bytes = std::size_t{32} << 20;  ///< file size, bytes
  int max_depth = 64;                             ///< nesting of arrays and objects
  /// JSON values per file: bounds the parsed document (330 MB resident for 2^22 empty arrays;
  /// a result file of 32 MiB has about 2 million values).
  std::size_t max_values = std::size_t{1} << 22;
  std::size_t max_episodes = 1000000;  ///< episodes of all merged files together
  std::size_t max_horizon = 1024;      ///< entries of cov_judged / cov_miss
  /// Largest count (steps, sub-steps, ...) of one episode: keeps the per-group sums of
  /// max_episodes episodes below INT64_MAX.
  std::int64_t max_count = 1000000000000;
};

namespace detail {

/// Typed reader of one JSON object of a result file; every error names the JSON pointer of the
/// offending field, e.g. "at /episodes/3/ledger/steps: missing".
class JsonFields {
 public:
  JsonFields(const Json& object, std::string pointer, const ResultsReadLimits& limits)
      : object_(object), pointer_(std::move(pointer)), limits_(limits) {
    if (!object_.is_object()) fail(pointer_, "expected an object, got " + kind(object_));
  }

  [[noreturn]] static void fail(const std::string& pointer, const std::string& what) {
    throw InputError("at " + (pointer.empty() ? std::string("/") : pointer) + ": " + what);
  }
  static std::string kind(const Json& v) { return v.is_number() ? "a number" : v.type_name(); }

  std::string pointer(const std::string& key) const { return pointer_ + "/" + key; }
  const ResultsReadLimits& limits() const noexcept { return limits_; }

  bool has(const char* key) const { return object_.find(key) != object_.end(); }
  /// An array of numbers (null: NaN), at most max_horizon of them.
  std::vector<double> numbers(const char* key) const {
    const Json& a = array(key, limits_.max_horizon);
    std::vector<double> out;
    for (std::size_t i = 0; i < a.size(); ++i)
      out.push_back(number_at(a[i], pointer(key) + "/" + std::to_string(i)));
    return out;
  }
  const Json& get(const char* key) const {
    const auto it = object_.find(key);
    if (it == object_.end()) fail(pointer(key), "missing");
    return *it;
  }
  bool boolean(const char* key) const {
    const Json& v = get(key);
    if (!v.is_boolean()) fail(pointer(key), "expected true or false, got " + kind(v));
    return v.get<bool>();
  }
  std::string string(const char* key) const {
    const Json& v = get(key);
    if (!v.is_string()) fail(pointer(key), "expected a string, got " + kind(v));
    return v.get<std::string>();
  }
  /// A number, or null for a non-finite value (read as NaN).
  double number(const char* key) const { return number_at(get(key), pointer(key)); }
  /// An integer in [lo, hi].
  std::int64_t integer(const char* key, std::int64_t lo, std::int64_t hi) const {
    return integer_at(get(key), pointer(key), lo, hi);
  }
  /// A count of one episode: an integer in [0, max_count].
  std::int64_t count(const char* key) const { return integer(key, 0, limits_.max_count); }
  std::uint64_t unsigned_integer(const char* key) const {
    const Json& v = get(key);
    if (!v.is_number_unsigned())
      fail(pointer(key), "expected a non-negative integer, got " + kind(v));
    return v.get<std::uint64_t>();
  }
  /// An array of at most `max_size` elements.
  const Json& array(const char* key, std::size_t max_size) const {
    const Json& v = get(key);
    if (!v.is_array()) fail(pointer(key), "expected an array, got " + kind(v));
    if (v.size() > max_size) {
      fail(pointer(key),
           std::to_string(v.size()) + " entries, at most " + std::to_string(max_size) + " allowed");
    }
    return v;
  }
  /// An array of counts (at most max_horizon of them).
  std::vector<std::int64_t> counts(const char* key) const {
    const Json& a = array(key, limits_.max_horizon);
    std::vector<std::int64_t> out;
    for (std::size_t i = 0; i < a.size(); ++i)
      out.push_back(integer_at(a[i], pointer(key) + "/" + std::to_string(i), 0, limits_.max_count));
    return out;
  }
  /// An array of exactly two numbers (null: NaN).
  Vec2 point(const char* key) const {
    const Json& a = array(key, 2);
    if (a.size() != 2) fail(pointer(key), "expected [x, y]");
    return Vec2(number_at(a[0], pointer(key) + "/0"), number_at(a[1], pointer(key) + "/1"));
  }

  static double number_at(const Json& v, const std::string& pointer) {
    if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
    if (!v.is_number()) fail(pointer, "expected a number or null, got " + kind(v));
    return v.get<double>();
  }
  static std::int64_t integer_at(const Json& v, const std::string& pointer, std::int64_t lo,
                                 std::int64_t hi) {
    bool ok = false;
    std::int64_t x = 0;
    if (v.is_number_unsigned()) {
      const auto u = v.get<std::uint64_t>();
      ok = u <= static_cast<std::uint64_t>(hi);
      x = static_cast<std::int64_t>(u);
    } else if (v.is_number_integer()) {
      x = v.get<std::int64_t>();
      ok = x <= hi;
    }
    if (!ok || x < lo) {
      fail(pointer, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                        "], got " + (v.is_number() ? printable(json_dump(v)) : kind(v)));
    }
    return x;
  }

 private:
  const Json& object_;
  std::string pointer_;
  const ResultsReadLimits& limits_;
};

/// Read-only stream buffer over a string, whose position is the parser's byte offset.
class ViewBuffer : public std::streambuf {
 public:
  explicit ViewBuffer(const std::string& text) {
    char* b = const_cast<char*>(text.data());  // never written: no put area, no putback
    setg(b, b, b + text.size());
  }
  std::size_t consumed() const noexcept { return static_cast<std::size_t>(gptr() - eback()); }
};

/// "line L, column C (byte B)" of the 1-based byte offset `byte` of `text`.
inline std::string text_position(const std::string& text, std::size_t byte) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i + 1 < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column) + " (byte " +
         std::to_string(byte) + ")";
}

/// nlohmann's message without its "[json.exception.x.n] " prefix and "parse error at line L,
/// column C: " (the caller names the position itself).
inline std::string json_error_text(const std::string& what) {
  std::string s = what;
  const auto bracket = s.find("] ");
  if (s.rfind("[json.exception.", 0) == 0 && bracket != std::string::npos) s.erase(0, bracket + 2);
  if (s.rfind("parse error", 0) == 0) {
    const auto colon = s.find(": ");
    if (colon != std::string::npos) s.erase(0, colon + 2);
  }
  return printable(s, 200);
}

}  // namespace detail

/// Parses a result document with the limits of `limits`.
/// @throws InputError `"<line, column (byte)>: <what>"` on malformed JSON or a limit exceeded.
inline Json parse_results_json(const std::string& text,
                               const ResultsReadLimits& limits = ResultsReadLimits{}) {
  if (text.size() > limits.max_bytes) {
    throw InputError(std::to_string(text.size()) + " bytes, at most " +
                     std::to_string(limits.max_bytes) + " allowed");
  }
  detail::ViewBuffer buffer(text);
  std::istream in(&buffer);
  std::size_t values = 0;
  const Json::parser_callback_t limit = [&](int depth, Json::parse_event_t event, Json&) {
    using E = Json::parse_event_t;
    if (event == E::object_start || event == E::array_start) {
      if (depth >= limits.max_depth) {
        throw InputError(detail::text_position(text, buffer.consumed()) + ": nested deeper than " +
                         std::to_string(limits.max_depth) + " levels");
      }
    }
    if (event == E::object_start || event == E::array_start || event == E::value) {
      if (++values > limits.max_values) {
        throw InputError(detail::text_position(text, buffer.consumed()) + ": more than " +
                         std::to_string(limits.max_values) + " values");
      }
    }
    return true;
  };
  try {
    return Json::parse(in, limit);
  } catch (const Json::parse_error& e) {
    throw InputError(detail::text_position(text, e.byte) + ": " +
                     detail::json_error_text(e.what()));
  } catch (const Json::exception& e) {  // e.g. a number that overflows a double
    throw InputError(detail::text_position(text, buffer.consumed()) + ": " +
                     detail::json_error_text(e.what()));
  }
}

/// One run aggregate as a JSON object (the fields of the app's "runs" array).
inline Json run_to_json_value(const RunSummary& r) {
  Json o;
  o["scenario"] = r.scenario;
  o["peds"] = r.peds;
  o["method"] = r.method;
  o["shift"] = r.shift;
  o["seed"] = r.seed;
  o["trials"] = r.trials;
  o["SR"] = r.SR;
  o["MD_mean"] = r.MD.mean;
  o["MD_std"] = r.MD.stddev;
  o["MD_min"] = r.min_MD;
  o["CR"] = r.CR;
  o["CR_active"] = r.CR_active;
  o["CR_passive"] = r.CR_passive;
  o["NT_mean"] = r.NT.mean;
  o["NT_std"] = r.NT.stddev;
  o["PL_mean"] = r.PL.mean;
  o["PL_std"] = r.PL.stddev;
  o["NT_all_mean"] = r.NT_all.mean;
  o["NT_all_std"] = r.NT_all.stddev;
  o["PL_all_mean"] = r.PL_all.mean;
  o["PL_all_std"] = r.PL_all.stddev;
  o["CR_obstacle"] = r.CR_obstacle;
  o["CR_crowd"] = r.CR_crowd;
  o["timeout_rate"] = r.timeout_rate;
  o["planner_errors"] = r.planner_errors;
  o["violation_rate"] = r.violation_rate;
  o["violation_rate_max"] = r.violation_rate_max;
  o["bound"] = r.bound;
  o["no_cert_rate"] = r.no_cert_rate;
  o["bound_exceeded_episodes"] = r.bound_exceeded_episodes;
  o["ledger_episodes"] = r.ledger_episodes;
  o["frac_nominal"] = r.frac_nominal;
  o["frac_contingency"] = r.frac_contingency;
  o["frac_braking"] = r.frac_braking;
  o["frac_other"] = r.frac_other;
  o["N_rate"] = r.N_rate;
  o["B_rate"] = r.B_rate;
  o["intimate_frac"] = r.intimate_frac;
  o["personal_frac"] = r.personal_frac;
  o["social_frac"] = r.social_frac;
  o["coverage"] = r.coverage;  // NaN entries are written as null
  o["cov_judged"] = r.cov_judged;
  o["stat_taus"] = r.stat_taus;
  o["q_eff_median"] = r.q_eff_median;
  o["q_eff_p90"] = r.q_eff_p90;
  o["err_median"] = r.err_median;
  o["err_p90"] = r.err_p90;
  o["cycle_ms_mean"] = r.cycle_ms_mean;
  o["cycle_ms_p99"] = r.cycle_ms_p99;
  o["cycle_ms_p99_max"] = r.cycle_ms_p99_max;
  return o;
}

inline std::string run_to_json(const RunSummary& r) { return json_dump(run_to_json_value(r)); }

/// One episode record as a JSON object (every field of EpisodeResult except the trace).
inline Json episode_to_json_value(const EpisodeResult& e) {
  Json o;
  o["scenario"] = e.scenario;
  o["peds"] = e.peds;
  o["method"] = e.method;
  o["seed"] = e.seed;
  o["shift"] = e.shift;
  o["success"] = e.success;
  o["timeout"] = e.timeout;
  o["collision"] = e.collision;
  o["collision_active"] = e.collision_active;
  o["first_contact_speed_mps"] = e.first_contact_speed_mps;  // NaN (no contact): null
  o["obstacle_collision"] = e.obstacle_collision;
  o["crowd_contact"] = e.crowd_contact;
  o["planner_error"] = e.planner_error;
  o["time_s"] = e.time_s;
  o["path_length_m"] = e.path_length_m;
  o["min_clearance_m"] = e.min_clearance_m;  // +inf (no pedestrian ever) is written as null
  o["min_obstacle_clearance_m"] = e.min_obstacle_clearance_m;
  o["contact_substeps"] = e.contact_substeps;
  o["substeps"] = e.substeps;
  o["steps"] = e.steps;
  o["mode_counts"] = {e.mode_counts[0], e.mode_counts[1], e.mode_counts[2], e.mode_counts[3]};
  o["no_cert_steps"] = e.no_cert_steps;
  o["exception_steps"] = e.exception_steps;
  o["cycle_ms_mean"] = e.cycle_ms_mean;
  o["cycle_ms_p99"] = e.cycle_ms_p99;
  o["cycle_ms_max"] = e.cycle_ms_max;
  o["intimate_substeps"] = e.intimate_substeps;
  o["personal_substeps"] = e.personal_substeps;
  o["social_substeps"] = e.social_substeps;
  o["cov_judged"] = e.cov_judged;
  o["cov_miss"] = e.cov_miss;
  o["stat_taus"] = e.stat_taus;
  o["q_eff_median"] = e.q_eff_median;  // +inf (saturated radii) and NaN are written as null
  o["q_eff_p90"] = e.q_eff_p90;
  o["err_median"] = e.err_median;
  o["err_p90"] = e.err_p90;
  if (e.ledger) {
    const LedgerSummary& l = *e.ledger;
    Json s;
    s["steps"] = l.steps;
    s["violation_rate"] = l.violation_rate;
    s["miss_rate"] = l.miss_rate;
    s["exception_rate"] = l.exception_rate;
    s["r_T"] = l.r_T;
    s["bound"] = l.bound;
    s["nominal"] = l.nominal;
    s["contingency"] = l.contingency;
    s["braking"] = l.braking;
    s["no_certified"] = l.no_certified;
    s["perception_exceptions"] = l.perception_exceptions;
    s["pathwise_failures"] = l.pathwise_failures;
    o["ledger"] = std::move(s);
  } else {
    o["ledger"] = nullptr;
  }
  o["start"] = {e.start.x(), e.start.y()};
  o["goal"] = {e.goal.x(), e.goal.y()};
  o["replay_start_s"] = e.replay_start_s;
  return o;
}

inline std::string episode_to_json(const EpisodeResult& e) {
  return json_dump(episode_to_json_value(e));
}

/// Inverse of episode_to_json_value. `pointer` locates `v` in its document (for messages).
/// @throws InputError naming the JSON pointer of a missing or ill-typed field, or a count
/// beyond `limits`.
inline EpisodeResult episode_from_json(const Json& v, const std::string& pointer = "",
                                       const ResultsReadLimits& limits = ResultsReadLimits{}) {
  const detail::JsonFields f(v, pointer, limits);
  EpisodeResult e;
  e.scenario = f.string("scenario");
  e.peds = static_cast<int>(f.integer("peds", 0, std::numeric_limits<int>::max()));
  e.method = f.string("method");
  e.seed = f.unsigned_integer("seed");
  e.shift = f.boolean("shift");
  e.success = f.boolean("success");
  e.timeout = f.boolean("timeout");
  e.collision = f.boolean("collision");
  // Fields added after the first release of the schema are optional when reading.
  if (f.has("collision_active")) e.collision_active = f.boolean("collision_active");
  if (f.has("first_contact_speed_mps"))
    e.first_contact_speed_mps = f.number("first_contact_speed_mps");
  e.obstacle_collision = f.boolean("obstacle_collision");
  if (f.has("crowd_contact")) e.crowd_contact = f.boolean("crowd_contact");
  e.planner_error = f.boolean("planner_error");
  // Infinite minima (no pedestrian or obstacle ever) are written as null and read back as +inf.
  auto minimum = [&](const char* k) {
    const double d = f.number(k);
    return std::isnan(d) ? std::numeric_limits<double>::infinity() : d;
  };
  e.time_s = f.number("time_s");
  e.path_length_m = f.number("path_length_m");
  e.min_clearance_m = minimum("min_clearance_m");
  e.min_obstacle_clearance_m = minimum("min_obstacle_clearance_m");
  e.contact_substeps = f.count("contact_substeps");
  e.substeps = f.count("substeps");
  e.steps = f.count("steps");
  const Json& mc = f.array("mode_counts", 4);
  if (mc.size() != 4) detail::JsonFields::fail(f.pointer("mode_counts"), "expected 4 counts");
  for (std::size_t i = 0; i < 4; ++i) {
    e.mode_counts[i] = detail::JsonFields::integer_at(
        mc[i], f.pointer("mode_counts") + "/" + std::to_string(i), 0, limits.max_count);
  }
  e.no_cert_steps = f.count("no_cert_steps");
  e.exception_steps = f.count("exception_steps");
  e.cycle_ms_mean = f.number("cycle_ms_mean");
  e.cycle_ms_p99 = f.number("cycle_ms_p99");
  e.cycle_ms_max = f.number("cycle_ms_max");
  e.intimate_substeps = f.count("intimate_substeps");
  e.personal_substeps = f.count("personal_substeps");
  e.social_substeps = f.count("social_substeps");
  e.cov_judged = f.counts("cov_judged");
  e.cov_miss = f.counts("cov_miss");
  if (f.has("stat_taus")) {
    for (const std::int64_t t : f.counts("stat_taus")) e.stat_taus.push_back(static_cast<int>(t));
    e.q_eff_median = f.numbers("q_eff_median");
    e.q_eff_p90 = f.numbers("q_eff_p90");
    e.err_median = f.numbers("err_median");
    e.err_p90 = f.numbers("err_p90");
  }
  if (!f.get("ledger").is_null()) {
    const detail::JsonFields l(f.get("ledger"), f.pointer("ledger"), limits);
    LedgerSummary s;
    s.steps = l.count("steps");
    s.violation_rate = l.number("violation_rate");
    s.miss_rate = l.number("miss_rate");
    s.exception_rate = l.number("exception_rate");
    s.r_T = l.number("r_T");
    s.bound = l.number("bound");
    s.nominal = l.count("nominal");
    s.contingency = l.count("contingency");
    s.braking = l.count("braking");
    s.no_certified = l.count("no_certified");
    s.perception_exceptions = l.count("perception_exceptions");
    s.pathwise_failures = l.count("pathwise_failures");
    e.ledger = s;
  }
  e.start = f.point("start");
  e.goal = f.point("goal");
  e.replay_start_s = f.number("replay_start_s");
  return e;
}

/// The whole result document: {"format", "config", "runs", "episodes"}, one run or episode per
/// line. `config_json` is an already-serialised JSON value (or "null").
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
/// @throws InputError `"<position or JSON pointer>: <what>"` (parse_results_json,
/// episode_from_json), also for more than limits.max_episodes episodes.
inline std::vector<EpisodeResult> episodes_from_json(
    const std::string& text, const ResultsReadLimits& limits = ResultsReadLimits{}) {
  const Json doc = parse_results_json(text, limits);
  const detail::JsonFields top(doc, "", limits);
  const Json& list = top.array("episodes", limits.max_episodes);
  std::vector<EpisodeResult> eps;
  eps.reserve(list.size());
  for (std::size_t i = 0; i < list.size(); ++i)
    eps.push_back(episode_from_json(list[i], "/episodes/" + std::to_string(i), limits));
  return eps;
}

inline std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Reads an input file of at most `max_bytes` bytes (never more is read, whatever the file:
/// a FIFO or /dev/zero included). @throws InputError `"<path>: ..."` when it cannot be opened or
/// read, is a directory, or is larger.
inline std::string read_input_file(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open");
  std::string text;
  char chunk[1 << 16];
  while (in) {
    in.read(chunk, sizeof chunk);
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes)
      throw InputError(path + ": larger than " + std::to_string(max_bytes) + " bytes");
  }
  if (in.bad()) throw InputError(path + ": read error");
  return text;
}

inline void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << text;
  if (!out) throw std::runtime_error(path + ": write failed");
}

/// Merges the episodes of several result documents (shards) into one canonically sorted list.
/// @throws InputError `"<file>: <position or JSON pointer>: <what>"` on an unreadable or
/// malformed file, too many episodes, or an episode present twice (both files named).
inline std::vector<EpisodeResult> merge_result_files(
    const std::vector<std::string>& paths, const ResultsReadLimits& limits = ResultsReadLimits{}) {
  std::vector<EpisodeResult> all;
  std::vector<std::size_t> source;  // index into paths, per episode
  for (std::size_t f = 0; f < paths.size(); ++f) {
    const std::string& p = paths[f];
    std::vector<EpisodeResult> eps;
    try {
      eps = episodes_from_json(read_input_file(p, limits.max_bytes), limits);
    } catch (const InputError& e) {
      const std::string what = e.what();
      std::string prefixed = p;
      prefixed += ": ";
      if (what.rfind(prefixed, 0) == 0) throw InputError(what);
      prefixed += what;
      throw InputError(prefixed);
    }
    if (all.size() + eps.size() > limits.max_episodes) {
      throw InputError(p + ": more than " + std::to_string(limits.max_episodes) +
                       " episodes in the merged files");
    }
    all.insert(all.end(), eps.begin(), eps.end());
    source.insert(source.end(), eps.size(), f);
  }
  std::vector<std::size_t> order(all.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return episode_less(all[a], all[b]) || (!episode_less(all[b], all[a]) && a < b);
  });
  for (std::size_t i = 1; i < order.size(); ++i) {
    const EpisodeResult& a = all[order[i - 1]];
    const EpisodeResult& b = all[order[i]];
    if (same_group(a, b) && a.seed == b.seed) {
      throw InputError(paths[source[order[i]]] + ": episode " + printable(b.scenario) + "/" +
                       std::to_string(b.peds) + "/" + printable(b.method) + "/seed " +
                       std::to_string(b.seed) + " is also in " + paths[source[order[i - 1]]]);
    }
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
       "cycle_ms_mean,cycle_ms_p99,CR_active,CR_passive,q_eff_median_tau1,q_eff_median_tauH\n";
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
      << n(r.cycle_ms_p99) << "," << n(r.CR_active) << "," << n(r.CR_passive) << ","
      << n(r.q_eff_median.empty() ? std::nan("") : r.q_eff_median.front()) << ","
      << n(r.q_eff_median.empty() ? std::nan("") : r.q_eff_median.back()) << "\n";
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
