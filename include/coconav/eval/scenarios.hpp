// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The simulated crowd scenarios of the paper's Section V-A: a 10 m x 10 m crowd area that the
/// robot crosses bottom -> top, with an opposing, an intersecting or an unstructured pedestrian
/// flow and a few static discs. Geometry and all choices the paper leaves open are documented in
/// docs/evaluation.md; every number here is a member default of ScenarioConfig.
///
/// Coordinates: the crowd area is [0, 10] x [0, 10] m; the robot starts below it (y = -2.5) and
/// its goal lies above it (y = 12.5), both with x drawn in [3, 7], so the straight-line path is
/// 15.0-15.5 m long. Pedestrians keep the density constant: in the two flows a pedestrian that
/// crosses the exit line respawns on the entry line with a new track id; in the unstructured flow
/// a pedestrian that reaches its goal draws a new goal (same id).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/types.hpp"
#include "coconav/eval/crowd_sim.hpp"
#include "coconav/eval/world.hpp"

namespace coconav::eval {

/// Structure of the crowd flow (paper Section V-A).
enum class FlowKind { kOpposing, kIntersecting, kUnstructured };

inline const char* to_string(FlowKind k) noexcept {
  switch (k) {
    case FlowKind::kOpposing:
      return "opposing";
    case FlowKind::kIntersecting:
      return "intersecting";
    case FlowKind::kUnstructured:
      return "unstructured";
  }
  return "unknown";
}

/// Parses "opposing", "intersecting" or "unstructured"; empty on anything else.
inline std::optional<FlowKind> parse_flow(const std::string& s) {
  if (s == "opposing") return FlowKind::kOpposing;
  if (s == "intersecting") return FlowKind::kIntersecting;
  if (s == "unstructured") return FlowKind::kUnstructured;
  return std::nullopt;
}

/// Mid-episode distribution shift of the crowd (paper Table II ablation): from `time_s` on, the
/// preferred speed is multiplied by `speed_factor`, the desired heading wanders as an
/// Ornstein-Uhlenbeck angle (stationary std `heading_noise_rad`, correlation time
/// `heading_noise_tau_s`), and each pedestrian switches to a fresh random goal in the area at
/// Poisson rate `goal_switch_rate_hz`. All three break the constant-velocity assumption.
struct ShiftConfig {
  bool enabled = false;
  double time_s = 10.0;               ///< seconds after the episode start
  double speed_factor = 1.5;          ///< multiplies the preferred speed
  double heading_noise_rad = 0.5;     ///< stationary std of the heading offset, radians
  double heading_noise_tau_s = 2.0;   ///< correlation time of the heading offset, seconds
  double goal_switch_rate_hz = 0.25;  ///< goal switches per pedestrian per second

