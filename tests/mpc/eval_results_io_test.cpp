// SPDX-License-Identifier: MIT
// Result files (eval/results_io.hpp, nlohmann-json): exact round trip of every serialised field,
// files of the previous hand-written writer, and hostile documents (one InputError each, naming
// the position or the JSON pointer; docs/reliability.md, "Hostile files").

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "coconav/eval/input_error.hpp"
#include "coconav/eval/results_io.hpp"

namespace ev = coconav::eval;

namespace eval_results_io_test {
namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// An episode whose doubles need all 17 digits, with a negative zero, a subnormal and the
/// extremes, and an infinite minimum (written as null, read back as +inf).
ev::EpisodeResult tricky_episode(std::uint64_t seed) {
  ev::EpisodeResult e;
  e.scenario = "replay:zara1";
  e.peds = 0;
  e.method = "coconav";
  e.seed = seed;
  e.success = true;
  e.collision = true;
  e.crowd_contact = true;
  e.time_s = 0.1 + 0.2;  // 0.30000000000000004
  e.path_length_m = 1.0 / 3.0;
  e.min_clearance_m = -0.0;
  e.min_obstacle_clearance_m = std::numeric_limits<double>::infinity();
  e.contact_substeps = 3;
  e.substeps = 4501;
  e.steps = 450;
  e.mode_counts[0] = 400;
  e.mode_counts[1] = 20;
  e.mode_counts[2] = 30;
  e.no_cert_steps = 30;
  e.exception_steps = 7;
  e.cycle_ms_mean = std::numeric_limits<double>::denorm_min();
  e.cycle_ms_p99 = std::numeric_limits<double>::max();
  e.cycle_ms_max = 2.5e-300;
  e.intimate_substeps = 11;
  e.personal_substeps = 12;
  e.social_substeps = 13;
  e.cov_judged = {450, 449, 448};
  e.cov_miss = {45, 0, 1};
  ev::LedgerSummary l;
  l.steps = 450;
  l.violation_rate = 2.0 / 450.0;
  l.miss_rate = 0.1;
  l.exception_rate = 37.0 / 450.0;
  l.r_T = 0.0123456789012345678;
  l.bound = 0.1 + 37.0 / 450.0;
  l.nominal = 400;
  l.contingency = 20;
  l.braking = 30;
  l.no_certified = 30;
  l.perception_exceptions = 7;
  e.ledger = l;
  e.start = coconav::Vec2(-6.123456789012345, 1e-17);
  e.goal = coconav::Vec2(6.0, -123456.78901234567);
  e.replay_start_s = 123.60000000000001;
  return e;
}

void expect_same(const ev::EpisodeResult& a, const ev::EpisodeResult& b) {
  EXPECT_EQ(a.scenario, b.scenario);
  EXPECT_EQ(a.peds, b.peds);
  EXPECT_EQ(a.method, b.method);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.shift, b.shift);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.timeout, b.timeout);
  EXPECT_EQ(a.collision, b.collision);
  EXPECT_EQ(a.obstacle_collision, b.obstacle_collision);
  EXPECT_EQ(a.crowd_contact, b.crowd_contact);
  EXPECT_EQ(a.planner_error, b.planner_error);
  const std::initializer_list<std::pair<double, double>> doubles = {
      {a.time_s, b.time_s},
      {a.path_length_m, b.path_length_m},
      {a.min_clearance_m, b.min_clearance_m},
      {a.min_obstacle_clearance_m, b.min_obstacle_clearance_m},
      {a.cycle_ms_mean, b.cycle_ms_mean},
      {a.cycle_ms_p99, b.cycle_ms_p99},
      {a.cycle_ms_max, b.cycle_ms_max},
      {a.start.x(), b.start.x()},
      {a.start.y(), b.start.y()},
      {a.goal.x(), b.goal.x()},
      {a.goal.y(), b.goal.y()},
      {a.replay_start_s, b.replay_start_s}};
  for (const auto& [x, y] : doubles) EXPECT_TRUE(same_bits(x, y)) << x << " vs " << y;
  EXPECT_EQ(a.contact_substeps, b.contact_substeps);
  EXPECT_EQ(a.substeps, b.substeps);
  EXPECT_EQ(a.steps, b.steps);
  for (int m = 0; m < 4; ++m) EXPECT_EQ(a.mode_counts[m], b.mode_counts[m]);
  EXPECT_EQ(a.no_cert_steps, b.no_cert_steps);
  EXPECT_EQ(a.exception_steps, b.exception_steps);
  EXPECT_EQ(a.intimate_substeps, b.intimate_substeps);
  EXPECT_EQ(a.personal_substeps, b.personal_substeps);
  EXPECT_EQ(a.social_substeps, b.social_substeps);
  EXPECT_EQ(a.cov_judged, b.cov_judged);
  EXPECT_EQ(a.cov_miss, b.cov_miss);
  ASSERT_EQ(a.ledger.has_value(), b.ledger.has_value());
  if (a.ledger) {
    const ev::LedgerSummary &x = *a.ledger, &y = *b.ledger;
    EXPECT_EQ(x.steps, y.steps);
    EXPECT_TRUE(same_bits(x.violation_rate, y.violation_rate));
    EXPECT_TRUE(same_bits(x.miss_rate, y.miss_rate));
    EXPECT_TRUE(same_bits(x.exception_rate, y.exception_rate));
    EXPECT_TRUE(same_bits(x.r_T, y.r_T));
    EXPECT_TRUE(same_bits(x.bound, y.bound));
    EXPECT_EQ(x.nominal, y.nominal);
    EXPECT_EQ(x.contingency, y.contingency);
    EXPECT_EQ(x.braking, y.braking);
    EXPECT_EQ(x.no_certified, y.no_certified);
    EXPECT_EQ(x.perception_exceptions, y.perception_exceptions);
    EXPECT_EQ(x.pathwise_failures, y.pathwise_failures);
  }
}

