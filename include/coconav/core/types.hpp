// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Value types shared by every stage of the pipeline: observations, forecasts, obstacles and
/// rollouts. All containers here are sized once (from a configuration) and reused every cycle,
/// so that steady-state operation performs no heap allocation.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "coconav/core/error.hpp"

namespace coconav {

/// Planar point or vector, metres (world frame).
using Vec2 = Eigen::Vector2d;

/// Identity of a pedestrian track as delivered by the user's tracker. Ids may be reused after
/// a track ends; the forecast archive detects reuse through gaps in observation.
using TrackId = std::int64_t;

/// One tracked pedestrian at one planning step.
struct PedestrianObservation {
  TrackId id = 0;
  Vec2 position = Vec2::Zero();  ///< metres, world frame
  double radius_m = 0.25;        ///< body radius R_j, metres
};

/// Joint point forecast Ŷ_k^{1:H} for up to `capacity()` tracks (paper Eq. "compact_prediction").
///
/// Storage is allocated once in the constructor; `clear()` and `add()` never allocate.
/// Positions are addressed as `at(j, tau)` with track index j in [0, size()) and horizon
/// tau in [1, horizon()].
class Forecast {
 public:
  Forecast() = default;

  /// @throws ConfigError if `horizon < 1` or `max_tracks < 0`.
  Forecast(int horizon, int max_tracks) : horizon_(horizon), capacity_(max_tracks) {
    detail::require(horizon >= 1, "Forecast::horizon", "must be at least 1");
    detail::require(max_tracks >= 0, "Forecast::max_tracks", "must be non-negative");
    ids_.assign(static_cast<std::size_t>(max_tracks), 0);
    radii_.assign(static_cast<std::size_t>(max_tracks), 0.0);
    scales_.assign(static_cast<std::size_t>(max_tracks), 1.0);
    points_.assign(static_cast<std::size_t>(max_tracks) * static_cast<std::size_t>(horizon),
                   Vec2::Zero());
  }

  int horizon() const noexcept { return horizon_; }
  int capacity() const noexcept { return capacity_; }
  int size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }

  /// Removes all tracks; keeps the storage.
  void clear() noexcept { size_ = 0; }

  /// Appends a track and returns its index, or -1 when the forecast is full (no allocation).
  /// Positions of the new track are zero until written through `at()`.
  int add(TrackId id, double radius_m) noexcept {
    if (size_ >= capacity_) return -1;
    const int j = size_++;
    ids_[static_cast<std::size_t>(j)] = id;
    radii_[static_cast<std::size_t>(j)] = radius_m;
    scales_[static_cast<std::size_t>(j)] = 1.0;
    for (int tau = 1; tau <= horizon_; ++tau) at(j, tau).setZero();
    return j;
  }

  TrackId id(int j) const noexcept { return ids_[static_cast<std::size_t>(j)]; }
  double radius(int j) const noexcept { return radii_[static_cast<std::size_t>(j)]; }

  /// Relative uncertainty scale sigma_j of track j (dimensionless, > 0; 1 after `add()`).
  /// The calibrated set of track j at horizon tau is the ball of radius q^tau * sigma_j around
  /// its forecast: the forecast archive scores the normalised errors d_j / sigma_j, and the
  /// certifier and the MPC use q^tau * sigma_j (docs/scoring.md, "Per-pedestrian scales").
  /// With every scale 1 (the default) nothing changes.
  double scale(int j) const noexcept { return scales_[static_cast<std::size_t>(j)]; }
  void set_scale(int j, double sigma) noexcept { scales_[static_cast<std::size_t>(j)] = sigma; }

  /// Forecast position of track j, `tau` steps ahead (1-based, as in the paper).
  Vec2& at(int j, int tau) noexcept { return points_[index(j, tau)]; }
  const Vec2& at(int j, int tau) const noexcept { return points_[index(j, tau)]; }

  /// Index of track `id`, or -1 when absent. Linear in size().
  int find(TrackId id) const noexcept {
    for (int j = 0; j < size_; ++j)
      if (ids_[static_cast<std::size_t>(j)] == id) return j;
    return -1;
  }

