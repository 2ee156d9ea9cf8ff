// SPDX-License-Identifier: MIT
// Brute-force property test of the certifier: on random scenes (fixed seed) the exact margin,
// the indicator, the fast early-exit path and the binding diagnostics agree with a separate,
// straightforward loop over Eq. compact_cert_residual and the obstacle residuals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "coconav/certify/certifier.hpp"

namespace coconav {
namespace certify_property_test {
namespace {

struct Scene {
  Rollout z;
  Forecast forecast;
  std::vector<double> q;
  StaticObstacles obstacles;
};

// The residuals exactly as the paper writes them, one line each, no shortcuts.
struct BruteForce {
  double min = std::numeric_limits<double>::infinity();
  bool all_nonnegative = true;
};

BruteForce brute_force(const Scene& s, const CertifierConfig& c) {
  BruteForce bf;
  const int H = s.z.horizon();
  for (int tau = 1; tau <= H; ++tau) {
    const Vec2& p = s.z.positions[tau];
    for (int j = 0; j < s.forecast.size(); ++j) {
      const double mu =
          clearance(p, s.forecast.at(j, tau), c.robot_radius_m, s.forecast.radius(j)) -
          s.q[tau - 1] - c.d_safe_m - c.epsilon_m;
      bf.min = std::min(bf.min, mu);
      if (!(mu >= 0.0)) bf.all_nonnegative = false;
    }
    for (const DiscObstacle& d : s.obstacles.discs) {
      const double mu = (p - d.center).norm() - d.radius_m - c.robot_radius_m - c.obstacle_margin_m;
      bf.min = std::min(bf.min, mu);
      if (!(mu >= 0.0)) bf.all_nonnegative = false;
    }
    for (const SegmentObstacle& g : s.obstacles.segments) {
      const double mu = distance_to_segment(p, g.a, g.b) - c.robot_radius_m - c.obstacle_margin_m;
      bf.min = std::min(bf.min, mu);
      if (!(mu >= 0.0)) bf.all_nonnegative = false;
    }
  }
  return bf;
}

// Residual of the constraint named by a certificate, recomputed by the brute-force formulas.
double residual_of_binding(const Scene& s, const CertifierConfig& c, const Certificate& cert) {
  const Vec2& p = s.z.positions[cert.tau];
  switch (cert.binding) {
    case Binding::kPedestrian:
      return clearance(p, s.forecast.at(cert.index, cert.tau), c.robot_radius_m,
                       s.forecast.radius(cert.index)) -
             s.q[cert.tau - 1] - c.d_safe_m - c.epsilon_m;
    case Binding::kDisc: {
      const DiscObstacle& d = s.obstacles.discs[cert.index];
      return (p - d.center).norm() - d.radius_m - c.robot_radius_m - c.obstacle_margin_m;
    }
    case Binding::kSegment: {
      const SegmentObstacle& g = s.obstacles.segments[cert.index];
      return distance_to_segment(p, g.a, g.b) - c.robot_radius_m - c.obstacle_margin_m;
    }
    default:
      return std::numeric_limits<double>::quiet_NaN();
  }
}

Scene random_scene(std::mt19937& rng, const CertifierConfig& c) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> coord(-4.0, 4.0);
  const int H = 1 + static_cast<int>(rng() % 12);
  const int n_ped = static_cast<int>(rng() % 9);
  Scene s;
  s.z.resize(H, 5, 2);
  Vec2 p(coord(rng), coord(rng));
  const Vec2 v(unit(rng) - 0.5, unit(rng) - 0.5);
  for (int tau = 0; tau <= H; ++tau) {
    s.z.positions[tau] = p;
    p += 0.4 * v + Vec2(0.05 * (unit(rng) - 0.5), 0.05 * (unit(rng) - 0.5));
  }
  s.q.resize(H);
  for (int tau = 1; tau <= H; ++tau) s.q[tau - 1] = 0.05 * tau * unit(rng);
  s.forecast = Forecast(H, 8);
  for (int j = 0; j < n_ped; ++j) {
    const double radius = 0.15 + 0.2 * unit(rng);
    const int idx = s.forecast.add(100 + j, radius);
    Vec2 y(coord(rng), coord(rng));
    const Vec2 w(unit(rng) - 0.5, unit(rng) - 0.5);
    for (int tau = 1; tau <= H; ++tau) {
      y += 0.4 * w;
      s.forecast.at(idx, tau) = y;
    }
    // One scene in four puts a pedestrian on the boundary of the certificate at a random tau
    // (distance offset * (1 + t), t in {-1e-12, 0, 1e-12, -1e-9, 1e-9}) to exercise the
    // rounding band of the squared-distance shortcuts.
    if (rng() % 4 == 0) {
      const int tau = 1 + static_cast<int>(rng() % H);
      const double offset = c.robot_radius_m + radius + s.q[tau - 1] + c.d_safe_m + c.epsilon_m;
      const double rel[] = {-1e-12, 0.0, 1e-12, -1e-9, 1e-9};
      const double angle = 6.283185307179586 * unit(rng);
      s.forecast.at(idx, tau) = s.z.positions[tau] + offset * (1.0 + rel[rng() % 5]) *
                                                         Vec2(std::cos(angle), std::sin(angle));
    }
  }
  const int n_disc = static_cast<int>(rng() % 4);
  for (int o = 0; o < n_disc; ++o)
    s.obstacles.discs.push_back({Vec2(coord(rng), coord(rng)), 0.5 * unit(rng)});
  const int n_seg = static_cast<int>(rng() % 3);
  for (int o = 0; o < n_seg; ++o)
    s.obstacles.segments.push_back({Vec2(coord(rng), coord(rng)), Vec2(coord(rng), coord(rng))});
  return s;
}

TEST(CertifierProperty, AgreesWithBruteForceOnRandomScenes) {
  const CertifierConfig config;
  const Certifier certifier(config);
  std::mt19937 rng(20240611u);
  int certified = 0;
  int rejected = 0;
  const int kScenes = 5000;
  for (int n = 0; n < kScenes; ++n) {
    const Scene s = random_scene(rng, config);
    const BruteForce bf = brute_force(s, config);
    const Certificate c = certifier.certify(s.z, s.forecast, s.q.data(), s.obstacles);
    const bool fast = certifier.is_certified(s.z, s.forecast, s.q.data(), s.obstacles);
    ASSERT_EQ(c.margin, bf.min) << "scene " << n;  // bit-identical: the culling is exact
    ASSERT_EQ(c.certified, bf.min >= 0.0) << "scene " << n;
    ASSERT_EQ(fast, c.certified) << "scene " << n;
    // Soundness: anything accepted satisfies every residual, checked one by one.
    if (c.certified) {
      ASSERT_TRUE(bf.all_nonnegative) << "scene " << n;
    }
    if (c.binding == Binding::kNone) {
      ASSERT_EQ(bf.min, std::numeric_limits<double>::infinity());
    } else {
      ASSERT_GE(c.tau, 1);
      ASSERT_LE(c.tau, s.z.horizon());
      ASSERT_EQ(residual_of_binding(s, config, c), c.margin) << "scene " << n;
      if (c.binding == Binding::kPedestrian) {
        ASSERT_EQ(c.track_id, s.forecast.id(c.index));
      }
    }
    (c.certified ? certified : rejected) += 1;
  }
  // The generator must exercise both outcomes substantially.
  EXPECT_GT(certified, kScenes / 10);
  EXPECT_GT(rejected, kScenes / 10);
}

}  // namespace
}  // namespace certify_property_test
}  // namespace coconav