/// The InputError message of reading `text` as a result document ("" when it reads).
std::string read_error(const std::string& text) {
  try {
    (void)ev::episodes_from_json(text);
  } catch (const ev::InputError& e) {
    return e.what();
  }
  return "";
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

}  // namespace
}  // namespace eval_results_io_test
using eval_results_io_test::expect_same;
using eval_results_io_test::read_error;
using eval_results_io_test::same_bits;
using eval_results_io_test::tricky_episode;
using eval_results_io_test::write_file;

TEST(ResultsIo, NumbersRoundTripBitExact) {
  const std::vector<double> values = {0.1,
                                      1.0 / 3.0,
                                      -2.5e-300,
                                      123456789.0,
                                      -0.0,
                                      std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::max(),
                                      -std::numeric_limits<double>::min(),
                                      0.1 + 0.2};
  for (double v : values) {
    const ev::Json j = ev::Json::parse(ev::json_number(v));
    EXPECT_TRUE(same_bits(j.get<double>(), v)) << ev::json_number(v);
  }
  // Non-finite numbers are null (and read back as NaN).
  EXPECT_EQ(ev::json_number(std::nan("")), "null");
  EXPECT_EQ(ev::json_number(-std::numeric_limits<double>::infinity()), "null");
  EXPECT_EQ(ev::json_string("a\"b\\c\n"), R"("a\"b\\c\n")");
  // A name that is not UTF-8 is written with U+FFFD instead of throwing.
  EXPECT_EQ(ev::json_string("x\xff"), "\"x\xef\xbf\xbd\"");
}

