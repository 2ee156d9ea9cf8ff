// SPDX-License-Identifier: MIT
#include "coconav/core/track_history.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace coconav {
namespace track_history_test {
namespace {

PedestrianObservation ped(TrackId id, double x, double y, double r = 0.25) {
  PedestrianObservation o;
  o.id = id;
  o.position = Vec2(x, y);
  o.radius_m = r;
  return o;
}

TrackHistory make(int L = 3, int cap = 4) {
  TrackHistoryConfig c;
  c.history_length = L;
  c.max_tracks = cap;
  return TrackHistory(c);
}

TEST(TrackHistoryConfig, ValidateNamesTheField) {
  TrackHistoryConfig c;
  c.history_length = 0;
  try {
    c.validate();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "TrackHistoryConfig::history_length");
  }
  c = TrackHistoryConfig{};
  c.max_tracks = 0;
  EXPECT_THROW(TrackHistory{c}, ConfigError);
  EXPECT_NO_THROW(TrackHistoryConfig{}.validate());
}

TEST(TrackHistory, StoresNewestFirstAndCapsLength) {
  TrackHistory t = make(3, 4);
  EXPECT_FALSE(t.has_step());
  EXPECT_EQ(t.last_step(), std::numeric_limits<std::int64_t>::min());
  // Track 7 at x = 0, 1, 2, 3 over steps 10..13; L = 3 keeps x = 3, 2, 1 (newest first).
  for (int k = 0; k < 4; ++k) {
    const auto s = t.update(10 + k, {ped(7, k, 0.0, 0.3)});
    EXPECT_EQ(s.accepted, 1);
    EXPECT_TRUE(s.clean());
  }
  ASSERT_EQ(t.size(), 1);
  EXPECT_FALSE(t.empty());
  EXPECT_EQ(t.id(0), 7);
  EXPECT_DOUBLE_EQ(t.radius(0), 0.3);
  EXPECT_EQ(t.length(0), 3);
  EXPECT_DOUBLE_EQ(t.position(0, 0).x(), 3.0);
  EXPECT_DOUBLE_EQ(t.position(0, 1).x(), 2.0);
  EXPECT_DOUBLE_EQ(t.position(0, 2).x(), 1.0);
  EXPECT_EQ(t.since(0), 10);
  EXPECT_EQ(t.last_step(), 13);
  EXPECT_EQ(t.find(7), 0);
  EXPECT_EQ(t.find(8), -1);
}

TEST(TrackHistory, BirthsDeathsAndIdReuseStartNewSegments) {
  TrackHistory t = make(4, 4);
  t.update(0, {ped(1, 0, 0), ped(2, 5, 5)});
  t.update(1, {ped(1, 1, 0), ped(2, 5, 6)});
  // Step 2: track 2 absent -> ends; track 3 is born.
  t.update(2, {ped(3, 9, 9), ped(1, 2, 0)});
  ASSERT_EQ(t.size(), 2);
  EXPECT_EQ(t.find(2), -1);
  EXPECT_EQ(t.id(0), 3);  // index order follows the frame's order
  EXPECT_EQ(t.since(0), 2);
  EXPECT_EQ(t.since(t.find(1)), 0);
  EXPECT_EQ(t.length(t.find(1)), 3);
  // Step 3: id 2 reappears: a new segment, history restarted, since = 3.
  t.update(3, {ped(1, 3, 0), ped(2, -1, -1)});
  const int i2 = t.find(2);
  ASSERT_GE(i2, 0);
  EXPECT_EQ(t.since(i2), 3);
  EXPECT_EQ(t.length(i2), 1);
  EXPECT_DOUBLE_EQ(t.position(i2, 0).x(), -1.0);
  EXPECT_EQ(t.find(3), -1);  // 3 ended at step 3
}

TEST(TrackHistory, GapInStepsEndsEveryTrack) {
  TrackHistory t = make();
  t.update(0, {ped(1, 0, 0)});
  t.update(1, {ped(1, 1, 0)});
  // Step 2 was never reported: the track was not observed there, so step 3 starts over.
  t.update(3, {ped(1, 3, 0)});
  EXPECT_EQ(t.since(0), 3);
  EXPECT_EQ(t.length(0), 1);
}

TEST(TrackHistory, RejectsNonFiniteAndNegativeRadius) {
  TrackHistory t = make();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto s = t.update(
      0, {ped(1, nan, 0), ped(2, 0, inf), ped(3, 0, 0, nan), ped(4, 0, 0, -0.1), ped(5, 1, 1)});
  EXPECT_EQ(s.rejected_non_finite, 4);
  EXPECT_EQ(s.accepted, 1);
  EXPECT_FALSE(s.clean());
  ASSERT_EQ(t.size(), 1);
  EXPECT_EQ(t.id(0), 5);
}

TEST(TrackHistory, DuplicatesKeepTheFirstValidObservation) {
  TrackHistory t = make();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // New id 1: first valid is (1, 1); the NaN one does not count as the first.
  auto s = t.update(0, {ped(1, nan, 0), ped(1, 1, 1), ped(1, 2, 2), ped(2, 0, 0)});
  EXPECT_EQ(s.rejected_non_finite, 1);
  EXPECT_EQ(s.rejected_duplicate, 1);
  EXPECT_EQ(s.accepted, 2);
  EXPECT_DOUBLE_EQ(t.position(t.find(1), 0).x(), 1.0);
  // Continuing id 2 duplicated: first kept, second counted.
  s = t.update(1, {ped(2, 5, 0), ped(2, 6, 0), ped(1, 1, 2)});
  EXPECT_EQ(s.rejected_duplicate, 1);
  EXPECT_EQ(s.accepted, 2);
  EXPECT_DOUBLE_EQ(t.position(t.find(2), 0).x(), 5.0);
  EXPECT_EQ(t.length(t.find(2)), 2);
}

TEST(TrackHistory, TimeNotIncreasingChangesNothing) {
  TrackHistory t = make();
  t.update(5, {ped(1, 0, 0)});
  auto s = t.update(5, {ped(1, 9, 9), ped(2, 1, 1)});  // repeated step
  EXPECT_TRUE(s.time_rejected);
  EXPECT_EQ(s.accepted, 0);
  EXPECT_FALSE(s.clean());
  s = t.update(4, {ped(2, 1, 1)});  // going backwards
  EXPECT_TRUE(s.time_rejected);
  EXPECT_EQ(t.size(), 1);
  EXPECT_EQ(t.last_step(), 5);
  EXPECT_DOUBLE_EQ(t.position(0, 0).x(), 0.0);
  // Time resumes: step 6 continues the segment of step 5.
  s = t.update(6, {ped(1, 1, 0)});
  EXPECT_FALSE(s.time_rejected);
  EXPECT_EQ(t.since(0), 5);
  EXPECT_EQ(t.length(0), 2);
}

TEST(TrackHistory, EmptyFramesEndEverything) {
  TrackHistory t = make();
  t.update(0, {ped(1, 0, 0)});
  const auto s = t.update(1, {});
  EXPECT_TRUE(s.clean());
  EXPECT_EQ(s.accepted, 0);
  EXPECT_TRUE(t.empty());
  EXPECT_EQ(t.last_step(), 1);
}

TEST(TrackHistory, OverflowKeepsContinuingTracksFirst) {
  TrackHistory t = make(3, 2);
  t.update(0, {ped(1, 0, 0), ped(2, 0, 0)});
  // Step 1: two new ids listed before the continuing ones: 1 and 2 keep their places, 3 and 4
  // overflow (2 of them), a duplicate of overflowed 3 also counts as overflow.
  const auto s =
      t.update(1, {ped(3, 0, 0), ped(4, 0, 0), ped(1, 1, 0), ped(2, 1, 0), ped(3, 0, 0)});
  EXPECT_EQ(s.accepted, 2);
  EXPECT_EQ(s.rejected_overflow, 3);
  EXPECT_EQ(s.rejected_duplicate, 0);
  EXPECT_EQ(t.size(), 2);
  EXPECT_EQ(t.since(t.find(1)), 0);
  EXPECT_EQ(t.find(3), -1);
}

TEST(TrackHistory, FiveHundredPedestriansWithCapacity64) {
  TrackHistory t = make(8, 64);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  std::vector<PedestrianObservation> frame(500);
  for (int k = 0; k < 50; ++k) {
    for (int j = 0; j < 500; ++j) frame[static_cast<std::size_t>(j)] = ped(j, u(rng), u(rng));
    const auto s = t.update(k, frame);
    // Every step: 64 accepted (ids 0..63, continuing after step 0), 436 overflow.
    EXPECT_EQ(s.accepted, 64);
    EXPECT_EQ(s.rejected_overflow, 436);
    ASSERT_EQ(t.size(), 64);
  }
  EXPECT_EQ(t.since(t.find(0)), 0);
  EXPECT_EQ(t.length(t.find(63)), 8);
  EXPECT_EQ(t.find(64), -1);
}

TEST(TrackHistory, RandomChurnKeepsInvariants) {
  // Property: with random births, deaths and reuse, every stored track was observed at the
  // last step at the reported newest position, and length <= min(L, k - since + 1).
  TrackHistory t = make(5, 16);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> id(0, 30);
  std::uniform_int_distribution<int> count(0, 24);
  std::vector<PedestrianObservation> frame;
  frame.reserve(24);
  for (int k = 0; k < 2000; ++k) {
    frame.clear();
    const int n = count(rng);
    for (int j = 0; j < n; ++j) frame.push_back(ped(id(rng), k, j));
    const auto s = t.update(k, frame);
    EXPECT_EQ(s.accepted + s.rejected_duplicate + s.rejected_overflow + s.rejected_non_finite, n);
    ASSERT_LE(t.size(), 16);
    for (int i = 0; i < t.size(); ++i) {
      EXPECT_DOUBLE_EQ(t.position(i, 0).x(), static_cast<double>(k));
      EXPECT_LE(t.length(i), 5);
      EXPECT_LE(t.length(i), k - t.since(i) + 1);
      EXPECT_EQ(t.find(t.id(i)), i);
    }
  }
}

TEST(TrackHistory, ResetForgetsTimeBase) {
  TrackHistory t = make();
  t.update(10, {ped(1, 0, 0)});
  t.reset();
  EXPECT_TRUE(t.empty());
  EXPECT_FALSE(t.has_step());
  EXPECT_FALSE(t.update(3, {ped(1, 0, 0)}).time_rejected);  // earlier k accepted after reset
  EXPECT_EQ(t.since(0), 3);
  EXPECT_EQ(t.config().history_length, 3);
}

}  // namespace
}  // namespace track_history_test
}  // namespace coconav