  void validate() const {
    coconav::detail::require(time_s >= 0.0, "ShiftConfig::time_s", "must be non-negative");
    coconav::detail::require(speed_factor > 0.0, "ShiftConfig::speed_factor", "must be positive");
    coconav::detail::require(heading_noise_rad >= 0.0, "ShiftConfig::heading_noise_rad",
                             "must be non-negative");
    coconav::detail::require(heading_noise_tau_s > 0.0, "ShiftConfig::heading_noise_tau_s",
                             "must be positive");
    coconav::detail::require(goal_switch_rate_hz >= 0.0, "ShiftConfig::goal_switch_rate_hz",
                             "must be non-negative");
  }
};

/// One simulated scenario (geometry, crowd and shift). Sampling (start, goal, obstacles,
/// pedestrians) happens in CrowdWorld from the episode seed.
struct ScenarioConfig {
  FlowKind flow = FlowKind::kOpposing;
  int num_pedestrians = 8;
  double area_size_m = 10.0;      ///< crowd area [0, area] x [0, area], metres
  double start_y_m = -2.5;        ///< robot start line, metres
  double goal_y_m = 12.5;         ///< robot goal line, metres
  double endpoint_x_min_m = 3.0;  ///< start and goal x drawn uniformly in [min, max], metres
  double endpoint_x_max_m = 7.0;
  int num_obstacles = 3;               ///< static discs
  double obstacle_radius_min_m = 0.3;  ///< disc radius drawn uniformly in [min, max]
  double obstacle_radius_max_m = 0.5;
  double obstacle_offset_min_m = 1.0;  ///< disc centre distance from the start-goal line
  double obstacle_offset_max_m = 2.5;
  double obstacle_y_min_m = 2.5;  ///< disc centre y range, metres
  double obstacle_y_max_m = 7.5;
  double obstacle_spacing_m = 2.5;  ///< minimum distance between disc centres, metres
  double pedestrian_radius_m = 0.25;
  double speed_mean_mps = 1.2;  ///< preferred speed ~ N(mean, std) clipped to [lo, hi]
  double speed_std_mps = 0.2;
  double speed_min_mps = 0.6;
  double speed_max_mps = 1.8;
  double lane_margin_m = 1.0;        ///< flow entry points keep this far from the area edges
  double goal_reached_m = 0.5;       ///< pedestrian goal tolerance, metres
  double min_goal_distance_m = 4.0;  ///< unstructured goals are at least this far away
  double spawn_spacing_m = 1.0;      ///< desired centre spacing at (re)spawn, metres
  /// Desired surface clearance to the robot at (re)spawn, metres, > 0: of 20 candidate entry
  /// points the one that best keeps this and the spacing is taken (`--spawn-clearance`).
  double spawn_robot_clearance_m = 1.0;
  /// Flow scenarios: a pedestrian that crosses the exit line closer than this (centre distance,
  /// metres) to the robot keeps walking on, out of the area, and respawns only once it is this
  /// far away, so that nobody vanishes next to the robot (a vanished track within the relevance
  /// radius is a perception exception B_k). 0 (default): respawn on crossing the exit line.
  double exit_clearance_m = 0.0;
  /// The robot's map bounds the crowd area at its sides: segment obstacles on x = 0 and
  /// x = area_size_m, from y = start_y_m - side_wall_overhang_m to goal_y_m +
  /// side_wall_overhang_m, closed by two end walls on those two lines, so that the robot has
  /// to traverse the area (as in the paper's Section V-A) instead of walking around the crowd.
  /// They are part of obstacles(), which the planners, the certifier, the collision metric and
  /// the traces see; the pedestrians do not (in the intersecting flow they enter and leave
  /// through them, as from a crossing corridor). false (default): the open scene, where nothing
  /// stops the robot from leaving the area sideways (docs/evaluation.md, "Side walls").
  bool side_walls = false;
  double side_wall_overhang_m = 1.0;  ///< end walls this far behind start and past goal, m
  double stuck_factor = 3.0;          ///< re-target after stuck_factor * (dist/speed) + 10 s
  bool robot_aware = false;           ///< pedestrians react to the robot (default: blind)
  /// How the pedestrians move: social forces (default, the evaluation's tables) or ORCA
  /// (`--crowd orca`; docs/evaluation.md, "Crowd models").
  CrowdModel crowd_model = CrowdModel::kSocialForce;
  SocialForceConfig social_force;
  OrcaConfig orca;
  ShiftConfig shift;