TEST(ResultsIo, EpisodeRoundTripIsBitExactAndTextStable) {
  const std::vector<ev::EpisodeResult> eps = {tricky_episode(7), tricky_episode(8)};
  std::vector<ev::EpisodeResult> plain = eps;
  plain[1].ledger.reset();
  plain[1].cov_judged.clear();
  plain[1].cov_miss.clear();
  plain[1].min_clearance_m = std::numeric_limits<double>::infinity();
  const std::string text = ev::results_to_json(plain, R"({"seed":1})");
  const auto back = ev::episodes_from_json(text);
  ASSERT_EQ(back.size(), 2u);
  expect_same(plain[0], back[0]);
  expect_same(plain[1], back[1]);
  EXPECT_EQ(back[1].min_clearance_m, std::numeric_limits<double>::infinity());
  // Writing what was read gives the same text (the merge of a merge is the merge).
  EXPECT_EQ(ev::results_to_json(back, R"({"seed":1})"), text);
  // The schema: field order as written, one run and one episode per line.
  const ev::Json doc = ev::Json::parse(text);
  EXPECT_EQ(doc.begin().key(), "format");
  EXPECT_EQ(doc["format"], "coconav-crowdnav-1");
  EXPECT_EQ(doc["episodes"][0].begin().key(), "scenario");
  EXPECT_TRUE(doc["episodes"][1]["ledger"].is_null());
  EXPECT_TRUE(doc["episodes"][0]["min_obstacle_clearance_m"].is_null());
  EXPECT_EQ(doc["episodes"][0]["mode_counts"], ev::Json::parse("[400,20,30,0]"));
  EXPECT_EQ(doc["runs"].size(), 1u);
  EXPECT_EQ(doc["runs"][0]["trials"], 2);
  // Newlines after the config, the run, "]," and each episode, and at the end.
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 6);
}

TEST(ResultsIo, ReadsFilesOfThePreviousWriter) {
  // One episode as the hand-written writer printed it: %.17g doubles, integral doubles
  // without a decimal point, null for +inf.
  const std::string old_text =
      R"({"format":"coconav-crowdnav-1","config":null,"runs":[],"episodes":[)"
      R"({"scenario":"opposing","peds":4,"method":"straight","seed":5,"shift":false,)"
      R"("success":true,"timeout":false,"collision":false,"obstacle_collision":false,)"
      R"("planner_error":false,"time_s":26.100000000000001,"path_length_m":15,)"
      R"("min_clearance_m":0.30000000000000004,"min_obstacle_clearance_m":null,)"
      R"("contact_substeps":0,"substeps":2610,"steps":261,"mode_counts":[0,0,0,261],)"
      R"("no_cert_steps":0,"exception_steps":0,"cycle_ms_mean":0.0030000000000000001,)"
      R"("cycle_ms_p99":0.01,"cycle_ms_max":0.02,"intimate_substeps":0,)"
      R"("personal_substeps":0,"social_substeps":2610,"cov_judged":[],"cov_miss":[],)"
      R"("ledger":null,"start":[-6,0],"goal":[6,0],"replay_start_s":0}]})";
  const auto eps = ev::episodes_from_json(old_text);
  ASSERT_EQ(eps.size(), 1u);
  EXPECT_EQ(eps[0].time_s, 26.1);
  EXPECT_EQ(eps[0].path_length_m, 15.0);
  EXPECT_EQ(eps[0].min_clearance_m, 0.1 + 0.2);
  EXPECT_EQ(eps[0].min_obstacle_clearance_m, std::numeric_limits<double>::infinity());
  EXPECT_EQ(eps[0].mode_counts[3], 261);
  EXPECT_EQ(eps[0].start, coconav::Vec2(-6.0, 0.0));
}

