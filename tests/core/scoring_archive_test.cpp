// SPDX-License-Identifier: MIT
#include "coconav/scoring/forecast_archive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace coconav {
namespace scoring_archive_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

PedestrianObservation ped(TrackId id, double x, double y) {
  PedestrianObservation o;
  o.id = id;
  o.position = Vec2(x, y);
  return o;
}

ArchiveConfig small_config(int h = 2, double radius = kInf) {
  ArchiveConfig c;
  c.horizon = h;
  c.max_tracks = 4;
  c.relevance_radius_m = radius;
  return c;
}

/// Forecast of H steps where track `id` is predicted at (x0 + tau, y) for every tau.
void add_track(Forecast& f, TrackId id, double x0, double y) {
  const int j = f.add(id, 0.25);
  for (int tau = 1; tau <= f.horizon(); ++tau) f.at(j, tau) = Vec2(x0 + tau, y);
}

TEST(ArchiveConfig, ValidateNamesTheField) {
  ArchiveConfig c;
  c.relevance_radius_m = 0.0;
  try {
    ForecastArchive a(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "ArchiveConfig::relevance_radius_m");
  }
  c = ArchiveConfig{};
  c.horizon = 0;
  EXPECT_THROW(c.validate(), ConfigError);
  c = ArchiveConfig{};
  c.max_tracks = 0;
  EXPECT_THROW(c.validate(), ConfigError);
  EXPECT_NO_THROW(ArchiveConfig{}.validate());
}

TEST(ForecastArchive, ScoresEachHorizonAgainstItsOwnForecastAndThreshold) {
  ForecastArchive a(small_config(2));
  EXPECT_EQ(a.horizon(), 2);
  TrackHistory t(TrackHistoryConfig{});
  const Vec2 robot(0, 0);
  const double q0[] = {1.5, 2.5};  // q_1^{1,raw}, q_1^{2,raw} issued at k = 0
  const double q1[] = {1.7, 2.7};

  t.update(0, {ped(1, 0, 0), ped(2, 0, 5)});
  const ArchiveReport& r0 = a.evaluate(0, t, robot);
  EXPECT_FALSE(r0.per_tau[0].issued);  // start-up: nothing issued yet
  EXPECT_FALSE(r0.per_tau[0].available);
  EXPECT_TRUE(std::isnan(r0.per_tau[0].issued_q_raw));
  EXPECT_FALSE(r0.one_step_issued);
  EXPECT_FALSE(r0.perception_exception());
  Forecast f(2, 4);
  add_track(f, 1, 0, 0);  // predicted (1,0), (2,0)
  add_track(f, 2, 0, 5);  // predicted (1,5), (2,5)
  ASSERT_TRUE(a.issue(0, f, q0, robot));

  // k = 1: track 1 at (1, 3) -> d = 3; track 2 at (1, 9) -> d = 4; stacked s = 5.
  t.update(1, {ped(1, 1, 3), ped(2, 1, 9)});
  const ArchiveReport& r1 = a.evaluate(1, t, robot);
  const HorizonScore& h1 = r1.per_tau[0];
  EXPECT_TRUE(h1.available);
  EXPECT_DOUBLE_EQ(h1.score, 5.0);
  EXPECT_DOUBLE_EQ(h1.issued_q_raw, 1.5);
  EXPECT_EQ(h1.matched, 2);
  EXPECT_EQ(h1.missing, 0);
  EXPECT_EQ(a.error_count(1), 2);
  EXPECT_DOUBLE_EQ(a.errors(1)[0], 3.0);
  EXPECT_DOUBLE_EQ(a.errors(1)[1], 4.0);
  EXPECT_FALSE(r1.per_tau[1].issued);  // tau = 2 needs the forecast of k = -1
  EXPECT_FALSE(r1.perception_exception());
  f.clear();
  add_track(f, 1, 1, 3);
  add_track(f, 2, 1, 9);
  ASSERT_TRUE(a.issue(1, f, q1, robot));

  // k = 2: tau = 2 scores the k = 0 forecast (2,0), (2,5) against (2,0), (2,5): s = 0 with
  // q_1^{2,raw} = 2.5. tau = 1 scores the k = 1 forecast (2,3), (2,9): errors 3 and 4, s = 5.
  t.update(2, {ped(1, 2, 0), ped(2, 2, 5)});
  const ArchiveReport& r2 = a.evaluate(2, t, robot);
  EXPECT_DOUBLE_EQ(r2.per_tau[1].score, 0.0);
  EXPECT_TRUE(r2.per_tau[1].available);
  EXPECT_DOUBLE_EQ(r2.per_tau[1].issued_q_raw, 2.5);
  EXPECT_DOUBLE_EQ(r2.per_tau[0].score, 5.0);
  EXPECT_DOUBLE_EQ(r2.per_tau[0].issued_q_raw, 1.7);
  EXPECT_EQ(&a.report(), &r2);
}

