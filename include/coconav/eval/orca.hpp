// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Optimal reciprocal collision avoidance (ORCA; van den Berg, Guy, Lin and Manocha, "Reciprocal
/// n-body collision avoidance", ISRR 2011) for the evaluation's pedestrians: the crowd model
/// CrowdNav's benchmark uses, as the alternative to the social-force walkers
/// (`ScenarioConfig::crowd_model`, `coconav_crowdnav --crowd orca`; docs/evaluation.md, "Crowd
/// models").
///
/// Each pedestrian a picks, every sub-step, the velocity closest to its preferred one (preferred
/// speed times its desired direction) among those that keep it clear of every neighbour b for
/// time_horizon_s, assuming b takes its share of the avoidance:
///
///   ORCA_a|b = { v : n . (v - (v_a + r u)) >= 0 },
///
/// where u is the smallest change of the relative velocity v_a - v_b that leaves the truncated
/// velocity obstacle of b (the cone of relative velocities that bring the two discs, radii summed,
/// into contact within the horizon, cut off by the disc of radius R / horizon around
/// (p_b - p_a) / horizon), n is the obstacle's outward normal there, and r the responsibility:
/// 1/2 between pedestrians, 1 towards the static discs, `robot_responsibility` towards the robot
/// in the robot-aware mode. The velocity is the solution of a two-dimensional linear program
/// (the half-planes and the speed disc) solved incrementally; when the half-planes leave no
/// velocity (a dense crowd), every half-plane is relaxed by the same, smallest slack that makes
/// them feasible (the least-violating velocity of the paper's Section 5.3).
///
/// Written for this project from the paper; no allocation after the first step of a crowd size.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/types.hpp"

namespace coconav::eval {

/// Parameters of the ORCA pedestrians. Defaults: CrowdNav's human agents (neighbour distance
/// 10 m, 10 neighbours, time horizons 5 s, radius 0.3 m for the 0.25 m body of this project's
/// pedestrians).
struct OrcaConfig {
  double neighbor_distance_m =
      10.0;                     ///< neighbours farther than this (centre distance) are ignored
  int max_neighbors = 10;       ///< nearest pedestrians taken into account, >= 0
  double time_horizon_s = 5.0;  ///< horizon of the avoidance among moving agents, s, > 0
  double obstacle_time_horizon_s = 5.0;  ///< same towards static discs, s, > 0
  /// Avoidance radius = body radius + this, metres, >= 0 (0.05: 0.3 m for a 0.25 m body).
  double radius_margin_m = 0.05;
  double robot_radius_m = 0.35;  ///< radius of the robot the robot-aware pedestrians avoid, m
  /// Share of the avoidance a robot-aware pedestrian takes towards the robot, in (0, 1]: 1/2
  /// assumes the robot reciprocates (as between pedestrians and in CrowdNav), 1 that it does not.
  double robot_responsibility = 0.5;
  /// Speed cap as a multiple of the preferred speed, >= 1.
  double max_speed_factor = 1.3;

