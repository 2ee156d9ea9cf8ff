// SPDX-License-Identifier: MIT
// Regressions found by fuzz/fuzz_certifier: residuals that are not a number after an overflow
// must count against certification (as -inf), in certify() as in is_certified().
#include <gtest/gtest.h>

#include <limits>

#include "coconav/certify/certifier.hpp"

namespace coconav {
namespace certify_fuzz_regression_test {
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
  // rejected it. Such coordinates are now invalid input (beyond 1e150 m).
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
  EXPECT_EQ(c.binding, Binding::kInvalidInput);
  EXPECT_EQ(cert.is_certified(z, none, q, obs), c.certified);
}

TEST(CertifierFuzzRegression, InfiniteRadiusFarPedestrianIsNotCertified) {
  // q_eff = +inf certifies nothing (m = -inf), even for a pedestrian so far away that
  // ||p - y|| overflows to +inf and the residual is inf - inf = NaN: certify() used to skip it
  // and certify. At 1e140 m (valid input, squared distance finite) the residual is -inf; at
  // 1e200 m the input is rejected.
  const Certifier cert{CertifierConfig{}};
  const Rollout z = still_rollout(1, Vec2(0.0, 0.0));
  const double q[1] = {kInf};
  for (const double far : {1e140, 1e200}) {
    Forecast f(1, 1);
    f.at(f.add(3, 0.25), 1) = Vec2(far, 0.0);
    const Certificate c = cert.certify(z, f, q, StaticObstacles{});
    EXPECT_FALSE(c.certified);
    EXPECT_EQ(c.margin, -kInf);
    EXPECT_EQ(c.binding, far < 1e150 ? Binding::kPedestrian : Binding::kInvalidInput);
    EXPECT_FALSE(cert.is_certified(z, f, q, StaticObstacles{}));
  }
}

TEST(CertifierFuzzRegression, OverflowingDistanceWithHugeRadiusIsNotCertified) {
  // Found by fuzz_certifier: robot at y = -max, q_eff = max. ||p - y|| overflowed to +inf and
  // inf - max - max = +inf certified the roll-out, although the true residual is about -max;
  // is_certified() (offset max + max = +inf) rejected it. Coordinates beyond 1e150 m are now
  // invalid input for both.
  constexpr double kMax = std::numeric_limits<double>::max();
  const Certifier cert{CertifierConfig{}};
  const Rollout z = still_rollout(1, Vec2(1.87, -kMax));
  Forecast f(1, 1);
  f.at(f.add(0, 0.22), 1) = Vec2(-1.68, -5.0);
  const double q[1] = {kMax};
  const Certificate c = cert.certify(z, f, q, StaticObstacles{});
  EXPECT_FALSE(c.certified);
  EXPECT_EQ(c.binding, Binding::kInvalidInput);
  EXPECT_EQ(cert.is_certified(z, f, q, StaticObstacles{}), c.certified);
}

}  // namespace
}  // namespace certify_fuzz_regression_test
}  // namespace coconav
