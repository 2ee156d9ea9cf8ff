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
/// obstacle_clearance_m to a static obstacle are closed. An A* search gives the cheapest route
/// from the robot's cell to the goal's, and the waypoint is the point lookahead_m along it (the
/// goal itself once the route is shorter).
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
    detail::require(std::isfinite(padding_m) && padding_m >= 0.0, "RouteGuidanceConfig::padding_m",
                    "must be finite and >= 0");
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
  bool route_found = false;  ///< the goal's cell is reachable from the robot's cell
  double cell_m = 0.0;       ///< cell size used (cell_m, or coarser to fit max_cells), metres
  int cells = 0;             ///< grid cells searched
  /// Cost of the route from the robot's cell to the goal's (metres of free space equivalent);
  /// +inf without route.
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
    parent_.assign(n, -1);
    path_.assign(n, 0);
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
    const int start = cell_of(robot);
    const int target = cell_of(goal);
    if (!search(start, target)) return goal;  // no route: the relaxed planner gets the goal
    return follow(robot, goal, start, target);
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
    const int ix = c % nx_;
    const int iy = c / nx_;  // row index: integer division intended
    return Vec2(x0_ + ix * cell_, y0_ + iy * cell_);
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
    // Crowd bumps, splatted within 3 sigma of each forecast position; the Gaussian is
    // separable, so one row and one column of factors serve the whole square.
    const double sigma = config_.crowd_sigma_m;
    const double inv = 1.0 / (2.0 * sigma * sigma);
    const int reach = std::min(kMaxReach, static_cast<int>(std::ceil(3.0 * sigma / cell_)));
    const int h = forecast.horizon();
    const int steps[3] = {1, std::max(1, h / 2), h};
    if (config_.crowd_weight > 0.0 && h >= 1) {
      for (int j = 0; j < forecast.size(); ++j) {
        for (int s = 0; s < 3; ++s) {
          if (s > 0 && steps[s] == steps[s - 1]) continue;
          const Vec2& q = forecast.at(j, steps[s]);
          if (!q.allFinite()) continue;
          const double fx = (q.x() - x0_) / cell_;
          const double fy = (q.y() - y0_) / cell_;
          // Positions far outside the grid add nothing (and must not overflow the indices).
          if (!(fx > -reach - 1.0 && fx < nx_ + reach + 1.0 && fy > -reach - 1.0 &&
                fy < ny_ + reach + 1.0)) {
            continue;
          }
          const long qx = std::lround(fx);
          const long qy = std::lround(fy);
          const long ax = std::max<long>(0, qx - reach);
          const long bx = std::min<long>(nx_ - 1, qx + reach);
          const long ay = std::max<long>(0, qy - reach);
          const long by = std::min<long>(ny_ - 1, qy + reach);
          if (ax > bx || ay > by) continue;
          for (long ix = ax; ix <= bx; ++ix) {
            const double dx = x0_ + static_cast<double>(ix) * cell_ - q.x();
            gx_[static_cast<std::size_t>(ix - ax)] = std::exp(-dx * dx * inv);
          }
          for (long iy = ay; iy <= by; ++iy) {
            const double dy = y0_ + static_cast<double>(iy) * cell_ - q.y();
            const double wy = config_.crowd_weight * std::exp(-dy * dy * inv);
            double* row = cost_.data() + iy * nx_;
            for (long ix = ax; ix <= bx; ++ix)
              row[ix] += wy * gx_[static_cast<std::size_t>(ix - ax)];
          }
        }
      }
    }
    // Static obstacles close the cells within obstacle_clearance_m, each visiting only the
    // cells of its bounding box. A non-finite obstacle closes nothing.
    const double clear = config_.obstacle_clearance_m;
    for (const DiscObstacle& d : obstacles.discs) {
      const double r = d.radius_m + clear;
      close_box(d.center, d.center, r,
                [&](const Vec2& p) noexcept { return (p - d.center).norm() - d.radius_m < clear; });
    }
    for (const SegmentObstacle& seg : obstacles.segments) {
      close_box(seg.a, seg.b, clear, [&](const Vec2& p) noexcept {
        return distance_to_segment(p, seg.a, seg.b) < clear;
      });
    }
  }

  // Closes every cell of the box spanned by a and b grown by `grow` for which `inside` holds.
  template <class Inside>
  void close_box(const Vec2& a, const Vec2& b, double grow, Inside&& inside) noexcept {
    const double lx = (std::min(a.x(), b.x()) - grow - x0_) / cell_;
    const double hx = (std::max(a.x(), b.x()) + grow - x0_) / cell_;
    const double ly = (std::min(a.y(), b.y()) - grow - y0_) / cell_;
    const double hy = (std::max(a.y(), b.y()) + grow - y0_) / cell_;
    if (!(std::isfinite(lx) && std::isfinite(hx) && std::isfinite(ly) && std::isfinite(hy))) return;
    if (hx < 0.0 || hy < 0.0 || lx > nx_ - 1.0 || ly > ny_ - 1.0) return;
    const int ax = static_cast<int>(std::max(0.0, std::floor(lx)));
    const int bx = static_cast<int>(std::min(nx_ - 1.0, std::ceil(hx)));
    const int ay = static_cast<int>(std::max(0.0, std::floor(ly)));
    const int by = static_cast<int>(std::min(ny_ - 1.0, std::ceil(hy)));
    for (int iy = ay; iy <= by; ++iy) {
      for (int ix = ax; ix <= bx; ++ix) {
        const int c = iy * nx_ + ix;
        if (inside(centre(c))) cost_[static_cast<std::size_t>(c)] = kClosed;
      }
    }
  }

  // A* from the robot's cell to the goal's over the 8-neighbourhood: an edge costs its length
  // times the mean of its two cells' costs (every cell costs at least 1 per metre, so the
  // octile distance is an admissible and consistent heuristic and the route found is the
  // cheapest). Closed cells are never entered, except the goal's (a goal inside an obstacle's
  // clearance, entered at the cost of free space); the start is left even when it is closed (a
  // robot inside an obstacle's clearance). Returns false when the goal's cell is unreachable.
  bool search(int start, int target) noexcept {
    const int n = nx_ * ny_;
    std::fill(dist_.begin(), dist_.begin() + n, kClosed);
    std::fill(parent_.begin(), parent_.begin() + n, -1);
    heap_.clear();
    const int tx = target % nx_;
    const int ty = target / nx_;
    const auto heuristic = [&](int c) noexcept {
      const int dx = std::abs(c % nx_ - tx);
      const int dy = std::abs(c / nx_ - ty);
      return cell_ * (std::max(dx, dy) + (kSqrt2 - 1.0) * std::min(dx, dy));
    };
    dist_[static_cast<std::size_t>(start)] = 0.0;
    heap_.push_back(Entry{heuristic(start), start});
    const auto later = [](const Entry& a, const Entry& b) noexcept { return a.d > b.d; };
    const double diag = kSqrt2 * cell_;
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), later);
      const Entry e = heap_.back();
      heap_.pop_back();
      const double g = dist_[static_cast<std::size_t>(e.c)];
      if (e.d > g + heuristic(e.c) + 1e-9 * (1.0 + g)) continue;  // stale entry
      if (e.c == target) return true;
      const int cx = e.c % nx_;
      const int cy = e.c / nx_;
      const double here = cost_[static_cast<std::size_t>(e.c)];
      for (int k = 0; k < 8; ++k) {
        const int ax = cx + kDx[k];
        const int ay = cy + kDy[k];
        if (ax < 0 || ay < 0 || ax >= nx_ || ay >= ny_) continue;
        const int a = ay * nx_ + ax;
        double there = cost_[static_cast<std::size_t>(a)];
        if (!std::isfinite(there)) {
          if (a != target) continue;
          there = 1.0;  // a goal inside an obstacle's clearance is still reached
        }
        const double step =
            (k < 4 ? cell_ : diag) * 0.5 * (std::isfinite(here) ? here + there : 2.0 * there);
        const double nd = g + step;
        if (nd < dist_[static_cast<std::size_t>(a)] && heap_.size() < heap_.capacity()) {
          dist_[static_cast<std::size_t>(a)] = nd;
          parent_[static_cast<std::size_t>(a)] = e.c;
          heap_.push_back(Entry{nd + heuristic(a), a});
          std::push_heap(heap_.begin(), heap_.end(), later);
        }
      }
    }
    return false;
  }

  // The route from the robot's cell to the goal's (parent pointers, reversed into path_), and
  // the point lookahead_m along it.
  Vec2 follow(const Vec2& robot, const Vec2& goal, int start, int target) noexcept {
    int len = 0;
    for (int c = target; c >= 0 && len < static_cast<int>(path_.size());
         c = parent_[static_cast<std::size_t>(c)]) {
      path_[static_cast<std::size_t>(len++)] = c;
      if (c == start) break;
    }
    report_.route_found = true;
    report_.route_cost = dist_[static_cast<std::size_t>(target)];
    // path_[len - 1] is the start, path_[0] the target.
    double travelled = 0.0;
    Vec2 prev = robot;
    for (int i = len - 2; i >= 0; --i) {
      const int c = path_[static_cast<std::size_t>(i)];
      if (c == target) return goal;
      const Vec2 p = centre(c);
      travelled += (p - prev).norm();
      prev = p;
      if (travelled >= config_.lookahead_m) {
        report_.waypoint = p;
        return report_.waypoint;
      }
    }
    return goal;  // the route is shorter than the lookahead (or the robot is in the goal's cell)
  }

  struct Entry {
    double d;
    int c;
  };
  static constexpr int kMaxReach = 64;  // cells of a bump's half-width (3 sigma), at most
  static constexpr double kClosed = std::numeric_limits<double>::infinity();
  static constexpr double kSqrt2 = 1.4142135623730951;
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

  RouteGuidanceConfig config_;
  RouteGuidanceReport report_;
  std::vector<double> cost_;
  std::vector<double> dist_;  ///< cost from the robot's cell (A*'s g)
  std::vector<int> parent_;
  std::vector<int> path_;
  std::vector<Entry> heap_;
  std::vector<double> gx_ = std::vector<double>(2 * kMaxReach + 1, 0.0);
  double x0_ = 0.0;
  double y0_ = 0.0;
  double cell_ = 1.0;
  int nx_ = 0;
  int ny_ = 0;
};

}  // namespace coconav
