// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// ST-Planner STAND-IN. Han et al. 2023 ("An efficient spatial-temporal trajectory planner for
/// autonomous vehicles in unstructured environments") has no public code; this is a replanning
/// spatiotemporal planner of the same family, written for the evaluation:
///   - every cycle, a time-indexed A* over (x, y, t) on a coarse robot-centred grid (8-connected
///     moves plus waiting, one time layer per move); a cell is blocked at layer l when a static
///     obstacle or an observed pedestrian, extrapolated at constant velocity from its observed
///     track (or held at its current position, `StOccupancy::kStatic`), is within
///     R_r + R_j + margin of the cell centre at time l * layer_dt (and at the edge midpoint);
///     beyond `occupancy_horizon_s` each pedestrian is frozen where it was extrapolated to (no
///     belief about later motion: a standing pedestrian blocks for good);
///   - the resulting path is tracked by pure pursuit (lookahead distance, unicycle limits) at
///     the speed of the first layers of the plan.
/// No prediction uncertainty, no robot dynamics in the search: it reacts to what is observed.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/eval/planner_interface.hpp"
#include "coconav/predict/constant_velocity.hpp"

namespace coconav::eval {

/// Pure pursuit parameters.
struct PurePursuitConfig {
  double lookahead_m = 0.6;      ///< distance of the tracked point ahead, metres, > 0
  double v_max_mps = 1.0;        ///< speed limit, m/s, > 0
  double omega_max_radps = 1.0;  ///< yaw-rate limit, rad/s, > 0
  /// Bearing of the tracked point beyond which the robot turns in place (v = 0), radians.
  double rotate_in_place_rad = 1.2;
  void validate() const {
    using coconav::detail::require;
    require(std::isfinite(lookahead_m) && lookahead_m > 0.0, "PurePursuitConfig::lookahead_m",
            "must be finite and > 0");
    require(std::isfinite(v_max_mps) && v_max_mps > 0.0, "PurePursuitConfig::v_max_mps",
            "must be finite and > 0");
    require(std::isfinite(omega_max_radps) && omega_max_radps > 0.0,
            "PurePursuitConfig::omega_max_radps", "must be finite and > 0");
    require(std::isfinite(rotate_in_place_rad) && rotate_in_place_rad > 0.0,
            "PurePursuitConfig::rotate_in_place_rad", "must be finite and > 0");
  }
};

/// One pure-pursuit command.
struct PurePursuitCommand {
  double v_cmd = 0.0;      ///< m/s
  double omega_cmd = 0.0;  ///< rad/s
  int target = -1;         ///< index of the tracked path point, -1 for an empty path
  bool at_end = false;     ///< the tracked point is the last one and closer than the lookahead
};

/// Classic pure pursuit (Coulter 1992): track the first path point at least `lookahead_m` away
/// (searching forward from the closest point), curvature kappa = 2 y_local / d^2, omega = v kappa.
/// When |omega| would exceed omega_max, omega is clamped and v reduced to keep the curvature.
/// Near the end of the path the speed falls linearly with the remaining distance.
class PurePursuit {
 public:
  explicit PurePursuit(const PurePursuitConfig& config = PurePursuitConfig{})
      : config_((config.validate(), config)) {}

  const PurePursuitConfig& config() const noexcept { return config_; }

  /// @param path  n points (metres) from near the robot to the end of the path.
  /// @param speed desired speed, m/s (clamped to [0, v_max]).
  PurePursuitCommand track(double x, double y, double theta, const Vec2* path, int n,
                           double speed) const noexcept {
    PurePursuitCommand out;
    if (n <= 0 || path == nullptr || !std::isfinite(x) || !std::isfinite(y) ||
        !std::isfinite(theta) || !std::isfinite(speed))
      return out;
    const Vec2 p(x, y);
    int closest = 0;
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      const double d = (path[i] - p).squaredNorm();
      if (d < best) {
        best = d;
        closest = i;
      }
    }
    int target = n - 1;
    for (int i = closest; i < n; ++i) {
      if ((path[i] - p).norm() >= config_.lookahead_m) {
        target = i;
        break;
      }
    }
    out.target = target;
    const Vec2 d = path[target] - p;
    const double dist = d.norm();
    out.at_end = target == n - 1 && dist < config_.lookahead_m;
    if (dist < 1e-9) return out;
    const double c = std::cos(theta), s = std::sin(theta);
    const double lx = c * d.x() + s * d.y();
    const double ly = -s * d.x() + c * d.y();
    double v = std::min(std::max(speed, 0.0), config_.v_max_mps);
    if (out.at_end) v *= dist / config_.lookahead_m;
    const double bearing = std::atan2(ly, lx);
    if (std::abs(bearing) > config_.rotate_in_place_rad) {
      out.omega_cmd = bearing > 0.0 ? config_.omega_max_radps : -config_.omega_max_radps;
      return out;
    }
    const double kappa = 2.0 * ly / (dist * dist);
    double w = v * kappa;
    if (std::abs(w) > config_.omega_max_radps) {
      w = w > 0.0 ? config_.omega_max_radps : -config_.omega_max_radps;
      v = config_.omega_max_radps / std::abs(kappa);
    }
    out.v_cmd = v;
    out.omega_cmd = w;
    return out;
  }