TEST(ForecastArchive, MaxScoreOption) {
  ArchiveConfig c = small_config(1);
  c.score = JointScore::kMax;
  ForecastArchive a(c);
  TrackHistory t(TrackHistoryConfig{});
  const double q[] = {1.0};
  t.update(0, {ped(1, 0, 0), ped(2, 0, 5)});
  a.evaluate(0, t, Vec2::Zero());
  Forecast f(1, 4);
  add_track(f, 1, 0, 0);
  add_track(f, 2, 0, 5);
  a.issue(0, f, q, Vec2::Zero());
  t.update(1, {ped(1, 1, 3), ped(2, 1, 9)});  // errors 3, 4 -> max 4
  EXPECT_DOUBLE_EQ(a.evaluate(1, t, Vec2::Zero()).per_tau[0].score, 4.0);
}

TEST(ForecastArchive, ReusedIdNeverMatchesAndCountsTowardB) {
  ForecastArchive a(small_config(2));
  TrackHistory t(TrackHistoryConfig{});
  const double q[] = {1.0, 1.0};
  Forecast f(2, 4);
  t.update(0, {ped(1, 0, 0), ped(2, 0, 5)});
  a.evaluate(0, t, Vec2::Zero());
  add_track(f, 1, 0, 0);
  add_track(f, 2, 0, 5);
  a.issue(0, f, q, Vec2::Zero());
  // k = 1: track 1 vanishes (missing, relevant at infinite radius).
  t.update(1, {ped(2, 1, 5)});
  const ArchiveReport& r1 = a.evaluate(1, t, Vec2::Zero());
  EXPECT_EQ(r1.per_tau[0].matched, 1);
  EXPECT_EQ(r1.per_tau[0].missing, 1);
  EXPECT_EQ(r1.missing_relevant, 1);
  EXPECT_EQ(r1.unforecast_relevant, 0);
  EXPECT_TRUE(r1.perception_exception());
  f.clear();
  add_track(f, 2, 1, 5);
  a.issue(1, f, q, Vec2::Zero());
  // k = 2: id 1 comes back (new segment since 2). tau = 2 (forecast of k = 0 holds id 1): not
  // matched. tau = 1 (forecast of k = 1): id 1 is a birth -> unforecast_relevant = 1.
  t.update(2, {ped(2, 2, 5), ped(1, 2, 0)});
  const ArchiveReport& r2 = a.evaluate(2, t, Vec2::Zero());
  EXPECT_EQ(r2.per_tau[1].matched, 1);
  EXPECT_EQ(r2.per_tau[1].missing, 1);
  EXPECT_EQ(r2.per_tau[0].matched, 1);
  EXPECT_EQ(r2.missing_relevant, 0);
  EXPECT_EQ(r2.unforecast_relevant, 1);
  EXPECT_TRUE(r2.perception_exception());
}

TEST(ForecastArchive, ReuseWithinOneStepIsMissingPlusBirth) {
  // The forecast of k-1 holds id 1, but the track observed at k under id 1 started its segment
  // at k (the tracker skipped step 1 and the id was reused): it must count both as a missing
  // forecast track and as an unforecast birth, and must not be scored.
  ForecastArchive a(small_config(1));
  TrackHistory t(TrackHistoryConfig{});
  const double q[] = {1.0};
  Forecast f(1, 4);
  t.update(0, {ped(1, 0, 0)});
  a.evaluate(0, t, Vec2::Zero());
  add_track(f, 1, 0, 0);
  a.issue(0, f, q, Vec2::Zero());
  // Step 1 is skipped by the tracker (update at 2): the id-1 segment starts at 2, so the
  // forecast of k = 1 (issued below with a stale id 1) must not match it.
  a.evaluate(1, t, Vec2::Zero());  // tracks not updated at 1: nothing observed at 1
  EXPECT_EQ(a.report().missing_relevant, 1);
  a.issue(1, f, q, Vec2::Zero());
  t.update(2, {ped(1, 5, 5)});
  const ArchiveReport& r = a.evaluate(2, t, Vec2::Zero());
  EXPECT_EQ(r.per_tau[0].matched, 0);
  EXPECT_FALSE(r.per_tau[0].available);
  EXPECT_TRUE(r.per_tau[0].issued);
  EXPECT_EQ(r.missing_relevant, 1);
  EXPECT_EQ(r.unforecast_relevant, 1);
}