  void validate() const {
    coconav::detail::require(num_pedestrians >= 0, "ScenarioConfig::num_pedestrians",
                             "must be non-negative");
    coconav::detail::require(area_size_m > 2.0 * lane_margin_m, "ScenarioConfig::area_size_m",
                             "must exceed twice lane_margin_m");
    coconav::detail::require(start_y_m < goal_y_m, "ScenarioConfig::start_y_m",
                             "must be below goal_y_m");
    coconav::detail::require(endpoint_x_min_m <= endpoint_x_max_m,
                             "ScenarioConfig::endpoint_x_min_m",
                             "must not exceed endpoint_x_max_m");
    coconav::detail::require(
        std::isfinite(spawn_robot_clearance_m) && spawn_robot_clearance_m > 0.0,
        "ScenarioConfig::spawn_robot_clearance_m", "must be finite and > 0");
    coconav::detail::require(std::isfinite(exit_clearance_m) && exit_clearance_m >= 0.0,
                             "ScenarioConfig::exit_clearance_m", "must be finite and >= 0");
    coconav::detail::require(std::isfinite(side_wall_overhang_m) && side_wall_overhang_m >= 0.0,
                             "ScenarioConfig::side_wall_overhang_m", "must be finite and >= 0");
    coconav::detail::require(num_obstacles >= 0, "ScenarioConfig::num_obstacles",
                             "must be non-negative");
    coconav::detail::require(
        obstacle_radius_min_m > 0.0 && obstacle_radius_min_m <= obstacle_radius_max_m,
        "ScenarioConfig::obstacle_radius_min_m", "must be in (0, max]");
    coconav::detail::require(
        obstacle_offset_min_m >= 0.0 && obstacle_offset_min_m <= obstacle_offset_max_m,
        "ScenarioConfig::obstacle_offset_min_m", "must be in [0, max]");
    coconav::detail::require(obstacle_y_min_m <= obstacle_y_max_m,
                             "ScenarioConfig::obstacle_y_min_m",
                             "must not exceed obstacle_y_max_m");
    coconav::detail::require(pedestrian_radius_m > 0.0, "ScenarioConfig::pedestrian_radius_m",
                             "must be positive");
    coconav::detail::require(speed_min_mps > 0.0 && speed_min_mps <= speed_max_mps,
                             "ScenarioConfig::speed_min_mps", "must be in (0, speed_max_mps]");
    coconav::detail::require(speed_std_mps >= 0.0, "ScenarioConfig::speed_std_mps", "must be >= 0");
    coconav::detail::require(goal_reached_m > 0.0, "ScenarioConfig::goal_reached_m",
                             "must be positive");
    coconav::detail::require(min_goal_distance_m >= 0.0 && min_goal_distance_m < area_size_m,
                             "ScenarioConfig::min_goal_distance_m", "must be in [0, area_size_m)");
    coconav::detail::require(stuck_factor > 0.0, "ScenarioConfig::stuck_factor",
                             "must be positive");
    social_force.validate();
    orca.validate();
    shift.validate();
  }
};

/// A sampled, running instance of a ScenarioConfig: robot start/goal, obstacles and the crowd.
/// Everything is a function of (config, seed) and of the robot trajectory (respawn clearance,
/// robot-aware forces) only.
class CrowdWorld final : public World {
 public:
  CrowdWorld(const ScenarioConfig& config, std::uint64_t seed)
      : config_(config),
        rng_(mix_seed(seed, 0x5C3A)),
        crowd_(config.social_force, config.crowd_model, config.orca) {
    config_.validate();
    sample_geometry();
    robot_map_ = obstacles_;
    if (config_.side_walls) {
      const double y0 = config_.start_y_m - config_.side_wall_overhang_m;
      const double y1 = config_.goal_y_m + config_.side_wall_overhang_m;
      robot_map_.segments.push_back({Vec2(0.0, y0), Vec2(0.0, y1)});
      robot_map_.segments.push_back({Vec2(area(), y0), Vec2(area(), y1)});
      robot_map_.segments.push_back({Vec2(0.0, y0), Vec2(area(), y0)});
      robot_map_.segments.push_back({Vec2(0.0, y1), Vec2(area(), y1)});
    }
    sample_initial_crowd();
  }

  const ScenarioConfig& config() const noexcept { return config_; }
  const SocialForceCrowd& crowd() const noexcept { return crowd_; }
  SocialForceCrowd& crowd() noexcept { return crowd_; }