 private:
  PurePursuitConfig config_;
};

/// How observed pedestrians occupy the future time layers.
enum class StOccupancy {
  kConstantVelocity,  ///< extrapolated along the constant-velocity forecast (default)
  kStatic,            ///< held at the current observed position
};

/// Spatiotemporal A* parameters.
struct StPlannerConfig {
  double cell_size_m = 0.25;  ///< grid resolution, metres
  int grid_cells = 64;        ///< side of the robot-centred window, cells (16 m)
  double layer_dt_s = 0.4;    ///< time of one move (one layer), seconds: 0.625 m/s straight
  int time_layers = 20;       ///< layers searched (8 s); later moves stay on the last layer
  /// Pedestrians move (kConstantVelocity) up to this time, then stay frozen, seconds.
  double occupancy_horizon_s = 2.4;
  StOccupancy occupancy = StOccupancy::kConstantVelocity;
  double safety_margin_m = 0.1;  ///< added to R_r + R_j (and to R_r for static obstacles), m
  double wait_cost_m = 0.15;     ///< cost of one wait, in metres of path
  int max_expansions = 20000;    ///< A* budget per cycle; the best partial path is used after
  int speed_layers = 2;          ///< layers of the plan that set the tracking speed
  double robot_radius_m = 0.35;  ///< R_r, metres
  double forecast_dt_s = 0.2;    ///< step of the forecasts handed to plan(), seconds
  int max_pedestrians = 64;
  PurePursuitConfig tracker;

  void validate() const {
    using coconav::detail::require;
    require(std::isfinite(cell_size_m) && cell_size_m > 0.0, "StPlannerConfig::cell_size_m",
            "must be finite and > 0");
    require(grid_cells >= 3 && grid_cells <= 1024, "StPlannerConfig::grid_cells",
            "must be in [3, 1024]");
    require(std::isfinite(layer_dt_s) && layer_dt_s > 0.0, "StPlannerConfig::layer_dt_s",
            "must be finite and > 0");
    require(time_layers >= 1 && time_layers <= 1000, "StPlannerConfig::time_layers",
            "must be in [1, 1000]");
    require(std::isfinite(occupancy_horizon_s) && occupancy_horizon_s >= 0.0,
            "StPlannerConfig::occupancy_horizon_s", "must be finite and >= 0");
    require(std::isfinite(safety_margin_m) && safety_margin_m >= 0.0,
            "StPlannerConfig::safety_margin_m", "must be finite and >= 0");
    require(std::isfinite(wait_cost_m) && wait_cost_m > 0.0, "StPlannerConfig::wait_cost_m",
            "must be finite and > 0");
    require(max_expansions >= 1, "StPlannerConfig::max_expansions", "must be at least 1");
    require(speed_layers >= 1, "StPlannerConfig::speed_layers", "must be at least 1");
    require(std::isfinite(robot_radius_m) && robot_radius_m >= 0.0,
            "StPlannerConfig::robot_radius_m", "must be finite and >= 0");
    require(std::isfinite(forecast_dt_s) && forecast_dt_s > 0.0, "StPlannerConfig::forecast_dt_s",
            "must be finite and > 0");
    require(max_pedestrians >= 0, "StPlannerConfig::max_pedestrians", "must be >= 0");
    tracker.validate();
  }
};

/// Result of one replanning cycle.
struct StPlanResult {
  bool reached_target = false;  ///< A* reached the (window-clipped) goal cell
  bool non_finite_input = false;
  int expansions = 0;
  int path_points = 0;             ///< points of path() (robot position first)
  double planned_speed_mps = 0.0;  ///< speed of the first speed_layers layers of the plan
  double v_cmd = 0.0;
  double omega_cmd = 0.0;
  int pedestrians_used = 0;
  int pedestrians_rejected = 0;
};

