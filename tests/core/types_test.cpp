// SPDX-License-Identifier: MIT
#include "coconav/core/types.hpp"

#include <gtest/gtest.h>

#include "coconav/version.hpp"

namespace coconav {
namespace types_test {
namespace {

TEST(Forecast, AddFindAndCapacity) {
  Forecast f(3, 2);
  EXPECT_EQ(f.add(7, 0.25), 0);
  EXPECT_EQ(f.add(9, 0.3), 1);
  EXPECT_EQ(f.add(11, 0.3), -1);  // full: refuses, never grows
  f.at(1, 3) = Vec2(1.0, 2.0);
  EXPECT_EQ(f.find(9), 1);
  EXPECT_EQ(f.find(8), -1);
  EXPECT_DOUBLE_EQ(f.at(1, 3).y(), 2.0);
  f.clear();
  EXPECT_EQ(f.size(), 0);
}

TEST(Forecast, RejectsBadSizesNamingTheField) {
  try {
    Forecast f(0, 4);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "Forecast::horizon");
  }
}

TEST(Geometry, ClearanceAndSegmentDistance) {
  // |(3,4)| = 5, minus radii 0.35 + 0.25 = 4.4.
  EXPECT_DOUBLE_EQ(clearance(Vec2(3, 4), Vec2(0, 0), 0.35, 0.25), 4.4);
  // Point above the middle of a horizontal unit segment: distance is the height.
  EXPECT_DOUBLE_EQ(distance_to_segment(Vec2(0.5, 2.0), Vec2(0, 0), Vec2(1, 0)), 2.0);
  // Beyond the end: distance to the endpoint (3-4-5 triangle from (1,0)).
  EXPECT_DOUBLE_EQ(distance_to_segment(Vec2(4.0, 4.0), Vec2(0, 0), Vec2(1, 0)), 5.0);
}

TEST(Version, MatchesMacros) {
  EXPECT_EQ(kVersion.major, COCONAV_VERSION_MAJOR);
  EXPECT_STREQ(COCONAV_VERSION_STRING, "0.1.0");
}

}  // namespace
}  // namespace types_test
}  // namespace coconav