TEST(ForecastArchive, RelevanceRadiusFiltersB) {
  ForecastArchive a(small_config(1, 3.0));
  TrackHistory t(TrackHistoryConfig{});
  const double q[] = {1.0};
  Forecast f(1, 4);
  t.update(0, {ped(1, 0, 0), ped(2, 10, 0)});
  a.evaluate(0, t, Vec2::Zero());
  add_track(f, 1, 0, 0);   // predicted at (1, 0): 1 m from the robot -> relevant
  add_track(f, 2, 10, 0);  // predicted at (11, 0): far
  a.issue(0, f, q, Vec2::Zero());
  // Both vanish; births at (2, 0) (relevant, 2 m from robot (0,0)) and (0, 50) (far).
  t.update(1, {ped(3, 2, 0), ped(4, 0, 50)});
  const ArchiveReport& r = a.evaluate(1, t, Vec2::Zero());
  EXPECT_EQ(r.missing_relevant, 1);
  EXPECT_EQ(r.unforecast_relevant, 1);
  EXPECT_EQ(r.per_tau[0].missing, 2);
  // A non-finite robot position makes every observed track relevant: both births count.
  ForecastArchive b(small_config(1, 3.0));
  TrackHistory t2(TrackHistoryConfig{});
  t2.update(0, {});
  b.evaluate(0, t2, Vec2::Zero());
  f.clear();
  b.issue(0, f, q, Vec2::Zero());
  t2.update(1, {ped(3, 2, 0), ped(4, 0, 50)});
  EXPECT_EQ(b.evaluate(1, t2, Vec2(std::nan(""), 0.0)).unforecast_relevant, 2);
}

TEST(ForecastArchive, WalkingIntoTheRelevanceRadiusIsNotAnException) {
  // Radius 3 m around the robot at the origin. Track 5 is tracked continuously but was at
  // (4, 0) at step 0, outside the radius, so the forecast over J_0 left it out; at step 1 it is
  // at (2.5, 0), inside. It could not have violated the clearance within one step (radius
  // condition), so it is not a perception exception. Track 6, continuing and inside the radius
  // at step 0 but missing from the forecast, is one (a predictor that dropped a relevant track).
  ForecastArchive a(small_config(1, 3.0));
  TrackHistory t(TrackHistoryConfig{});
  const double q[] = {1.0};
  Forecast f(1, 4);
  t.update(0, {ped(5, 4, 0), ped(6, 1, 0)});
  a.evaluate(0, t, Vec2::Zero());
  a.issue(0, f, q, Vec2::Zero());  // empty forecast: track 5 outside J_0, track 6 dropped
  t.update(1, {ped(5, 2.5, 0), ped(6, 1, 0)});
  const ArchiveReport& r = a.evaluate(1, t, Vec2::Zero());
  EXPECT_EQ(r.unforecast_relevant, 1);  // only track 6
  EXPECT_TRUE(r.perception_exception());
}

TEST(ForecastArchive, EmptyScenesGiveNoScoreAndNoException) {
  ForecastArchive a(small_config(1));
  TrackHistory t(TrackHistoryConfig{});
  const double q[] = {1.0};
  Forecast f(1, 4);
  for (int k = 0; k < 3; ++k) {
    t.update(k, {});
    const ArchiveReport& r = a.evaluate(k, t, Vec2::Zero());
    EXPECT_FALSE(r.per_tau[0].available);
    EXPECT_EQ(r.per_tau[0].matched, 0);
    EXPECT_EQ(r.per_tau[0].issued, k > 0);
    EXPECT_FALSE(r.perception_exception());
    ASSERT_TRUE(a.issue(k, f, q, Vec2::Zero()));
  }
}

