// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Route guidance for the relaxed planner: a coarse grid route from the robot to the goal that
/// prices the space the crowd occupies and its forecast, and the waypoint the MPC's reference
/// tracks instead of the goal itself.
///
/// The MPC looks H steps ahead (2.4 s at the evaluation's settings). Whether to pass a crowd on
/// the left, on the right or through its thinnest part is a decision over tens of metres; a
/// planner that only sees 2.4 s re-decides it every cycle and drives back and forth in front of
/// the crowd (docs/guidance.md). The guidance takes that decision on a grid: every cell costs
/// its length, plus crowd_weight times a Gaussian bump of width crowd_sigma_m at each tracked
/// pedestrian's forecast positions at steps 1, H/2 and H; cells closer than
/// obstacle_clearance_m to a static obstacle are closed. A Dijkstra search from the goal gives
/// every cell its cost-to-go, and the waypoint is the point lookahead_m along the steepest
/// descent from the robot's cell (the goal itself once the route is shorter).
///
/// The guidance changes the reference of the relaxed planner only: certification, the
/// contingencies and the calibrators never see it, so Theorem 1 is unaffected
/// (docs/guarantees.md). All storage is allocated in the constructor; waypoint() never
/// allocates, never throws and returns the goal when no route can be computed.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/types.hpp"

namespace coconav {

/// Parameters of RouteGuidance. The defaults are the `coconav` composition's, except
/// `enabled` (off here, on in PlannerConfig's defaults).
struct RouteGuidanceConfig {
  /// Whether CoCoNavPlanner replaces the reference goal by the guidance waypoint.
  bool enabled = false;
  double cell_m = 1.0;     ///< grid cell size, metres, > 0 (coarsened to fit max_cells)
  double padding_m = 5.0;  ///< the grid spans the robot-goal box grown by this, metres, >= 0
  int max_cells = 4096;    ///< grid capacity, >= 4 (allocated at construction)
  /// Extra cost of a metre at the centre of one forecast position's bump, relative to a metre
  /// of free space (dimensionless, >= 0; 0: the straight route, obstacles only).
  double crowd_weight = 5.0;
  double crowd_sigma_m = 1.5;  ///< standard deviation of each bump, metres, > 0
  double lookahead_m = 3.0;    ///< distance of the waypoint along the route, metres, > 0
  /// Cells whose centre is closer than this to a static disc's surface or a segment are closed
  /// (metres, >= 0; the robot radius plus a margin).
  double obstacle_clearance_m = 0.5;

  /// @throws ConfigError naming the first invalid field.
  void validate() const {
    detail::require(std::isfinite(cell_m) && cell_m > 0.0, "RouteGuidanceConfig::cell_m",
                    "must be finite and > 0");
    detail::require(std::isfinite(padding_m) && padding_m >= 0.0,
                    "RouteGuidanceConfig::padding_m", "must be finite and >= 0");
    detail::require(max_cells >= 4, "RouteGuidanceConfig::max_cells", "must be at least 4");
    detail::require(std::isfinite(crowd_weight) && crowd_weight >= 0.0,
                    "RouteGuidanceConfig::crowd_weight", "must be finite and >= 0");
    detail::require(std::isfinite(crowd_sigma_m) && crowd_sigma_m > 0.0,
                    "RouteGuidanceConfig::crowd_sigma_m", "must be finite and > 0");
    detail::require(std::isfinite(lookahead_m) && lookahead_m > 0.0,
                    "RouteGuidanceConfig::lookahead_m", "must be finite and > 0");
    detail::require(std::isfinite(obstacle_clearance_m) && obstacle_clearance_m >= 0.0,
                    "RouteGuidanceConfig::obstacle_clearance_m", "must be finite and >= 0");
  }
};

/// What the last RouteGuidance::waypoint() call found.
struct RouteGuidanceReport {
  bool route_found = false;  ///< the robot's cell (or a neighbour) reaches the goal's cell
  double cell_m = 0.0;       ///< cell size used (cell_m, or coarser to fit max_cells), metres
  int cells = 0;             ///< grid cells searched
  /// Cost-to-go of the robot's position (metres of free space equivalent); +inf without route.
  double route_cost = std::numeric_limits<double>::infinity();
  Vec2 waypoint = Vec2::Zero();  ///< the returned point, metres
};

/// The grid route and its waypoint (see the file comment).
class RouteGuidance {
 public:
  RouteGuidance() : RouteGuidance(RouteGuidanceConfig{}) {}
  /// @throws ConfigError when `config` is invalid.
  explicit RouteGuidance(const RouteGuidanceConfig& config) : config_(config) {
    config_.validate();
    const auto n = static_cast<std::size_t>(config_.max_cells);
    cost_.assign(n, 0.0);
    dist_.assign(n, 0.0);
    heap_.reserve(8 * n + 1);  // lazy deletion: at most one push per improving relaxation
  }