  double time_s() const override { return time_s_; }
  /// The robot's map: the static discs, and the side walls when ScenarioConfig::side_walls is
  /// set. The crowd moves among the discs only.
  const StaticObstacles& obstacles() const override { return robot_map_; }
  Vec2 robot_start() const override { return start_; }
  double robot_start_heading() const override {
    const Vec2 d = goal_ - start_;
    return std::atan2(d.y(), d.x());
  }
  Vec2 robot_goal() const override { return goal_; }
  std::unique_ptr<World> clone() const override { return std::make_unique<CrowdWorld>(*this); }
  bool crowd_reacts_to_robot() const override { return config_.robot_aware; }
  /// The discs the pedestrians avoid (the side walls are the robot's only).
  const StaticObstacles* crowd_obstacles() const override { return &obstacles_; }
  /// Number of pedestrians that respawned so far (flow scenarios).
  int respawns() const noexcept { return respawns_; }

  void pedestrians(std::vector<PedestrianObservation>& out) const override {
    out.clear();
    for (const Pedestrian& p : crowd_.pedestrians()) out.push_back({p.id, p.position, p.radius_m});
  }

  void advance(double dt_s, const ExternalAgent& robot) override {
    robot_ = robot;
    const bool shifted = config_.shift.enabled && time_s_ >= config_.shift.time_s;
    if (shifted && !shift_applied_) apply_shift();
    if (shifted) shift_noise(dt_s);
    std::optional<ExternalAgent> aware;
    if (config_.robot_aware) aware = robot;
    crowd_.step(dt_s, obstacles_, aware);
    time_s_ += dt_s;
    for (Pedestrian& p : crowd_.pedestrians()) handle_goal(p);
  }

 private:
  double area() const noexcept { return config_.area_size_m; }

  void sample_geometry() {
    start_ =
        Vec2(rng_.uniform(config_.endpoint_x_min_m, config_.endpoint_x_max_m), config_.start_y_m);
    goal_ =
        Vec2(rng_.uniform(config_.endpoint_x_min_m, config_.endpoint_x_max_m), config_.goal_y_m);
    const Vec2 dir = (goal_ - start_).normalized();
    const Vec2 normal(-dir.y(), dir.x());
    double side = rng_.uniform() < 0.5 ? -1.0 : 1.0;
    for (int i = 0; i < config_.num_obstacles; ++i) {
      for (int attempt = 0; attempt < 100; ++attempt) {
        const double y = rng_.uniform(config_.obstacle_y_min_m, config_.obstacle_y_max_m);
        const double off =
            rng_.uniform(config_.obstacle_offset_min_m, config_.obstacle_offset_max_m);
        const double r = rng_.uniform(config_.obstacle_radius_min_m, config_.obstacle_radius_max_m);
        // Point on the start-goal line at height y, then sideways by `off`.
        const double s = (y - start_.y()) / dir.y();
        const Vec2 c = start_ + s * dir + side * off * normal;
        bool ok = true;
        for (const DiscObstacle& o : obstacles_.discs)
          ok = ok && (o.center - c).norm() >= config_.obstacle_spacing_m;
        if (ok || attempt == 99) {
          obstacles_.discs.push_back({c, r});
          break;
        }
      }
      side = -side;
    }
  }

  double sample_speed() {
    const double v = rng_.normal(config_.speed_mean_mps, config_.speed_std_mps);
    return std::clamp(v, config_.speed_min_mps, config_.speed_max_mps) * speed_scale_;
  }

  /// Centre distance to the nearest obstacle surface (inf without obstacles).
  double obstacle_distance(const Vec2& p) const {
    double d = std::numeric_limits<double>::infinity();
    for (const DiscObstacle& o : obstacles_.discs)
      d = std::min(d, (p - o.center).norm() - o.radius_m);
    for (const SegmentObstacle& s : obstacles_.segments)
      d = std::min(d, distance_to_segment(p, s.a, s.b));
    return d;
  }

