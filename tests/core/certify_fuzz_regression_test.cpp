// SPDX-License-Identifier: MIT
// Regressions found by fuzz/fuzz_certifier: residuals that are not a number after an overflow
// must count against certification (as -inf), in certify() as in is_certified().
#include <gtest/gtest.h>

#include <limits>

#include "coconav/certify/certifier.hpp"

namespace coconav {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Rollout still_rollout(int horizon, const Vec2& p) {
  Rollout z;
  z.resize(horizon, 3, 2);
  for (auto& pos : z.positions) pos = p;
  return z;
}

TEST(CertifierFuzzRegression, NanSegmentDistanceIsNotCertified) {
  // Segment from (-1e300, 0) to (1e300, 0): |b - a|^2 overflows to +inf, so the projection
  // parameter is inf / inf = NaN and distance_to_segment() returns NaN. certify() used to skip
  // the NaN residual (NaN < best is false) and certify the roll-out, while is_certified()
  // rejected it.
  const Certifier cert{CertifierConfig{}};
  const Rollout z = still_rollout(2, Vec2(0.0, 5.0));
  const Forecast none(2, 1);
  const double q[2] = {0.0, 0.0};
  StaticObstacles obs;
  obs.segments.push_back({Vec2(-1e300, 0.0), Vec2(1e300, 0.0)});
  ASSERT_TRUE(std::isnan(cert.segment_residual(z.positions[1], obs.segments[0])));
  const Certificate c = cert.certify(z, none, q, obs);
  EXPECT_FALSE(c.certified);
  EXPECT_EQ(c.margin, -kInf);
  EXPECT_EQ(c.binding, Binding::kSegment);
  EXPECT_EQ(c.tau, 1);
  EXPECT_EQ(cert.is_certified(z, none, q, obs), c.certified);
}

TEST(CertifierFuzzRegression, InfiniteRadiusFarPedestrianIsNotCertified) {
  // q_eff = +inf certifies nothing (m = -inf), even for a pedestrian so far away (1e200 m)
  // that ||p - y|| overflows to +inf and the residual is inf - inf = NaN.
  const Certifier cert{CertifierConfig{}};
  const Rollout z = still_rollout(1, Vec2(0.0, 0.0));
  Forecast f(1, 1);
  f.at(f.add(3, 0.25), 1) = Vec2(1e200, 0.0);
  const double q[1] = {kInf};
  const Certificate c = cert.certify(z, f, q, StaticObstacles{});
  EXPECT_FALSE(c.certified);
  EXPECT_EQ(c.margin, -kInf);
  EXPECT_EQ(c.binding, Binding::kPedestrian);
  EXPECT_EQ(c.track_id, 3);
  EXPECT_FALSE(cert.is_certified(z, f, q, StaticObstacles{}));
}

}  // namespace
}  // namespace coconav
