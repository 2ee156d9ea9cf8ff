// SPDX-License-Identifier: MIT
#include "coconav/certify/certifier.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace coconav {
namespace certify_certifier_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Robot standing still at `p` for H steps (positions only matter to the certifier).
Rollout still_rollout(int horizon, const Vec2& p) {
  Rollout z;
  z.resize(horizon, 5, 2);
  for (auto& pos : z.positions) pos = p;
  return z;
}

// Default config: R_r = 0.35, d_safe = 0.10, eps = 0.02, obstacle margin = 0.05.
Certifier default_certifier() { return Certifier(CertifierConfig{}); }

TEST(CertifierConfig, ValidateNamesTheField) {
  const auto expect_field = [](CertifierConfig c, const std::string& field) {
    try {
      c.validate();
      FAIL() << "expected ConfigError for " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  CertifierConfig c;
  EXPECT_NO_THROW(c.validate());
  c.robot_radius_m = -0.1;
  expect_field(c, "CertifierConfig::robot_radius_m");
  c = CertifierConfig{};
  c.d_safe_m = std::nan("");
  expect_field(c, "CertifierConfig::d_safe_m");
  c = CertifierConfig{};
  c.epsilon_m = kInf;
  expect_field(c, "CertifierConfig::epsilon_m");
  c = CertifierConfig{};
  c.obstacle_margin_m = -1e-3;
  expect_field(c, "CertifierConfig::obstacle_margin_m");
  c = CertifierConfig{};
  c.d_safe_m = -1.0;
  EXPECT_THROW(Certifier{c}, ConfigError);
}

TEST(Certifier, SinglePedestrianMarginNumbers) {
  // Robot still at the origin, pedestrian (R_j = 0.25) still at (3, 0), q = 0.5 for all tau:
  // mu = 3 - (0.35 + 0.25) - 0.5 - 0.10 - 0.02 = 1.78 at every tau.
  const int H = 4;
  const Rollout z = still_rollout(H, Vec2(0, 0));
  Forecast f(H, 2);
  const int j = f.add(42, 0.25);
  for (int tau = 1; tau <= H; ++tau) f.at(j, tau) = Vec2(3, 0);
  const std::vector<double> q(H, 0.5);
  const Certifier cert = default_certifier();
  const Certificate c = cert.certify(z, f, q.data(), StaticObstacles{});
  EXPECT_TRUE(c.certified);
  EXPECT_NEAR(c.margin, 1.78, 1e-12);
  EXPECT_EQ(c.binding, Binding::kPedestrian);
  EXPECT_EQ(c.tau, 1);  // all tau tie: smallest tau reported
  EXPECT_EQ(c.index, 0);
  EXPECT_EQ(c.track_id, 42);
  EXPECT_NEAR(cert.residual(z, f, q.data(), 0, 3), 1.78, 1e-12);
  EXPECT_TRUE(cert.is_certified(z, f, q.data(), StaticObstacles{}));
}

TEST(Certifier, ReportsBindingTauAndPedestrian) {
  // Robot moves along x at 0.5 m/step: p_tau = (0.5 tau, 0). Pedestrian 0 (id 7) stays at
  // (0, 5): far. Pedestrian 1 (id 9) stays at (1.5, 1.0); its distance is minimal at tau = 3
  // (p = (1.5, 0)): 1.0 - 0.6 - q(0.2) - 0.12 = 0.08; at tau = 2 and 4 the distance is
  // sqrt(0.25 + 1) = 1.1180, residual 0.398. Margin 0.08 -> certified, binding (tau 3, j 1).
  const int H = 5;
  Rollout z;
  z.resize(H, 5, 2);
  for (int tau = 0; tau <= H; ++tau) z.positions[tau] = Vec2(0.5 * tau, 0.0);
  Forecast f(H, 4);
  f.add(7, 0.25);
  f.add(9, 0.25);
  for (int tau = 1; tau <= H; ++tau) {
    f.at(0, tau) = Vec2(0, 5);
    f.at(1, tau) = Vec2(1.5, 1.0);
  }
  const std::vector<double> q(H, 0.2);
  const Certifier cert = default_certifier();
  const Certificate c = cert.certify(z, f, q.data(), StaticObstacles{});
  EXPECT_TRUE(c.certified);
  EXPECT_NEAR(c.margin, 0.08, 1e-12);
  EXPECT_EQ(c.binding, Binding::kPedestrian);
  EXPECT_EQ(c.tau, 3);
  EXPECT_EQ(c.index, 1);
  EXPECT_EQ(c.track_id, 9);

  // Raising q at tau = 3 only to 0.3 makes the margin -0.02: rejected, same binding.
  std::vector<double> q2 = q;
  q2[2] = 0.3;
  const Certificate c2 = cert.certify(z, f, q2.data(), StaticObstacles{});
  EXPECT_FALSE(c2.certified);
  EXPECT_NEAR(c2.margin, -0.02, 1e-12);
  EXPECT_EQ(c2.tau, 3);
  EXPECT_EQ(c2.track_id, 9);
  EXPECT_FALSE(cert.is_certified(z, f, q2.data(), StaticObstacles{}));
}

TEST(Certifier, StaticObstaclesBind) {
  // Robot still at the origin, no pedestrian.
  // Disc at (2, 0), r = 0.5: 2 - 0.5 - 0.35 - 0.05 = 1.10.
  // Segment from (-1, 0.8) to (1, 0.8): distance 0.8, residual 0.8 - 0.35 - 0.05 = 0.40.
  const int H = 3;
  const Rollout z = still_rollout(H, Vec2(0, 0));
  const Forecast f(H, 1);
  const std::vector<double> q(H, 0.0);
  StaticObstacles obs;
  obs.discs.push_back({Vec2(2, 0), 0.5});
  obs.segments.push_back({Vec2(-1, 0.8), Vec2(1, 0.8)});
  const Certifier cert = default_certifier();
  Certificate c = cert.certify(z, f, q.data(), obs);
  EXPECT_TRUE(c.certified);
  EXPECT_NEAR(c.margin, 0.40, 1e-12);
  EXPECT_EQ(c.binding, Binding::kSegment);
  EXPECT_EQ(c.index, 0);
  EXPECT_EQ(c.tau, 1);
  EXPECT_NEAR(cert.disc_residual(Vec2(0, 0), obs.discs[0]), 1.10, 1e-12);

  // A second disc at (0, -0.6), r = 0.1: 0.6 - 0.1 - 0.35 - 0.05 = 0.10 -> binds, index 1.
  obs.discs.push_back({Vec2(0, -0.6), 0.1});
  c = cert.certify(z, f, q.data(), obs);
  EXPECT_EQ(c.binding, Binding::kDisc);
  EXPECT_EQ(c.index, 1);
  EXPECT_NEAR(c.margin, 0.10, 1e-12);
  EXPECT_TRUE(cert.is_certified(z, f, q.data(), obs));

  // Move the segment to y = 0.3: 0.3 - 0.4 = -0.10 -> rejected by the segment.
  obs.segments[0] = {Vec2(-1, 0.3), Vec2(1, 0.3)};
  c = cert.certify(z, f, q.data(), obs);
  EXPECT_FALSE(c.certified);
  EXPECT_EQ(c.binding, Binding::kSegment);
  EXPECT_NEAR(c.margin, -0.10, 1e-12);
  EXPECT_FALSE(cert.is_certified(z, f, q.data(), obs));
}

TEST(Certifier, RejectsAViolationOfOneNanometre) {
  // Pedestrian at distance D = d_safe + q + eps + R_r + R_j -+ 1e-9 = 1.22 -+ 1e-9
  // (0.10 + 0.50 + 0.02 + 0.35 + 0.25 = 1.22): residual -+ 1e-9 up to ~1e-16 of rounding.
  const int H = 2;
  const Rollout z = still_rollout(H, Vec2(1.0, -2.0));
  const std::vector<double> q(H, 0.5);
  const Certifier cert = default_certifier();
  for (const double sign : {-1.0, 1.0}) {
    Forecast f(H, 1);
    f.add(1, 0.25);
    const double dist = 0.10 + 0.5 + 0.02 + 0.35 + 0.25 + sign * 1e-9;
    const Vec2 dir = Vec2(3.0, 4.0) / 5.0;  // an oblique direction exercises both axes
    f.at(0, 1) = Vec2(1.0, -2.0) + 10.0 * dir;
    f.at(0, 2) = Vec2(1.0, -2.0) + dist * dir;
    const Certificate c = cert.certify(z, f, q.data(), StaticObstacles{});
    EXPECT_EQ(c.certified, sign > 0) << sign;
    EXPECT_EQ(cert.is_certified(z, f, q.data(), StaticObstacles{}), sign > 0) << sign;
    EXPECT_NEAR(c.margin, sign * 1e-9, 1e-14);
    EXPECT_EQ(c.tau, 2);
  }
}

TEST(Certifier, InvalidInputIsRejectedWithMinusInfinity) {
  const int H = 3;
  const Certifier cert = default_certifier();
  const std::vector<double> q(H, 0.1);
  const Rollout good = still_rollout(H, Vec2(0, 0));
  Forecast f(H, 2);
  f.add(3, 0.25);
  for (int tau = 1; tau <= H; ++tau) f.at(0, tau) = Vec2(5, 5);
  ASSERT_TRUE(cert.certify(good, f, q.data(), {}).certified);

  const auto expect_invalid = [&](const Rollout& z, const Forecast& fc, const double* qq,
                                  const StaticObstacles& obs, const char* what) {
    const Certificate c = cert.certify(z, fc, qq, obs);
    EXPECT_FALSE(c.certified) << what;
    EXPECT_EQ(c.binding, Binding::kInvalidInput) << what;
    EXPECT_EQ(c.margin, -kInf) << what;
    EXPECT_EQ(c.index, -1) << what;
    EXPECT_FALSE(cert.is_certified(z, fc, qq, obs)) << what;
  };
  Rollout z = good;
  z.positions[2].x() = std::nan("");
  expect_invalid(z, f, q.data(), {}, "NaN position");
  z = good;
  z.controls(1, 0) = kInf;
  expect_invalid(z, f, q.data(), {}, "infinite control");
  Forecast fnan = f;
  fnan.at(0, 3).y() = std::nan("");
  expect_invalid(good, fnan, q.data(), {}, "NaN forecast");
  const Forecast short_f(H - 1, 2);
  expect_invalid(good, short_f, q.data(), {}, "forecast horizon != rollout horizon");
  std::vector<double> qbad = q;
  qbad[1] = std::nan("");
  expect_invalid(good, f, qbad.data(), {}, "NaN q_eff");
  qbad[1] = -0.1;
  expect_invalid(good, f, qbad.data(), {}, "negative q_eff");
  expect_invalid(good, f, nullptr, {}, "null q_eff");
  Forecast fneg(H, 1);
  fneg.add(1, -0.2);
  expect_invalid(good, fneg, q.data(), {}, "negative pedestrian radius");
  StaticObstacles obs;
  obs.discs.push_back({Vec2(std::nan(""), 0), 0.1});
  expect_invalid(good, f, q.data(), obs, "NaN disc");
  obs.discs.clear();
  obs.segments.push_back({Vec2(0, 0), Vec2(kInf, 0)});
  expect_invalid(good, f, q.data(), obs, "infinite segment");
  Rollout empty;
  expect_invalid(empty, f, q.data(), {}, "empty rollout");
}

TEST(Certifier, InfiniteThresholdGivesMinusInfinityWithoutNaN) {
  // q_eff^2 = +inf (saturated calibration): every pedestrian residual at tau = 2 is -inf.
  const int H = 3;
  const Rollout z = still_rollout(H, Vec2(0, 0));
  Forecast f(H, 1);
  f.add(5, 0.25);
  for (int tau = 1; tau <= H; ++tau) f.at(0, tau) = Vec2(100, 0);
  std::vector<double> q(H, 0.1);
  q[1] = kInf;
  const Certifier cert = default_certifier();
  const Certificate c = cert.certify(z, f, q.data(), {});
  EXPECT_FALSE(c.certified);
  EXPECT_EQ(c.margin, -kInf);
  EXPECT_FALSE(std::isnan(c.margin));
  EXPECT_EQ(c.binding, Binding::kPedestrian);
  EXPECT_EQ(c.tau, 2);
  EXPECT_EQ(c.track_id, 5);
  EXPECT_FALSE(cert.is_certified(z, f, q.data(), {}));
}

TEST(Certifier, EmptySceneIsVacuouslyCertified) {
  // No tracked pedestrian and no obstacle: min over the empty set, m = +inf.
  const int H = 2;
  const Rollout z = still_rollout(H, Vec2(0, 0));
  const Forecast f(H, 4);
  const std::vector<double> q(H, 0.3);
  const Certifier cert = default_certifier();
  const Certificate c = cert.certify(z, f, q.data(), {});
  EXPECT_TRUE(c.certified);
  EXPECT_EQ(c.margin, kInf);
  EXPECT_EQ(c.binding, Binding::kNone);
  EXPECT_EQ(c.tau, 0);
  EXPECT_TRUE(cert.is_certified(z, f, q.data(), {}));
}

TEST(Certifier, ResidualOutOfRangeIsNaN) {
  const int H = 2;
  const Rollout z = still_rollout(H, Vec2(0, 0));
  Forecast f(H, 1);
  f.add(1, 0.25);
  // One spare entry: the out-of-range tau below is rejected before q_eff is read, but the
  // compiler cannot see that and would warn about the read.
  const std::vector<double> q(H + 1, 0.0);
  const Certifier cert = default_certifier();
  EXPECT_TRUE(std::isnan(cert.residual(z, f, q.data(), 1, 1)));  // j out of range
  EXPECT_TRUE(std::isnan(cert.residual(z, f, q.data(), 0, 3)));  // tau out of range
  EXPECT_TRUE(std::isnan(cert.residual(z, f, q.data(), 0, 0)));
  EXPECT_TRUE(std::isnan(cert.residual(z, f, nullptr, 0, 1)));
  // Pedestrian at the origin: 0 - 0.6 - 0 - 0.12 = -0.72.
  EXPECT_NEAR(cert.residual(z, f, q.data(), 0, 1), -0.72, 1e-12);
  EXPECT_NEAR(cert.pedestrian_residual(Vec2(0, 0), Vec2(1, 0), 0.25, 0.1), 1 - 0.6 - 0.22, 1e-12);
  EXPECT_NEAR(cert.segment_residual(Vec2(0, 2), {Vec2(-1, 0), Vec2(1, 0)}), 2 - 0.4, 1e-12);
}

TEST(Binding, ToString) {
  EXPECT_STREQ(to_string(Binding::kNone), "none");
  EXPECT_STREQ(to_string(Binding::kPedestrian), "pedestrian");
  EXPECT_STREQ(to_string(Binding::kDisc), "disc");
  EXPECT_STREQ(to_string(Binding::kSegment), "segment");
  EXPECT_STREQ(to_string(Binding::kInvalidInput), "invalid_input");
}

}  // namespace
}  // namespace certify_certifier_test
}  // namespace coconav