/// Time-indexed A* + pure pursuit. All storage is allocated in the constructor.
class SpatiotemporalPlanner {
 public:
  explicit SpatiotemporalPlanner(const StPlannerConfig& config = StPlannerConfig{})
      : config_((config.validate(), config)), tracker_(config_.tracker) {
    const std::size_t cells =
        static_cast<std::size_t>(config_.grid_cells) * static_cast<std::size_t>(config_.grid_cells);
    const std::size_t states = cells * static_cast<std::size_t>(config_.time_layers + 1);
    g_.assign(states, kInfF);
    parent_.assign(states, -1);
    closed_.assign(states, 0);
    static_blocked_.assign(cells, 0);
    heap_.reserve(static_cast<std::size_t>(config_.max_expansions) * 9 + 16);
    const std::size_t peds = static_cast<std::size_t>(std::max(config_.max_pedestrians, 1));
    const std::size_t samples = 2 * static_cast<std::size_t>(config_.time_layers) + 1;
    ped_pos_.assign(peds * samples, Vec2::Zero());
    ped_r_.assign(peds, 0.0);
    path_.reserve(static_cast<std::size_t>(config_.time_layers) + 2 +
                  static_cast<std::size_t>(config_.max_expansions));
    chain_.reserve(path_.capacity());
  }

  const StPlannerConfig& config() const noexcept { return config_; }

  /// Plans from `x0` (x, y, theta, v, omega) to `goal` among the pedestrians of `forecast` (at
  /// forecast_dt_s per step; tau = 0 anchored on `current` by id, else back-extrapolated) and
  /// the static obstacles, and returns the pure-pursuit command along the plan.
  const StPlanResult& plan(const double* x0, const Vec2& goal, const Forecast& forecast,
                           const StaticObstacles& obstacles,
                           const std::vector<PedestrianObservation>* current = nullptr) noexcept {
    result_ = StPlanResult{};
    path_.clear();
    bool ok = goal.allFinite();
    for (int i = 0; i < 5 && ok; ++i) ok = std::isfinite(x0[i]);
    if (!ok) {
      result_.non_finite_input = true;
      return result_;
    }
    const Vec2 robot(x0[0], x0[1]);
    setup_window(robot, goal);
    prepare_pedestrians(forecast, current);
    mark_static(obstacles);
    search();
    result_.path_points = static_cast<int>(path_.size());
    const PurePursuitCommand cmd =
        tracker_.track(x0[0], x0[1], x0[2], path_.data(), static_cast<int>(path_.size()),
                       result_.planned_speed_mps);
    result_.v_cmd = cmd.v_cmd;
    result_.omega_cmd = cmd.omega_cmd;
    return result_;
  }

  const StPlanResult& result() const noexcept { return result_; }
  /// The planned path of the last plan(): robot position, then the cell centres (waits removed).
  const std::vector<Vec2>& path() const noexcept { return path_; }

  /// Centre of window cell (ix, iy), metres (valid after plan()).
  Vec2 cell_center(int ix, int iy) const noexcept {
    return origin_ + config_.cell_size_m * Vec2(ix + 0.5, iy + 0.5);
  }

 private:
  static constexpr float kInfF = std::numeric_limits<float>::infinity();
  struct Node {
    float f;
    float g;
    int state;
  };
  static bool heap_less(const Node& a, const Node& b) noexcept { return a.f > b.f; }
  /// Row-major index row * width + col of non-negative ints, computed in std::size_t.
  static std::size_t flat_index(int row, int width, int col) noexcept {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(col);
  }

  int cells() const noexcept { return config_.grid_cells * config_.grid_cells; }
  int state_of(int ix, int iy, int layer) const noexcept {
    return (layer * config_.grid_cells + iy) * config_.grid_cells + ix;
  }

  void setup_window(const Vec2& robot, const Vec2& goal) noexcept {
    const double side = config_.cell_size_m * config_.grid_cells;
    robot_ = robot;
    start_ix_ = config_.grid_cells / 2;
    start_iy_ = config_.grid_cells / 2;
    // The robot sits at the centre of the start cell.
    origin_ = robot - config_.cell_size_m * Vec2(start_ix_ + 0.5, start_iy_ + 0.5);
    // Target: the goal, or where the robot->goal ray leaves the window (one cell inside).
    Vec2 t = goal;
    const double half = 0.5 * side - 1.5 * config_.cell_size_m;
    const Vec2 d = goal - robot;
    const double m = std::max(std::abs(d.x()), std::abs(d.y()));
    if (m > half) t = robot + d * (half / m);
    target_ix_ = std::min(
        config_.grid_cells - 1,
        std::max(0, static_cast<int>(std::floor((t.x() - origin_.x()) / config_.cell_size_m))));
    target_iy_ = std::min(
        config_.grid_cells - 1,
        std::max(0, static_cast<int>(std::floor((t.y() - origin_.y()) / config_.cell_size_m))));
    target_ = t;
  }