TEST(ForecastArchive, SkippedCyclesMakeHorizonsUnavailable) {
  ForecastArchive a(small_config(2));
  TrackHistory t(TrackHistoryConfig{});
  const double q[] = {1.0, 2.0};
  Forecast f(2, 4);
  t.update(0, {ped(1, 0, 0)});
  a.evaluate(0, t, Vec2::Zero());
  add_track(f, 1, 0, 0);
  a.issue(0, f, q, Vec2::Zero());
  // k = 1: no issue (skipped cycle). k = 2: tau 1 needs k = 1 -> not issued; tau 2 scores
  // k = 0: predicted (2, 0), observed (2, 0) -> 0. B is not judged (no one-step forecast).
  t.update(1, {ped(1, 1, 0)});
  a.evaluate(1, t, Vec2::Zero());
  t.update(2, {ped(1, 2, 0), ped(9, 0, 0)});
  const ArchiveReport& r = a.evaluate(2, t, Vec2::Zero());
  EXPECT_FALSE(r.per_tau[0].issued);
  EXPECT_FALSE(r.one_step_issued);
  EXPECT_TRUE(r.per_tau[1].available);
  EXPECT_DOUBLE_EQ(r.per_tau[1].score, 0.0);
  EXPECT_EQ(r.unforecast_relevant, 0);
}

TEST(ForecastArchive, IssueRejectsBadInputAndStoresNothing) {
  ForecastArchive a(small_config(2));
  const double q[] = {1.0, 2.0};
  const double qnan[] = {1.0, std::nan("")};
  const double qinf[] = {kInf, kInf};
  Forecast wrong_h(3, 4);
  EXPECT_FALSE(a.issue(0, wrong_h, q, Vec2::Zero()));
  Forecast too_many(2, 8);
  for (int j = 0; j < 5; ++j) add_track(too_many, j, 0, 0);
  EXPECT_FALSE(a.issue(0, too_many, q, Vec2::Zero()));
  Forecast f(2, 4);
  add_track(f, 1, 0, 0);
  EXPECT_FALSE(a.issue(0, f, nullptr, Vec2::Zero()));
  EXPECT_FALSE(a.issue(0, f, qnan, Vec2::Zero()));
  EXPECT_FALSE(a.issue(0, f, q, Vec2(kInf, 0)));
  Forecast bad(2, 4);
  add_track(bad, 1, 0, 0);
  bad.at(0, 2) = Vec2(std::nan(""), 0);
  EXPECT_FALSE(a.issue(0, bad, q, Vec2::Zero()));
  EXPECT_EQ(a.stored(), 0);
  EXPECT_TRUE(a.issue(0, f, qinf, Vec2::Zero()));  // saturated thresholds are legitimate
  EXPECT_FALSE(a.issue(0, f, q, Vec2::Zero()));    // same k again
  EXPECT_FALSE(a.issue(-1, f, q, Vec2::Zero()));   // going backwards
  EXPECT_EQ(a.stored(), 1);
  TrackHistory t(TrackHistoryConfig{});
  t.update(1, {ped(1, 1, 0)});
  const ArchiveReport& r = a.evaluate(1, t, Vec2::Zero());
  EXPECT_TRUE(std::isinf(r.per_tau[0].issued_q_raw));  // the stored one, not the rejected one
}

TEST(ForecastArchive, EvaluateTimeNotIncreasingIsRejected) {
  ForecastArchive a(small_config(1));
  TrackHistory t(TrackHistoryConfig{});
  const double q[] = {1.0};
  Forecast f(1, 4);
  t.update(0, {ped(1, 0, 0)});
  a.evaluate(0, t, Vec2::Zero());
  add_track(f, 1, 0, 0);
  a.issue(0, f, q, Vec2::Zero());
  t.update(1, {ped(1, 1, 0)});
  EXPECT_TRUE(a.evaluate(1, t, Vec2::Zero()).per_tau[0].available);
  const ArchiveReport& again = a.evaluate(1, t, Vec2::Zero());
  EXPECT_TRUE(again.time_rejected);
  EXPECT_FALSE(again.per_tau[0].available);
  EXPECT_TRUE(a.evaluate(0, t, Vec2::Zero()).time_rejected);
}

