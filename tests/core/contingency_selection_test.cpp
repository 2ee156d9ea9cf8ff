// SPDX-License-Identifier: MIT
// The fallback rule of Eq. compact_fallback_short on scenes whose outcome is derived by hand.
#include <gtest/gtest.h>

#include <vector>

#include "coconav/contingency/library.hpp"
#include "coconav/models/unicycle.hpp"

namespace coconav {
namespace contingency_selection_test {
namespace {

// Robot at the origin heading +x at v = 1 m/s, u_prev = (1, 0); H = 10 (2 s), dt = 0.2.
// Travel along x over the horizon (path lengths, dt * sum v):
//   hold:      2.0 m                 slow 0.75: 0.2 (0.8 + 9 * 0.75)      = 1.51 m
//   slow 0.5:  0.2 (0.8+0.6+8*0.5) = 1.08 m
//   slow 0.25: 0.2 (0.8+0.6+0.4+7*0.25) = 0.71 m
//   brakes:    0.2 (0.8+0.6+0.4+0.2) = 0.40 m
// A still pedestrian (R_j = 0.25) at (1.9, 0), q = 0: the certificate needs distance >=
// 0.35 + 0.25 + 0.10 + 0.02 = 0.72, i.e. x <= 1.18 on the axis: hold and slow 0.75 fail, the rest
// certify. Margins: slow 0.5: 0.82 - 0.72 = 0.10; slow 0.25: 1.19 - 0.72 = 0.47; straight brake:
// 1.50 - 0.72 = 0.78; turning brakes slightly more (they end off the axis, and short of x = 0.4).
struct Scene {
  Unicycle dyn{UnicycleConfig{}};
  Forecast forecast{10, 4};
  std::vector<double> q = std::vector<double>(10, 0.0);
  StaticObstacles obstacles;
  double x0[5] = {0.0, 0.0, 0.0, 1.0, 0.0};
  double u_prev[2] = {1.0, 0.0};
  Scene() {
    forecast.add(11, 0.25);
    for (int tau = 1; tau <= 10; ++tau) forecast.at(0, tau) = Vec2(1.9, 0.0);
  }
};

TEST(SelectFallback, MarginOnlyPicksTheWidestAndBreaksTiesByIndex) {
  // w_speed = w_smooth = 0: argmax of the margin. Left and right brakes are exact mirror images
  // (same margin bit for bit): the lower index, the left brake, wins.
  Scene s;
  ContingencyConfig cfg;
  cfg.w_speed = 0.0;
  cfg.w_smooth = 0.0;
  ContingencyLibrary<Unicycle> lib(s.dyn, cfg, 10);
  lib.generate(s.x0, s.u_prev);
  const Certifier cert;
  const FallbackSelection f = select_fallback(lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(f.candidates_certified, 5);  // slow 0.5, slow 0.25, three brakes
  EXPECT_EQ(f.candidate, 5);
  EXPECT_EQ(f.kind, ContingencyKind::kTurnLeftBrake);
  EXPECT_FALSE(f.no_certified_action);
  EXPECT_TRUE(f.certificate.certified);
  const double m_left = cert.certify(lib.candidate(5), s.forecast, s.q.data(), {}).margin;
  const double m_right = cert.certify(lib.candidate(6), s.forecast, s.q.data(), {}).margin;
  const double m_straight = cert.certify(lib.candidate(4), s.forecast, s.q.data(), {}).margin;
  EXPECT_EQ(m_left, m_right);
  EXPECT_GT(m_left, m_straight);
  EXPECT_NEAR(m_straight, 0.78, 1e-12);
  EXPECT_EQ(f.certificate.margin, m_left);
}

TEST(SelectFallback, SpeedWeightPrefersTheFastestCertified) {
  // w_speed = 10 s: mean speeds 0.54 (slow 0.5), 0.355 (slow 0.25), 0.2 (brakes) m/s, i.e.
  // J_sec ~ -5.4, -3.55, -2.0 (plus small smoothness terms); m - J: 5.5, 4.02, ~2.8 -> slow 0.5.
  Scene s;
  ContingencyConfig cfg;
  cfg.w_speed = 10.0;
  ContingencyLibrary<Unicycle> lib(s.dyn, cfg, 10);
  lib.generate(s.x0, s.u_prev);
  const Certifier cert;
  const FallbackSelection f = select_fallback(lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(f.kind, ContingencyKind::kSlow);
  EXPECT_DOUBLE_EQ(lib.request(f.candidate).scale, 0.5);
  EXPECT_NEAR(f.certificate.margin, 0.10, 1e-12);
  // Independent check of the argmax over all certified candidates.
  double best = -1e300;
  int arg = -1;
  for (int i = 0; i < lib.size(); ++i) {
    const Certificate c = cert.certify(lib.candidate(i), s.forecast, s.q.data(), {});
    if (c.certified && c.margin - lib.secondary_cost(i) > best) {
      best = c.margin - lib.secondary_cost(i);
      arg = i;
    }
  }
  EXPECT_EQ(f.candidate, arg);
}

TEST(SelectFallback, BoxedInFallsBackToBrakingWithN) {
  // Pedestrians at distance 0.3 all around the robot: every roll-out violates at tau = 1.
  Scene s;
  s.forecast.clear();
  const Vec2 around[4] = {Vec2(0.3, 0), Vec2(-0.3, 0), Vec2(0, 0.3), Vec2(0, -0.3)};
  for (int j = 0; j < 4; ++j) {
    s.forecast.add(20 + j, 0.25);
    for (int tau = 1; tau <= 10; ++tau) s.forecast.at(j, tau) = around[j];
  }
  ContingencyLibrary<Unicycle> lib(s.dyn, ContingencyConfig{}, 10);
  lib.generate(s.x0, s.u_prev);
  const FallbackSelection f =
      select_fallback(lib, Certifier(), s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(f.candidate, -1);
  EXPECT_EQ(f.kind, ContingencyKind::kBrake);
  EXPECT_EQ(f.candidates_certified, 0);
  EXPECT_TRUE(f.no_certified_action);
  EXPECT_FALSE(f.certificate.certified);
  EXPECT_EQ(f.certificate.binding, Binding::kPedestrian);
}

TEST(SelectFallback, CertifiedBrakingHasNoN) {
  // A library of hold only (brakes disabled, no slow scales): hold fails against the pedestrian
  // at (1.9, 0), Z_br stops at x = 0.4 and certifies (margin 0.78): N = 0.
  Scene s;
  ContingencyConfig cfg;
  cfg.slow_scales.clear();
  cfg.include_straight_brake = false;
  cfg.include_turning_brakes = false;
  ContingencyLibrary<Unicycle> lib(s.dyn, cfg, 10);
  lib.generate(s.x0, s.u_prev);
  ASSERT_EQ(lib.size(), 1);
  const FallbackSelection f =
      select_fallback(lib, Certifier(), s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(f.candidate, -1);
  EXPECT_EQ(f.candidates_certified, 0);
  EXPECT_TRUE(f.certificate.certified);
  EXPECT_FALSE(f.no_certified_action);
  EXPECT_NEAR(f.certificate.margin, 0.78, 1e-12);
}

TEST(SelectFallback, InfiniteMarginsRankBySecondaryCost) {
  // Empty scene: every margin is +inf, so m - J_sec ties at +inf; the smaller J_sec (hold, the
  // fastest) wins.
  Scene s;
  s.forecast.clear();
  ContingencyLibrary<Unicycle> lib(s.dyn, ContingencyConfig{}, 10);
  lib.generate(s.x0, s.u_prev);
  const FallbackSelection f =
      select_fallback(lib, Certifier(), s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(f.candidates_certified, 7);
  EXPECT_EQ(f.kind, ContingencyKind::kHold);
}

}  // namespace
}  // namespace contingency_selection_test
}  // namespace coconav