  // Pedestrian positions at half-layer times s * layer_dt / 2, s = 0..2 T.
  void prepare_pedestrians(const Forecast& f, const std::vector<PedestrianObservation>* now) {
    const int h = f.horizon();
    const int samples = 2 * config_.time_layers + 1;
    num_peds_ = 0;
    for (int j = 0; j < f.size(); ++j) {
      bool ok = std::isfinite(f.radius(j));
      for (int tau = 1; tau <= h && ok; ++tau) ok = f.at(j, tau).allFinite();
      if (!ok || num_peds_ >= config_.max_pedestrians) {
        ++result_.pedestrians_rejected;
        continue;
      }
      Vec2 anchor = h >= 2 ? Vec2(2.0 * f.at(j, 1) - f.at(j, 2)) : f.at(j, 1);
      if (now != nullptr) {
        for (const PedestrianObservation& o : *now) {
          if (o.id == f.id(j) && o.position.allFinite()) {
            anchor = o.position;
            break;
          }
        }
      }
      const int p = num_peds_++;
      ped_r_[static_cast<std::size_t>(p)] = f.radius(j);
      for (int s = 0; s < samples; ++s) {
        Vec2 y = anchor;
        if (config_.occupancy == StOccupancy::kConstantVelocity) {
          const double ts = 0.5 * s * config_.layer_dt_s / config_.forecast_dt_s;  // forecast steps
          const double c = std::min(ts, static_cast<double>(h));
          const int k = static_cast<int>(std::floor(c));
          const double frac = c - k;
          const Vec2 a = k == 0 ? anchor : f.at(j, k);
          const Vec2 b = k >= h ? a : f.at(j, k + 1);
          y = a + frac * (b - a);
          if (ts > h) {  // beyond the forecast: continue along its last step
            const Vec2 last =
                h >= 2 ? Vec2(f.at(j, h) - f.at(j, h - 1)) : Vec2(f.at(j, h) - anchor);
            y = f.at(j, h) + (ts - h) * last;
          }
        }
        ped_pos_[flat_index(p, samples, s)] = y;
      }
    }
    result_.pedestrians_used = num_peds_;
  }

  void mark_static(const StaticObstacles& obstacles) noexcept {
    const double rr = config_.robot_radius_m + config_.safety_margin_m;
    for (int iy = 0; iy < config_.grid_cells; ++iy) {
      for (int ix = 0; ix < config_.grid_cells; ++ix) {
        const Vec2 c = cell_center(ix, iy);
        char blocked = 0;
        for (const DiscObstacle& d : obstacles.discs)
          if ((c - d.center).norm() < rr + d.radius_m) blocked = 1;
        for (const SegmentObstacle& s : obstacles.segments)
          if (!blocked && distance_to_segment(c, s.a, s.b) < rr) blocked = 1;
        static_blocked_[flat_index(iy, config_.grid_cells, ix)] = blocked;
      }
    }
  }

  // Blocked by a pedestrian at half-layer sample s (time s * layer_dt / 2)?
  bool ped_blocked(const Vec2& c, int s) const noexcept {
    // Beyond the occupancy horizon the pedestrian stays where it was last extrapolated to.
    const int s_max =
        static_cast<int>(std::floor(2.0 * config_.occupancy_horizon_s / config_.layer_dt_s + 1e-9));
    s = std::min(s, s_max);
    const int samples = 2 * config_.time_layers + 1;
    const double base = config_.robot_radius_m + config_.safety_margin_m;
    for (int p = 0; p < num_peds_; ++p) {
      const double need = base + ped_r_[static_cast<std::size_t>(p)];
      if ((c - ped_pos_[flat_index(p, samples, s)]).squaredNorm() < need * need) return true;
    }
    return false;
  }

  double heuristic(int ix, int iy) const noexcept {
    return config_.cell_size_m *
           std::hypot(static_cast<double>(ix - target_ix_), static_cast<double>(iy - target_iy_));
  }