  /// @throws ConfigError naming the first invalid field.
  void validate() const {
    coconav::detail::require(std::isfinite(neighbor_distance_m) && neighbor_distance_m > 0.0,
                             "OrcaConfig::neighbor_distance_m", "must be finite and > 0");
    coconav::detail::require(max_neighbors >= 0, "OrcaConfig::max_neighbors", "must be >= 0");
    coconav::detail::require(std::isfinite(time_horizon_s) && time_horizon_s > 0.0,
                             "OrcaConfig::time_horizon_s", "must be finite and > 0");
    coconav::detail::require(
        std::isfinite(obstacle_time_horizon_s) && obstacle_time_horizon_s > 0.0,
        "OrcaConfig::obstacle_time_horizon_s", "must be finite and > 0");
    coconav::detail::require(std::isfinite(radius_margin_m) && radius_margin_m >= 0.0,
                             "OrcaConfig::radius_margin_m", "must be finite and >= 0");
    coconav::detail::require(std::isfinite(robot_radius_m) && robot_radius_m >= 0.0,
                             "OrcaConfig::robot_radius_m", "must be finite and >= 0");
    coconav::detail::require(robot_responsibility > 0.0 && robot_responsibility <= 1.0,
                             "OrcaConfig::robot_responsibility", "must be in (0, 1]");
    coconav::detail::require(std::isfinite(max_speed_factor) && max_speed_factor >= 1.0,
                             "OrcaConfig::max_speed_factor", "must be finite and >= 1");
  }
};

/// The velocities v with normal . (v - point) >= 0 (normal of unit length).
struct VelocityHalfPlane {
  Vec2 point = Vec2::Zero();
  Vec2 normal = Vec2(1.0, 0.0);
};

/// ORCA half-plane of agent a (position pa, velocity va) towards b (pb, vb), radii summed to
/// `radius_m`, for `horizon_s`, taking `responsibility` of the avoidance; `dt_s` is the step
/// over which an overlap (already in contact) is resolved.
inline VelocityHalfPlane orca_half_plane(const Vec2& pa, const Vec2& va, const Vec2& pb,
                                         const Vec2& vb, double radius_m, double horizon_s,
                                         double dt_s, double responsibility) noexcept {
  const Vec2 rel_p = pb - pa;
  const Vec2 rel_v = va - vb;
  const double dist2 = rel_p.squaredNorm();
  const double r2 = radius_m * radius_m;
  const auto cross = [](const Vec2& x, const Vec2& y) { return x.x() * y.y() - x.y() * y.x(); };
  Vec2 u = Vec2::Zero();
  Vec2 n(1.0, 0.0);
  if (dist2 > r2) {
    // From the centre of the cut-off disc to the relative velocity.
    const Vec2 w = rel_v - rel_p / horizon_s;
    const double w2 = w.squaredNorm();
    const double along = w.dot(rel_p);
    if (along < 0.0 && along * along > r2 * w2) {
      // Nearest boundary point lies on the cut-off disc.
      const double wl = std::sqrt(w2);
      n = w / wl;
      u = (radius_m / horizon_s - wl) * n;
    } else {
      // Nearest boundary point lies on a leg of the cone; d runs along it, away from the apex.
      const double leg = std::sqrt(dist2 - r2);
      Vec2 d;
      if (cross(rel_p, w) > 0.0) {
        d = Vec2(rel_p.x() * leg - rel_p.y() * radius_m, rel_p.x() * radius_m + rel_p.y() * leg) /
            dist2;
        n = Vec2(-d.y(), d.x());  // the side away from the cone
      } else {
        d = Vec2(rel_p.x() * leg + rel_p.y() * radius_m, -rel_p.x() * radius_m + rel_p.y() * leg) /
            dist2;
        n = Vec2(d.y(), -d.x());
      }
      u = rel_v.dot(d) * d - rel_v;
    }
  } else {
    // In contact: leave the overlap within one step.
    const Vec2 w = rel_v - rel_p / dt_s;
    const double wl = w.norm();
    if (wl > 1e-12) {
      n = w / wl;
    } else if (dist2 > 1e-24) {
      n = -rel_p / std::sqrt(dist2);
    }
    u = (radius_m / dt_s - wl) * n;
  }
  return VelocityHalfPlane{va + responsibility * u, n};
}

/// Two-dimensional linear program of ORCA: the velocity nearest `preferred` within the speed
/// disc |v| <= max_speed and the half-planes. Reuses its storage (no allocation once sized).
class OrcaVelocitySolver {
 public:
  /// The solution; when the half-planes and the disc leave nothing, the velocity that violates
  /// the most violated half-plane least (all relaxed by the same slack; the disc is kept).
  Vec2 solve(const std::vector<VelocityHalfPlane>& planes, const Vec2& preferred,
             double max_speed) const noexcept {
    Vec2 v;
    if (solve_relaxed(planes, preferred, max_speed, 0.0, v)) return v;
    // v = 0 satisfies every half-plane relaxed by max(normal . point): search the least slack.
    double hi = 0.0;
    for (const VelocityHalfPlane& h : planes) hi = std::max(hi, h.normal.dot(h.point));
    hi += 1e-9;
    double lo = 0.0;
    for (int it = 0; it < 40 && hi - lo > 1e-7; ++it) {
      const double mid = 0.5 * (lo + hi);
      Vec2 trial;
      if (solve_relaxed(planes, preferred, max_speed, mid, trial)) {
        hi = mid;
      } else {
        lo = mid;
      }
    }
    if (!solve_relaxed(planes, preferred, max_speed, hi, v)) v = Vec2::Zero();
    return v;
  }

 private:
  static constexpr double kTolerance = 1e-12;

  // Incremental (Seidel) solution with every half-plane relaxed by `slack`; false if empty.
  static bool solve_relaxed(const std::vector<VelocityHalfPlane>& planes, const Vec2& preferred,
                            double max_speed, double slack, Vec2& v) noexcept {
    v = preferred;
    const double n = v.norm();
    if (n > max_speed) v *= max_speed / n;
    for (std::size_t i = 0; i < planes.size(); ++i) {
      const VelocityHalfPlane& h = planes[i];
      if (h.normal.dot(v - h.point) >= -slack - kTolerance) continue;
      if (!on_boundary(planes, i, preferred, max_speed, slack, v)) return false;
    }
    return true;
  }

  // Optimum on the boundary of half-plane i, within the disc and half-planes [0, i).
  static bool on_boundary(const std::vector<VelocityHalfPlane>& planes, std::size_t i,
                          const Vec2& preferred, double max_speed, double slack, Vec2& v) noexcept {
    const VelocityHalfPlane& h = planes[i];
    const Vec2 p = h.point - slack * h.normal;
    const Vec2 d(-h.normal.y(), h.normal.x());
    const double pd = p.dot(d);
    const double disc = pd * pd - p.squaredNorm() + max_speed * max_speed;
    if (disc < 0.0) return false;
    const double root = std::sqrt(disc);
    double lo = -pd - root;
    double hi = -pd + root;
    for (std::size_t j = 0; j < i; ++j) {
      const VelocityHalfPlane& g = planes[j];
      const double denom = g.normal.dot(d);
      const double num = -slack - g.normal.dot(p - g.point);
      if (std::abs(denom) < 1e-12) {
        if (num > kTolerance) return false;
        continue;
      }
      const double t = num / denom;
      if (denom > 0.0) {
        lo = std::max(lo, t);
      } else {
        hi = std::min(hi, t);
      }
      if (lo > hi + kTolerance) return false;
    }
    const double t = std::clamp((preferred - p).dot(d), lo, std::max(lo, hi));
    v = p + t * d;
    return true;
  }
};

}  // namespace coconav::eval