 private:
  std::size_t index(int j, int tau) const noexcept {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(horizon_) +
           static_cast<std::size_t>(tau - 1);
  }

  int horizon_ = 1;
  int capacity_ = 0;
  int size_ = 0;
  std::vector<TrackId> ids_;
  std::vector<double> radii_;
  std::vector<double> scales_;
  std::vector<Vec2> points_;
};

/// Static disc obstacle (pillar, bin).
struct DiscObstacle {
  Vec2 center = Vec2::Zero();  ///< metres
  double radius_m = 0.0;       ///< metres, >= 0
};

/// Static line-segment obstacle (wall), with zero thickness: clearance is measured to the segment.
struct SegmentObstacle {
  Vec2 a = Vec2::Zero();  ///< metres
  Vec2 b = Vec2::Zero();  ///< metres
};

/// The static part of the scene, S_o. Filled once or rarely; read every cycle.
struct StaticObstacles {
  std::vector<DiscObstacle> discs;
  std::vector<SegmentObstacle> segments;
  bool empty() const noexcept { return discs.empty() && segments.empty(); }
};

/// A robot roll-out Z over H steps from the current state: states x_{k|k}..x_{k+H|k},
/// controls u_{k|k}..u_{k+H-1|k}, and planar positions p_{k|k}..p_{k+H|k}.
///
/// Sized once by `resize()`; every later write reuses the storage.
struct Rollout {
  Eigen::MatrixXd states;       ///< state_size x (H+1), column tau is x_{k+tau|k}
  Eigen::MatrixXd controls;     ///< control_size x H, column tau is u_{k+tau|k}
  std::vector<Vec2> positions;  ///< H+1 entries, positions[tau] = p_{k+tau|k}, metres

  /// Allocates storage for horizon `horizon` (call at configuration time only).
  void resize(int horizon, int state_size, int control_size) {
    detail::require(horizon >= 1, "Rollout::horizon", "must be at least 1");
    states.setZero(state_size, horizon + 1);
    controls.setZero(control_size, horizon);
    positions.assign(static_cast<std::size_t>(horizon) + 1, Vec2::Zero());
  }

  int horizon() const noexcept { return static_cast<int>(controls.cols()); }

  /// True when every state, control and position is finite.
  bool all_finite() const noexcept {
    if (!states.allFinite() || !controls.allFinite()) return false;
    for (const Vec2& p : positions)
      if (!p.allFinite()) return false;
    return true;
  }
};

/// Signed clearance c_j(p, y) = ||p - y|| - (R_r + R_j) (paper Eq. "compact_clearance"), metres.
inline double clearance(const Vec2& p, const Vec2& y, double robot_radius_m,
                        double ped_radius_m) noexcept {
  return (p - y).norm() - (robot_radius_m + ped_radius_m);
}

/// Distance from point p to segment [a, b], metres.
inline double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b) noexcept {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0.0 ? (p - a).dot(ab) / len2 : 0.0;
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  return (p - (a + t * ab)).norm();
}

/// Whether the closed segments [p1, p2] and [q1, q2] have a point in common (touching counts),
/// from the signs of orientation products. Coordinates must be finite.
inline bool segments_intersect(const Vec2& p1, const Vec2& p2, const Vec2& q1,
                               const Vec2& q2) noexcept {
  const auto orient = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    const double c = (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
    return (c > 0.0) - (c < 0.0);
  };
  const auto within = [](const Vec2& a, const Vec2& b, const Vec2& c) {  // c collinear with ab
    return std::min(a.x(), b.x()) <= c.x() && c.x() <= std::max(a.x(), b.x()) &&
           std::min(a.y(), b.y()) <= c.y() && c.y() <= std::max(a.y(), b.y());
  };
  const int d1 = orient(q1, q2, p1), d2 = orient(q1, q2, p2);
  const int d3 = orient(p1, p2, q1), d4 = orient(p1, p2, q2);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  return (d1 == 0 && within(q1, q2, p1)) || (d2 == 0 && within(q1, q2, p2)) ||
         (d3 == 0 && within(p1, p2, q1)) || (d4 == 0 && within(p1, p2, q2));
}

}  // namespace coconav