  void search() {
    std::fill(g_.begin(), g_.end(), kInfF);
    std::fill(closed_.begin(), closed_.end(), static_cast<char>(0));
    std::fill(parent_.begin(), parent_.end(), -1);
    heap_.clear();
    const int n = config_.grid_cells;
    const int top = config_.time_layers;
    const int start = state_of(start_ix_, start_iy_, 0);
    g_[static_cast<std::size_t>(start)] = 0.0f;
    heap_.push_back(Node{static_cast<float>(heuristic(start_ix_, start_iy_)), 0.0f, start});
    int best_state = start;
    double best_h = heuristic(start_ix_, start_iy_);
    int goal_state = -1;
    static constexpr int kDx[9] = {0, 1, -1, 0, 0, 1, 1, -1, -1};
    static constexpr int kDy[9] = {0, 0, 0, 1, -1, 1, -1, 1, -1};
    while (!heap_.empty() && result_.expansions < config_.max_expansions) {
      std::pop_heap(heap_.begin(), heap_.end(), heap_less);
      const Node node = heap_.back();
      heap_.pop_back();
      const std::size_t si = static_cast<std::size_t>(node.state);
      if (closed_[si]) continue;
      closed_[si] = 1;
      ++result_.expansions;
      const int layer = node.state / cells();
      const int rem = node.state % cells();
      const int iy = rem / n, ix = rem % n;
      const double hcur = heuristic(ix, iy);
      if (hcur < best_h) {
        best_h = hcur;
        best_state = node.state;
      }
      if (ix == target_ix_ && iy == target_iy_) {
        goal_state = node.state;
        break;
      }
      const int next_layer = std::min(layer + 1, top);
      const Vec2 here = cell_center(ix, iy);
      for (int m = 0; m < 9; ++m) {
        const int jx = ix + kDx[m], jy = iy + kDy[m];
        if (jx < 0 || jy < 0 || jx >= n || jy >= n) continue;
        if (static_blocked_[flat_index(jy, n, jx)]) continue;
        if (m == 0 && layer == top) continue;  // waiting on the last layer changes nothing
        const Vec2 there = cell_center(jx, jy);
        // Occupancy at arrival and at the edge midpoint (half-layer samples 2l+1 and 2l+2).
        if (layer < top) {
          if (ped_blocked(0.5 * (here + there), 2 * layer + 1)) continue;
          if (ped_blocked(there, 2 * layer + 2)) continue;
        }
        const int ns = state_of(jx, jy, next_layer);
        const std::size_t nsi = static_cast<std::size_t>(ns);
        if (closed_[nsi]) continue;
        const double step = m == 0 ? config_.wait_cost_m
                                   : config_.cell_size_m *
                                         ((kDx[m] != 0 && kDy[m] != 0) ? 1.4142135623730951 : 1.0);
        const float g = static_cast<float>(node.g + step);
        if (g >= g_[nsi]) continue;
        if (heap_.size() >= heap_.capacity()) continue;  // budget: never reallocate
        g_[nsi] = g;
        parent_[nsi] = node.state;
        heap_.push_back(Node{static_cast<float>(g + heuristic(jx, jy)), g, ns});
        std::push_heap(heap_.begin(), heap_.end(), heap_less);
      }
    }
    result_.reached_target = goal_state >= 0;
    extract(goal_state >= 0 ? goal_state : best_state);
  }

  // Walks the parents back to the start; path_ = robot position, then the cells (waits removed).
  void extract(int state) noexcept {
    chain_.clear();
    for (int s = state; s >= 0 && chain_.size() < chain_.capacity();
         s = parent_[static_cast<std::size_t>(s)])
      chain_.push_back(s);
    std::reverse(chain_.begin(), chain_.end());
    const int n = config_.grid_cells;
    path_.push_back(robot_);
    double covered = 0.0;
    Vec2 prev = path_.front();
    for (std::size_t i = 1; i < chain_.size(); ++i) {
      const int rem = chain_[i] % cells();
      const Vec2 c = cell_center(rem % n, rem / n);
      if (static_cast<int>(i) <= config_.speed_layers) covered += (c - prev).norm();
      prev = c;
      if ((c - path_.back()).squaredNorm() > 1e-18 && path_.size() < path_.capacity())
        path_.push_back(c);
    }
    if (result_.reached_target && (target_ - path_.back()).norm() > 1e-9 &&
        path_.size() < path_.capacity())
      path_.push_back(target_);
    const int layers = std::min(config_.speed_layers, static_cast<int>(chain_.size()) - 1);
    // Already in the target cell: approach the exact target at the straight grid speed.
    result_.planned_speed_mps =
        layers > 0 ? covered / (static_cast<double>(layers) * config_.layer_dt_s)
                   : (result_.reached_target ? config_.cell_size_m / config_.layer_dt_s : 0.0);
  }