  const RouteGuidanceConfig& config() const noexcept { return config_; }
  const RouteGuidanceReport& report() const noexcept { return report_; }

  /// The waypoint for the robot at `robot` heading to `goal`, metres. The crowd is every track
  /// of `forecast` at steps 1, H/2 and H (non-finite positions are skipped); `obstacles` close
  /// cells. Returns `goal` when the route is shorter than lookahead_m, when no route exists, or
  /// when an input is not finite. Never allocates, never throws.
  Vec2 waypoint(const Vec2& robot, const Vec2& goal, const Forecast& forecast,
                const StaticObstacles& obstacles) noexcept {
    report_ = RouteGuidanceReport{};
    report_.waypoint = goal;
    if (!robot.allFinite() || !goal.allFinite()) return goal;
    if (!layout(robot, goal)) return goal;
    fill_costs(forecast, obstacles);
    search(cell_of(goal));
    return descend(robot, goal);
  }

 private:
  // Grid geometry for this call: origin, cell size and dimensions (false if degenerate).
  bool layout(const Vec2& robot, const Vec2& goal) noexcept {
    const double pad = config_.padding_m;
    x0_ = std::min(robot.x(), goal.x()) - pad;
    y0_ = std::min(robot.y(), goal.y()) - pad;
    const double w = std::max(robot.x(), goal.x()) + pad - x0_;
    const double h = std::max(robot.y(), goal.y()) + pad - y0_;
    if (!(std::isfinite(w) && std::isfinite(h))) return false;
    cell_ = config_.cell_m;
    const double cap = static_cast<double>(config_.max_cells);
    // Coarsen until (w / cell + 1) (h / cell + 1) cells fit.
    while ((std::floor(w / cell_) + 1.0) * (std::floor(h / cell_) + 1.0) > cap) cell_ *= 1.25;
    nx_ = static_cast<int>(std::floor(w / cell_)) + 1;
    ny_ = static_cast<int>(std::floor(h / cell_)) + 1;
    report_.cell_m = cell_;
    report_.cells = nx_ * ny_;
    return nx_ >= 1 && ny_ >= 1;
  }

  Vec2 centre(int c) const noexcept {
    return Vec2(x0_ + (c % nx_) * cell_, y0_ + (c / nx_) * cell_);
  }
  int cell_of(const Vec2& p) const noexcept {
    const long ix = std::lround((p.x() - x0_) / cell_);
    const long iy = std::lround((p.y() - y0_) / cell_);
    const int cx = static_cast<int>(std::clamp<long>(ix, 0, nx_ - 1));
    const int cy = static_cast<int>(std::clamp<long>(iy, 0, ny_ - 1));
    return cy * nx_ + cx;
  }

  void fill_costs(const Forecast& forecast, const StaticObstacles& obstacles) noexcept {
    const int n = nx_ * ny_;
    std::fill(cost_.begin(), cost_.begin() + n, 1.0);
    // Crowd bumps, splatted within 3 sigma of each forecast position.
    const double sigma = config_.crowd_sigma_m;
    const double inv = 1.0 / (2.0 * sigma * sigma);
    const int reach = static_cast<int>(std::ceil(3.0 * sigma / cell_));
    const int h = forecast.horizon();
    const int steps[3] = {1, std::max(1, h / 2), h};
    if (config_.crowd_weight > 0.0 && h >= 1) {
      for (int j = 0; j < forecast.size(); ++j) {
        for (int s = 0; s < 3; ++s) {
          if (s > 0 && steps[s] == steps[s - 1]) continue;
          const Vec2& q = forecast.at(j, steps[s]);
          if (!q.allFinite()) continue;
          const long qx = std::lround((q.x() - x0_) / cell_);
          const long qy = std::lround((q.y() - y0_) / cell_);
          for (long iy = std::max<long>(0, qy - reach); iy <= std::min<long>(ny_ - 1, qy + reach);
               ++iy) {
            for (long ix = std::max<long>(0, qx - reach);
                 ix <= std::min<long>(nx_ - 1, qx + reach); ++ix) {
              const double dx = x0_ + static_cast<double>(ix) * cell_ - q.x();
              const double dy = y0_ + static_cast<double>(iy) * cell_ - q.y();
              cost_[static_cast<std::size_t>(iy * nx_ + ix)] +=
                  config_.crowd_weight * std::exp(-(dx * dx + dy * dy) * inv);
            }
          }
        }
      }
    }
    if (obstacles.empty()) return;
    const double clear = config_.obstacle_clearance_m;
    for (int c = 0; c < n; ++c) {
      const Vec2 p = centre(c);
      bool closed = false;
      for (const DiscObstacle& d : obstacles.discs) {
        if ((p - d.center).norm() - d.radius_m < clear) {
          closed = true;
          break;
        }
      }
      for (std::size_t s = 0; !closed && s < obstacles.segments.size(); ++s) {
        const SegmentObstacle& seg = obstacles.segments[s];
        closed = distance_to_segment(p, seg.a, seg.b) < clear;
      }
      // A NaN obstacle compares false everywhere and closes nothing.
      if (closed) cost_[static_cast<std::size_t>(c)] = std::numeric_limits<double>::infinity();
    }
  }

