// SPDX-License-Identifier: MIT
// Per-pedestrian scales (Forecast::scale): the archive scores d_j / sigma_j, the certifier
// requires q sigma_j, and every scale 1 changes nothing (docs/scoring.md, "Per-pedestrian
// scales").
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "coconav/certify/certifier.hpp"
#include "coconav/scoring/forecast_archive.hpp"

namespace coconav {
namespace scoring_scales_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

PedestrianObservation ped(TrackId id, double x, double y) {
  PedestrianObservation o;
  o.id = id;
  o.position = Vec2(x, y);
  return o;
}

Rollout still_rollout(int horizon, const Vec2& p) {
  Rollout z;
  z.resize(horizon, 5, 2);
  for (auto& pos : z.positions) pos = p;
  return z;
}

TEST(ForecastScale, IsOneAfterAddAndResetByTheNextAdd) {
  Forecast f(2, 2);
  const int j = f.add(7, 0.25);
  EXPECT_EQ(f.scale(j), 1.0);
  f.set_scale(j, 2.5);
  EXPECT_EQ(f.scale(j), 2.5);
  f.clear();
  EXPECT_EQ(f.scale(f.add(8, 0.25)), 1.0);  // same slot, new track: the old scale is gone
}

// Two tracks forecast standing still at (0, 0) and (0, 5); at k = 1 they are 3 m and 4 m off.
// With scales 3 and 1 the normalised errors are 1 and 4, so the max score is 4 (not 4 by
// chance: with scales 1 and 8 it is 3 / 1 = 3). The raw errors stay what they are.
TEST(ForecastScale, ArchiveScoresNormalisedErrorsAndKeepsTheRawOnes) {
  const auto score_with = [](double s1, double s2, JointScore kind, double* raw1) {
    ArchiveConfig c;
    c.horizon = 1;
    c.max_tracks = 4;
    c.score = kind;
    ForecastArchive a(c);
    TrackHistory t(TrackHistoryConfig{});
    t.update(0, {ped(1, 0, 0), ped(2, 0, 5)});
    a.evaluate(0, t, Vec2::Zero());
    Forecast f(1, 4);
    const int j1 = f.add(1, 0.25);
    f.at(j1, 1) = Vec2(0, 0);
    f.set_scale(j1, s1);
    const int j2 = f.add(2, 0.25);
    f.at(j2, 1) = Vec2(0, 5);
    f.set_scale(j2, s2);
    const double q[] = {1.0};
    EXPECT_TRUE(a.issue(0, f, q, Vec2::Zero()));
    t.update(1, {ped(1, 3, 0), ped(2, 0, 9)});
    const ArchiveReport& r = a.evaluate(1, t, Vec2::Zero());
    *raw1 = a.errors(1)[0];
    return r.per_tau[0].score;
  };
  double raw = 0.0;
  EXPECT_DOUBLE_EQ(score_with(1.0, 1.0, JointScore::kMax, &raw), 4.0);
  EXPECT_DOUBLE_EQ(score_with(3.0, 1.0, JointScore::kMax, &raw), 4.0);
  EXPECT_DOUBLE_EQ(raw, 3.0);
  EXPECT_DOUBLE_EQ(score_with(1.0, 8.0, JointScore::kMax, &raw), 3.0);
  EXPECT_DOUBLE_EQ(score_with(1.0, 4.0, JointScore::kMax, &raw), 3.0);
  // Stacked: sqrt((3/1)^2 + (4/4)^2).
  EXPECT_DOUBLE_EQ(score_with(1.0, 4.0, JointScore::kStacked, &raw), std::sqrt(10.0));
  EXPECT_DOUBLE_EQ(raw, 3.0);
}

TEST(ForecastScale, ArchiveRejectsANonPositiveOrNonFiniteScale) {
  ArchiveConfig c;
  c.horizon = 1;
  c.max_tracks = 2;
  const double q[] = {1.0};
  for (const double bad : {0.0, -1.0, std::nan(""), kInf}) {
    ForecastArchive a(c);
    Forecast f(1, 2);
    const int j = f.add(1, 0.25);
    f.set_scale(j, bad);
    EXPECT_FALSE(a.issue(0, f, q, Vec2::Zero())) << bad;
    EXPECT_EQ(a.stored(), 0);
  }
}

// Robot still at the origin, pedestrian (R_j = 0.25) still at (3, 0), q = 0.5, scale 2:
// mu = 3 - 0.6 - 2 * 0.5 - 0.10 - 0.02 = 1.28 (1.78 with scale 1).
TEST(ForecastScale, CertifierRequiresTheScaledRadius) {
  const int H = 3;
  const Rollout z = still_rollout(H, Vec2(0, 0));
  Forecast f(H, 2);
  const int j = f.add(42, 0.25);
  for (int tau = 1; tau <= H; ++tau) f.at(j, tau) = Vec2(3, 0);
  const std::vector<double> q(H, 0.5);
  const Certifier cert{CertifierConfig{}};
  EXPECT_NEAR(cert.certify(z, f, q.data(), StaticObstacles{}).margin, 1.78, 1e-12);
  f.set_scale(j, 2.0);
  const Certificate c = cert.certify(z, f, q.data(), StaticObstacles{});
  EXPECT_TRUE(c.certified);
  EXPECT_NEAR(c.margin, 1.28, 1e-12);
  EXPECT_NEAR(cert.residual(z, f, q.data(), j, 2), 1.28, 1e-12);
  // Scale 4.6: 3 - 0.6 - 2.3 - 0.12 = -0.02 < 0, not certified by either entry point.
  f.set_scale(j, 4.6);
  EXPECT_FALSE(cert.certify(z, f, q.data(), StaticObstacles{}).certified);
  EXPECT_FALSE(cert.is_certified(z, f, q.data(), StaticObstacles{}));
  for (const double bad : {0.0, -2.0, std::nan(""), kInf}) {
    f.set_scale(j, bad);
    const Certificate b = cert.certify(z, f, q.data(), StaticObstacles{});
    EXPECT_FALSE(b.certified) << bad;
    EXPECT_EQ(b.margin, -kInf) << bad;
    EXPECT_FALSE(cert.is_certified(z, f, q.data(), StaticObstacles{})) << bad;
  }
}

// The joint event behind Theorem 1 with scales: whenever the normalised score of a frame is at
// most q and the certifier accepts a roll-out against the forecast, every true position keeps
// the clearance d_safe (here over random frames, scales and robot positions).
TEST(ForecastScale, ScoreWithinThresholdAndCertifiedMeansClearance) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const CertifierConfig cc;
  const Certifier cert{cc};
  int checked = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    Forecast f(1, 4);
    std::vector<Vec2> truth;
    std::vector<double> err;
    const int n = 1 + static_cast<int>(rng() % 4);
    for (int j = 0; j < n; ++j) {
      const int d = f.add(j + 1, 0.25);
      f.at(d, 1) = Vec2(3.0 * u(rng), 3.0 * u(rng));
      f.set_scale(d, 1.0 + 2.0 * (0.5 + 0.5 * u(rng)));
      truth.push_back(f.at(d, 1) + 0.6 * Vec2(u(rng), u(rng)));
      err.push_back((truth.back() - f.at(d, 1)).norm() / f.scale(d));
    }
    const double s = joint_score(err.data(), n, JointScore::kMax);
    const double q[] = {s * (1.0 + 0.2 * (0.5 + 0.5 * u(rng)))};  // q >= s
    const Rollout z = still_rollout(1, Vec2(3.0 * u(rng), 3.0 * u(rng)));
    if (!cert.is_certified(z, f, q, StaticObstacles{})) continue;
    ++checked;
    for (int j = 0; j < n; ++j) {
      const double clearance = (z.positions[1] - truth[static_cast<std::size_t>(j)]).norm() -
                               cc.robot_radius_m - f.radius(j);
      EXPECT_GE(clearance, cc.d_safe_m) << "trial " << trial << " track " << j;
    }
  }
  EXPECT_GT(checked, 500);  // the property was exercised, not vacuous
}

}  // namespace
}  // namespace scoring_scales_test
}  // namespace coconav