  StPlannerConfig config_;
  PurePursuit tracker_;
  std::vector<float> g_;
  std::vector<int> parent_;
  std::vector<char> closed_;
  std::vector<char> static_blocked_;
  std::vector<Node> heap_;
  std::vector<Vec2> ped_pos_;  // max_pedestrians x (2 T + 1)
  std::vector<double> ped_r_;
  std::vector<int> chain_;
  std::vector<Vec2> path_;
  int num_peds_ = 0;
  Vec2 origin_ = Vec2::Zero();
  Vec2 robot_ = Vec2::Zero();
  Vec2 target_ = Vec2::Zero();
  int start_ix_ = 0, start_iy_ = 0, target_ix_ = 0, target_iy_ = 0;
  StPlanResult result_;
};

/// Options of the evaluation adapter.
struct StPlannerAdapterConfig {
  StPlannerConfig planner;
  int history_length = 8;  ///< constant-velocity window, steps
  int max_tracks = 64;
  void validate() const {
    planner.validate();
    coconav::detail::require(history_length >= 1, "StPlannerAdapterConfig::history_length",
                             "must be at least 1");
    coconav::detail::require(max_tracks >= 1, "StPlannerAdapterConfig::max_tracks",
                             "must be at least 1");
  }
};

/// The ST-Planner stand-in behind the evaluation interface ("st-planner"): TrackHistory ->
/// ConstantVelocityPredictor (extrapolation of the observations) -> SpatiotemporalPlanner.
/// reset() takes the robot radius, speed limits and forecast step from the EpisodeContext.
class StPlanner final : public Planner {
 public:
  explicit StPlanner(const StPlannerAdapterConfig& config = StPlannerAdapterConfig{})
      : config_((config.validate(), config)),
        tracks_(TrackHistoryConfig{config_.history_length, config_.max_tracks}),
        planner_(config_.planner) {}

  std::string name() const override { return "st-planner"; }

  void reset(const EpisodeContext& context) override {
    StPlannerConfig c = config_.planner;
    c.robot_radius_m = context.robot_radius_m;
    c.forecast_dt_s = context.dt_s;
    c.tracker.v_max_mps = std::max(1e-3, context.limits.v_max_mps);
    c.tracker.omega_max_radps = context.limits.omega_max_radps;
    planner_ = SpatiotemporalPlanner(c);
    tracks_.reset();
    const int h = std::max(1, context.horizon);
    forecast_ = Forecast(h, config_.max_tracks);
    predictor_ = ConstantVelocityPredictor(ConstantVelocityConfig{config_.history_length, h});
  }

  PlanningOutput plan(const PlanningInput& input) override {
    PlanningOutput out;
    out.mode = PlanMode::kNominal;
    static const std::vector<PedestrianObservation> kNone;
    static const StaticObstacles kNoObstacles;
    const std::vector<PedestrianObservation>& peds =
        input.pedestrians != nullptr ? *input.pedestrians : kNone;
    const TrackUpdateStatus st = tracks_.update(input.step, peds);
    forecast_.clear();
    const bool predicted = predictor_(tracks_, forecast_);
    out.perception_exception = !predicted || st.time_rejected || st.rejected_non_finite > 0;
    const double x0[5] = {input.robot.x, input.robot.y, input.robot.theta, input.robot.v,
                          input.robot.omega};
    const StPlanResult& r =
        planner_.plan(x0, input.goal, forecast_,
                      input.obstacles != nullptr ? *input.obstacles : kNoObstacles, &peds);
    if (r.non_finite_input) out.mode = PlanMode::kBraking;
    out.v_cmd = r.v_cmd;
    out.omega_cmd = r.omega_cmd;
    out.planned_path = planner_.path();
    return out;
  }

  const SpatiotemporalPlanner& planner() const noexcept { return planner_; }

 private:
  StPlannerAdapterConfig config_;
  TrackHistory tracks_;
  SpatiotemporalPlanner planner_;
  Forecast forecast_{12, 64};
  ConstantVelocityPredictor predictor_;
};

}  // namespace coconav::eval