TEST(ForecastArchive, MemoryBoundedByHorizon) {
  ArchiveConfig c;  // H = 12
  ForecastArchive a(c);
  EXPECT_EQ(a.slots(), 13);
  TrackHistory t(TrackHistoryConfig{});
  std::vector<double> q(12, 1.0);
  Forecast f(12, 64);
  std::vector<PedestrianObservation> frame(3);
  for (std::int64_t k = 0; k < 10000; ++k) {
    for (int j = 0; j < 3; ++j)
      frame[static_cast<std::size_t>(j)] = ped(j, static_cast<double>(k), j);
    t.update(k, frame);
    const ArchiveReport& r = a.evaluate(k, t, Vec2::Zero());
    if (k >= 12) {
      // Tracks move +1 m per step in x; the forecast says "stay": error tau per track, the
      // stacked score sqrt(3) tau.
      for (int tau = 1; tau <= 12; ++tau)
        ASSERT_NEAR(r.per_tau[static_cast<std::size_t>(tau - 1)].score, std::sqrt(3.0) * tau, 1e-9);
    }
    f.clear();
    for (int j = 0; j < 3; ++j) {
      const int i = f.add(j, 0.25);
      for (int tau = 1; tau <= 12; ++tau) f.at(i, tau) = Vec2(static_cast<double>(k), j);
    }
    ASSERT_TRUE(a.issue(k, f, q.data(), Vec2::Zero()));
  }
  EXPECT_EQ(a.slots(), 13);
  EXPECT_EQ(a.stored(), 13);
}

TEST(ForecastArchive, DominanceOnRandomScenes) {
  // Property: every matched per-pedestrian error is <= the joint score (both kinds).
  for (JointScore kind : {JointScore::kStacked, JointScore::kMax}) {
    ArchiveConfig c;
    c.horizon = 4;
    c.max_tracks = 16;
    c.score = kind;
    ForecastArchive a(c);
    TrackHistoryConfig hc;
    hc.max_tracks = 16;
    TrackHistory t(hc);
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> u(-5.0, 5.0);
    std::bernoulli_distribution present(0.8);
    std::vector<double> q(4, 1.0);
    Forecast f(4, 16);
    std::vector<PedestrianObservation> frame;
    frame.reserve(16);
    int checked = 0;
    for (int k = 0; k < 500; ++k) {
      frame.clear();
      for (int j = 0; j < 16; ++j)
        if (present(rng)) frame.push_back(ped(j, u(rng), u(rng)));
      t.update(k, frame);
      const ArchiveReport& r = a.evaluate(k, t, Vec2::Zero());
      for (int tau = 1; tau <= 4; ++tau) {
        const HorizonScore& h = r.per_tau[static_cast<std::size_t>(tau - 1)];
        ASSERT_EQ(a.error_count(tau), h.matched);
        for (int j = 0; j < h.matched; ++j) {
          ASSERT_LE(a.errors(tau)[j], h.score);
          ++checked;
        }
      }
      f.clear();
      for (int i = 0; i < t.size(); ++i) {
        const int j = f.add(t.id(i), 0.25);
        for (int tau = 1; tau <= 4; ++tau) f.at(j, tau) = Vec2(u(rng), u(rng));
      }
      a.issue(k, f, q.data(), Vec2::Zero());
    }
    EXPECT_GT(checked, 1000);
  }
}

TEST(ForecastArchive, ResetForgetsEverything) {
  ForecastArchive a(small_config(1));
  TrackHistory t(TrackHistoryConfig{});
  const double q[] = {1.0};
  Forecast f(1, 4);
  t.update(5, {ped(1, 0, 0)});
  a.evaluate(5, t, Vec2::Zero());
  add_track(f, 1, 0, 0);
  a.issue(5, f, q, Vec2::Zero());
  a.reset();
  EXPECT_EQ(a.stored(), 0);
  EXPECT_EQ(a.config().horizon, 1);
  EXPECT_TRUE(a.issue(0, f, q, Vec2::Zero()));  // time base forgotten
  EXPECT_FALSE(a.evaluate(0, t, Vec2::Zero()).time_rejected);
}

}  // namespace
}  // namespace scoring_archive_test
}  // namespace coconav