  // Dijkstra from `start` over the 8-neighbourhood; an edge costs its length times the mean of
  // its two cells' costs. Closed cells are never entered (the start is, if it is closed).
  void search(int start) noexcept {
    const int n = nx_ * ny_;
    std::fill(dist_.begin(), dist_.begin() + n, std::numeric_limits<double>::infinity());
    heap_.clear();
    dist_[static_cast<std::size_t>(start)] = 0.0;
    heap_.push_back(Entry{0.0, start});
    const auto later = [](const Entry& a, const Entry& b) noexcept { return a.d > b.d; };
    const double diag = std::sqrt(2.0) * cell_;
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), later);
      const Entry e = heap_.back();
      heap_.pop_back();
      if (e.d > dist_[static_cast<std::size_t>(e.c)]) continue;  // stale entry
      const int cx = e.c % nx_;
      const int cy = e.c / nx_;
      const double here = cost_[static_cast<std::size_t>(e.c)];
      for (int k = 0; k < 8; ++k) {
        const int ax = cx + kDx[k];
        const int ay = cy + kDy[k];
        if (ax < 0 || ay < 0 || ax >= nx_ || ay >= ny_) continue;
        const int a = ay * nx_ + ax;
        const double there = cost_[static_cast<std::size_t>(a)];
        if (!std::isfinite(there)) continue;
        const double step = (k < 4 ? cell_ : diag) * 0.5 * (std::isfinite(here) ? here + there
                                                                                : 2.0 * there);
        const double nd = e.d + step;
        if (nd < dist_[static_cast<std::size_t>(a)] && heap_.size() < heap_.capacity()) {
          dist_[static_cast<std::size_t>(a)] = nd;
          heap_.push_back(Entry{nd, a});
          std::push_heap(heap_.begin(), heap_.end(), later);
        }
      }
    }
  }

  // Steepest descent of the cost-to-go from the robot's cell, lookahead_m of path length.
  Vec2 descend(const Vec2& robot, const Vec2& goal) noexcept {
    const int target = cell_of(goal);
    int c = cell_of(robot);
    // A robot inside an obstacle's clearance (or outside every route) starts from its best
    // neighbour.
    if (!std::isfinite(dist_[static_cast<std::size_t>(c)])) {
      const int next = best_neighbour(c);
      if (next == c) return goal;  // no route: the relaxed planner gets the goal itself
      c = next;
    }
    report_.route_found = true;
    report_.route_cost = dist_[static_cast<std::size_t>(c)];
    double travelled = (centre(c) - robot).norm();
    while (c != target && travelled < config_.lookahead_m) {
      const int next = best_neighbour(c);
      if (next == c) break;  // a local minimum cannot occur in a Dijkstra field; guard anyway
      travelled += (centre(next) - centre(c)).norm();
      c = next;
    }
    if (c == target) return goal;
    report_.waypoint = centre(c);
    return report_.waypoint;
  }

  int best_neighbour(int c) const noexcept {
    const int cx = c % nx_;
    const int cy = c / nx_;
    int best = c;
    double bd = dist_[static_cast<std::size_t>(c)];
    for (int k = 0; k < 8; ++k) {
      const int ax = cx + kDx[k];
      const int ay = cy + kDy[k];
      if (ax < 0 || ay < 0 || ax >= nx_ || ay >= ny_) continue;
      const int a = ay * nx_ + ax;
      if (dist_[static_cast<std::size_t>(a)] < bd) {
        bd = dist_[static_cast<std::size_t>(a)];
        best = a;
      }
    }
    return best;
  }

  struct Entry {
    double d;
    int c;
  };
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

  RouteGuidanceConfig config_;
  RouteGuidanceReport report_;
  std::vector<double> cost_;
  std::vector<double> dist_;
  std::vector<Entry> heap_;
  double x0_ = 0.0;
  double y0_ = 0.0;
  double cell_ = 1.0;
  int nx_ = 0;
  int ny_ = 0;
};

}  // namespace coconav