TEST(ResultsIo, HostileDocumentsAreOneLineInputErrors) {
  // No runs: every field replaced below is then the episode's.
  const std::string good = "{\"episodes\":[" + ev::episode_to_json(tricky_episode(1)) + "]}";
  ASSERT_EQ(read_error(good), "");
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "line 1, column 1 (byte 1): syntax error while parsing value - unexpected end"},
      {"[1,2]", "at /: expected an object, got array"},
      {"{\"episodes\":{}}", "at /episodes: expected an array, got object"},
      {good.substr(0, good.size() / 2), "syntax error"},
      {"{\"a\":\n  [1, 2,, 3]}", "line 2, column 9 (byte 15): syntax error"},
      {deep, "line 1, column 65 (byte 65): nested deeper than 64 levels"},
      {"{\"episodes\":[1e999]}", "line 1, column 19 (byte 19): number overflow"},
      {"{\"episodes\":[\"\xff\"]}", "ill-formed UTF-8 byte; last read: '\"\\xff'"},
      {"{}", "at /episodes: missing"},
      {replace("\"seed\":1,", "\"seed\":-1,"), "at /episodes/0/seed: expected a non-negative"},
      {replace("\"steps\":450,", "\"steps\":4.5,"),
       "at /episodes/0/steps: expected an integer in [0, 1000000000000], got 4.5"},
      {replace("\"steps\":450,", "\"steps\":9223372036854775807,"),
       "at /episodes/0/steps: expected an integer in [0, 1000000000000]"},
      {replace("\"mode_counts\":[400,20,30,0]", "\"mode_counts\":[400,20,30]"),
       "at /episodes/0/mode_counts: expected 4 counts"},
      {replace("\"cov_miss\":[45,0,1]", "\"cov_miss\":[45,-1,1]"),
       "at /episodes/0/cov_miss/1: expected an integer in [0, 1000000000000], got -1"},
      {replace("\"ledger\":{\"steps\":450", "\"ledger\":{\"step\":450"),
       "at /episodes/0/ledger/steps: missing"},
      {replace("\"time_s\":0.30000000000000004", "\"time_s\":\"0.3\""),
       "at /episodes/0/time_s: expected a number or null, got string"},
      {replace("\"success\":true", "\"success\":1"),
       "at /episodes/0/success: expected true or false, got a number"},
      {replace("\"start\":[", "\"start\":[1,"), "at /episodes/0/start: 3 entries, at most 2"},
  };
  for (const auto& [text, want] : cases) {
    const std::string got = read_error(text);
    EXPECT_NE(got.find(want), std::string::npos)
        << "input " << ev::printable(text, 60) << "\n got: " << got << "\n want: " << want;
    EXPECT_EQ(got.find('\n'), std::string::npos) << got;
  }
  // Limits: a file over max_bytes and over max_values.
  ev::ResultsReadLimits small;
  small.max_bytes = 100;
  EXPECT_THROW((void)ev::episodes_from_json(good, small), ev::InputError);
  small = ev::ResultsReadLimits{};
  small.max_values = 50;
  try {
    (void)ev::episodes_from_json(good, small);
    ADD_FAILURE() << "expected an InputError";
  } catch (const ev::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("more than 50 values"), std::string::npos) << e.what();
  }
}

TEST(ResultsIo, MergeNamesTheFile) {
  const std::string a =
      write_file("results_io_a.json", ev::results_to_json({tricky_episode(1)}, "null"));
  const std::string b =
      write_file("results_io_b.json", ev::results_to_json({tricky_episode(1)}, "null"));
  const std::string bad = write_file("results_io_bad.json", "{\"episodes\":[}");
  auto merge_error = [](const std::vector<std::string>& files) -> std::string {
    try {
      (void)ev::merge_result_files(files);
    } catch (const ev::InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(merge_error({a}), "");
  EXPECT_EQ(merge_error({a, b}), b + ": episode replay:zara1/0/coconav/seed 1 is also in " + a);
  EXPECT_EQ(merge_error({a, bad}).rfind(bad + ": line 1, column 14 (byte 14): syntax error", 0), 0u)
      << merge_error({a, bad});
  EXPECT_EQ(merge_error({a, a + ".missing"}), a + ".missing: cannot open");
  EXPECT_EQ(merge_error({::testing::TempDir()}), ::testing::TempDir() + ": is a directory");
  // At most max_bytes are read, whatever the file claims to be.
  EXPECT_THROW((void)ev::read_input_file("/dev/zero", 1000), ev::InputError);
}