  /// Spawn quality: the smallest of the spacing-normalised distances to other pedestrians, to the
  /// robot and to obstacles (>= 1 means every desired spacing holds).
  double spawn_quality(const Vec2& p, const Pedestrian* self) const {
    double q = std::numeric_limits<double>::infinity();
    for (const Pedestrian& o : crowd_.pedestrians()) {
      if (&o == self) continue;
      q = std::min(q, (o.position - p).norm() / config_.spawn_spacing_m);
    }
    const double robot_surface = (robot_.position - p).norm() - 0.35 - config_.pedestrian_radius_m;
    q = std::min(q, robot_surface / config_.spawn_robot_clearance_m);
    q = std::min(q, (obstacle_distance(p) - config_.pedestrian_radius_m) / 0.3);
    return q;
  }

  /// Exit-line goal for a pedestrian entering at `p` (flow scenarios).
  Vec2 exit_goal(const Vec2& p) {
    const double lo = config_.lane_margin_m, hi = area() - config_.lane_margin_m;
    if (config_.flow == FlowKind::kOpposing)
      return Vec2(std::clamp(p.x() + rng_.uniform(-1.0, 1.0), lo, hi), 0.0);
    return Vec2(area(), std::clamp(p.y() + rng_.uniform(-1.0, 1.0), lo, hi));
  }

  /// Random goal in the area at least min_goal_distance_m away from p (unstructured flow, and
  /// goal switching under shift).
  Vec2 random_goal(const Vec2& p) {
    const double lo = 0.5, hi = area() - 0.5;
    Vec2 g = p;
    for (int attempt = 0; attempt < 50; ++attempt) {
      g = Vec2(rng_.uniform(lo, hi), rng_.uniform(lo, hi));
      if ((g - p).norm() >= config_.min_goal_distance_m && obstacle_distance(g) > 0.5) break;
    }
    return g;
  }

  /// Point on the entry line (flows) or anywhere in the area (unstructured).
  Vec2 entry_point() {
    const double lo = config_.lane_margin_m, hi = area() - config_.lane_margin_m;
    switch (config_.flow) {
      case FlowKind::kOpposing:
        return Vec2(rng_.uniform(lo, hi), area());
      case FlowKind::kIntersecting:
        return Vec2(0.0, rng_.uniform(lo, hi));
      case FlowKind::kUnstructured:
        break;
    }
    return Vec2(rng_.uniform(0.5, area() - 0.5), rng_.uniform(0.5, area() - 0.5));
  }

  /// Best of 20 candidate positions drawn by `draw` (first one that meets every spacing).
  template <class Draw>
  Vec2 best_position(Draw draw, const Pedestrian* self) {
    Vec2 best = draw();
    double best_q = spawn_quality(best, self);
    for (int attempt = 1; attempt < 20 && best_q < 1.0; ++attempt) {
      const Vec2 p = draw();
      const double q = spawn_quality(p, self);
      if (q > best_q) best = p, best_q = q;
    }
    return best;
  }

  void init_motion(Pedestrian& p) {
    p.velocity = p.preferred_speed_mps * crowd_.desired_direction(p);
    p.goal_set_time_s = time_s_;
  }

  void sample_initial_crowd() {
    robot_.position = start_;
    auto& peds = crowd_.pedestrians();
    peds.reserve(static_cast<std::size_t>(config_.num_pedestrians));
    for (int i = 0; i < config_.num_pedestrians; ++i) {
      Pedestrian p;
      p.id = next_id_++;
      p.radius_m = config_.pedestrian_radius_m;
      p.preferred_speed_mps = sample_speed();
      // Initially spread over the whole area so that the density is uniform from t = 0.
      const double lo = 0.5, hi = area() - 0.5;
      p.position =
          best_position([&] { return Vec2(rng_.uniform(lo, hi), rng_.uniform(lo, hi)); }, nullptr);
      if (config_.flow == FlowKind::kUnstructured) {
        p.goal = random_goal(p.position);
        p.exit_goal = false;
      } else {
        p.goal = exit_goal(p.position);
        p.exit_goal = true;
      }
      init_motion(p);
      peds.push_back(p);
    }
  }

  bool crossed_exit(const Pedestrian& p) const noexcept {
    if (!p.exit_goal) return false;
    if (config_.flow == FlowKind::kOpposing) return p.position.y() <= 0.0;
    if (config_.flow == FlowKind::kIntersecting) return p.position.x() >= area();
    return false;
  }

  void handle_goal(Pedestrian& p) {
    const double dist = (p.goal - p.position).norm();
    const bool reached = dist <= config_.goal_reached_m || crossed_exit(p);
    // exit_goal is set only in the flow scenarios.
    if (reached && p.exit_goal && config_.exit_clearance_m > 0.0 &&
        (robot_.position - p.position).norm() < config_.exit_clearance_m) {
      // Walk on out of the area (the goal stays 2 m ahead along the flow) until far enough from
      // the robot; the goal time is renewed so that the walk is not taken for being stuck.
      p.goal =
          p.position + (config_.flow == FlowKind::kOpposing ? Vec2(0.0, -2.0) : Vec2(2.0, 0.0));
      p.goal_set_time_s = time_s_;
      return;
    }
    const double allowed =
        config_.stuck_factor * (config_.min_goal_distance_m + area()) / p.preferred_speed_mps +
        10.0;
    const bool stuck = time_s_ - p.goal_set_time_s > allowed;
    if (!reached && !stuck) return;
    if (config_.flow != FlowKind::kUnstructured && (p.exit_goal || stuck)) {
      respawn(p);
      return;
    }
    // Unstructured flow, or a switched goal reached in a flow: draw the next goal.
    if (config_.flow == FlowKind::kUnstructured) {
      p.goal = random_goal(p.position);
      p.exit_goal = false;
    } else {
      p.goal = exit_goal(p.position);
      p.exit_goal = true;
    }
    p.goal_set_time_s = time_s_;
  }

  void respawn(Pedestrian& p) {
    p.id = next_id_++;
    ++respawns_;
    p.preferred_speed_mps = sample_speed();
    p.heading_offset_rad = 0.0;
    p.position = best_position([&] { return entry_point(); }, &p);
    p.goal = exit_goal(p.position);
    p.exit_goal = true;
    init_motion(p);
  }

  void apply_shift() {
    shift_applied_ = true;
    speed_scale_ = config_.shift.speed_factor;
    for (Pedestrian& p : crowd_.pedestrians()) p.preferred_speed_mps *= speed_scale_;
  }

  /// Ornstein-Uhlenbeck heading offsets and Poisson goal switches (exact OU discretisation).
  void shift_noise(double dt_s) {
    const ShiftConfig& s = config_.shift;
    const double a = std::exp(-dt_s / s.heading_noise_tau_s);
    const double b = s.heading_noise_rad * std::sqrt(1.0 - a * a);
    const double p_switch = 1.0 - std::exp(-s.goal_switch_rate_hz * dt_s);
    for (Pedestrian& p : crowd_.pedestrians()) {
      p.heading_offset_rad = a * p.heading_offset_rad + b * rng_.normal();
      if (rng_.uniform() < p_switch) {
        p.goal = random_goal(p.position);
        p.exit_goal = false;
        p.goal_set_time_s = time_s_;
      }
    }
  }

  ScenarioConfig config_;
  Rng rng_;
  SocialForceCrowd crowd_;
  StaticObstacles obstacles_;  // what the crowd moves among
  StaticObstacles robot_map_;  // obstacles_ and the side walls: obstacles()
  Vec2 start_ = Vec2::Zero();
  Vec2 goal_ = Vec2::Zero();
  ExternalAgent robot_;
  double time_s_ = 0.0;
  double speed_scale_ = 1.0;
  bool shift_applied_ = false;
  TrackId next_id_ = 1;
  int respawns_ = 0;
};

}  // namespace coconav::eval
