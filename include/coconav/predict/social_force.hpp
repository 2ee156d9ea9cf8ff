// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// An interaction-aware predictor: the tracked pedestrians rolled forward together under social
/// forces (Helbing and Molnar, 1995) among themselves, from the static obstacles and from the
/// robot, each one relaxing towards a desired velocity estimated from its own track history.

#include <cmath>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/predict/predictor.hpp"

namespace coconav {

/// Parameters of SocialForcePredictor. Accelerations in m/s^2, lengths in m, times in s.
///
/// Pedestrian i, with velocity v_i and desired velocity v_i^0, accelerates by
///   a_i = (v_i^0 - v_i) / relaxation_time_s
///       + sum_j  g_ij A_p w(phi_ij) exp((R_i + R_j - d_ij) / B_p) n_ji  (other pedestrians)
///       +        g_ir A_r w(phi_ir) exp((R_i + R_r - d_ir) / B_r) n_ri  (the robot, when set)
///       + sum_o  A_o exp((R_i - d_io) / B_o) n_oi                       (discs and segments)
/// with d the centre distance (to the disc's rim, or to the segment), n the unit vector pointing
/// from the source to i, and the field-of-view weight w(phi) = lambda + (1 - lambda)
/// (1 + cos phi) / 2, phi the angle between i's heading and the direction to the source.
/// g = clamp(closing speed / closing_speed_scale_mps, 0, 1) gates the moving sources: only
/// sources approaching i push it. Sources beyond interaction_range_m are ignored.
struct SocialForceConfig {
  int history_length = 8;      ///< L: newest points used for the desired velocity (steps), >= 2
  int horizon = 12;            ///< H: forecast steps, >= 1
  double dt_s = 0.4;           ///< planning step, s, > 0 (must equal the planner's dynamics dt)
  int max_pedestrians = 64;    ///< tracks forecast per call (scratch size), >= 1
  double max_substep_s = 0.2;  ///< longest integration sub-step, s, > 0
  /// Points of the newest history used for the initial velocity v_i(0): 2 is the newest
  /// displacement, as the constant-velocity baseline of the ETH/UCY benchmark. >= 2.
  int velocity_points = 2;
  double relaxation_time_s = 30.0;  ///< time to relax towards v^0, s, > 0 (see docs/prediction.md)
  /// Below this speed of the history-average velocity the pedestrian stands (v(0) = v^0 = 0),
  /// m/s, >= 0. Tracker jitter of a standing person must not become a walk.
  double standing_speed_mps = 0.08;
  /// Pedestrian-pedestrian and robot forces are scaled by clamp(closing speed /
  /// closing_speed_scale_mps, 0, 1): people walking side by side or apart do not push each
  /// other (groups), people on a collision course do. m/s, > 0.
  double closing_speed_scale_mps = 0.5;
  double ped_strength_mps2 = 0.2;       ///< A_p, >= 0
  double ped_range_m = 0.3;             ///< B_p, > 0
  double robot_strength_mps2 = 1.0;     ///< A_r, >= 0 (0: robot-blind)
  double robot_range_m = 0.3;           ///< B_r, > 0
  double robot_radius_m = 0.3;          ///< R_r, >= 0
  double obstacle_strength_mps2 = 2.0;  ///< A_o, >= 0
  double obstacle_range_m = 0.2;        ///< B_o, > 0
  double field_of_view_weight = 0.35;   ///< lambda in [0, 1]: weight of sources behind
  double interaction_range_m = 3.0;     ///< sources farther than this are ignored, > 0
  /// Speed cap: speed_limit_factor times the larger of |v(0)| and |v^0|, at least
  /// min_speed_limit_mps, so that a force cannot launch anybody. > 0.
  double speed_limit_factor = 1.3;
  double min_speed_limit_mps = 0.5;  ///< > 0

  /// @throws ConfigError naming the field.
  void validate() const {
    using detail::require;
    require(history_length >= 2, "SocialForceConfig::history_length", "must be at least 2");
    require(horizon >= 1, "SocialForceConfig::horizon", "must be at least 1");
    require(std::isfinite(dt_s) && dt_s > 0.0, "SocialForceConfig::dt_s",
            "must be finite and positive");
    require(max_pedestrians >= 1, "SocialForceConfig::max_pedestrians", "must be at least 1");
    require(std::isfinite(max_substep_s) && max_substep_s > 0.0, "SocialForceConfig::max_substep_s",
            "must be finite and positive");
    require(velocity_points >= 2, "SocialForceConfig::velocity_points", "must be at least 2");
    require(std::isfinite(relaxation_time_s) && relaxation_time_s > 0.0,
            "SocialForceConfig::relaxation_time_s", "must be finite and positive");
    require(std::isfinite(standing_speed_mps) && standing_speed_mps >= 0.0,
            "SocialForceConfig::standing_speed_mps", "must be finite and non-negative");
    require(std::isfinite(closing_speed_scale_mps) && closing_speed_scale_mps > 0.0,
            "SocialForceConfig::closing_speed_scale_mps", "must be finite and positive");
    require(std::isfinite(ped_strength_mps2) && ped_strength_mps2 >= 0.0,
            "SocialForceConfig::ped_strength_mps2", "must be finite and non-negative");
    require(std::isfinite(ped_range_m) && ped_range_m > 0.0, "SocialForceConfig::ped_range_m",
            "must be finite and positive");
    require(std::isfinite(robot_strength_mps2) && robot_strength_mps2 >= 0.0,
            "SocialForceConfig::robot_strength_mps2", "must be finite and non-negative");
    require(std::isfinite(robot_range_m) && robot_range_m > 0.0, "SocialForceConfig::robot_range_m",
            "must be finite and positive");
    require(std::isfinite(robot_radius_m) && robot_radius_m >= 0.0,
            "SocialForceConfig::robot_radius_m", "must be finite and non-negative");
    require(std::isfinite(obstacle_strength_mps2) && obstacle_strength_mps2 >= 0.0,
            "SocialForceConfig::obstacle_strength_mps2", "must be finite and non-negative");
    require(std::isfinite(obstacle_range_m) && obstacle_range_m > 0.0,
            "SocialForceConfig::obstacle_range_m", "must be finite and positive");
    require(field_of_view_weight >= 0.0 && field_of_view_weight <= 1.0,
            "SocialForceConfig::field_of_view_weight", "must be in [0, 1]");
    require(std::isfinite(interaction_range_m) && interaction_range_m > 0.0,
            "SocialForceConfig::interaction_range_m", "must be finite and positive");
    require(std::isfinite(speed_limit_factor) && speed_limit_factor > 0.0,
            "SocialForceConfig::speed_limit_factor", "must be finite and positive");
    require(std::isfinite(min_speed_limit_mps) && min_speed_limit_mps > 0.0,
            "SocialForceConfig::min_speed_limit_mps", "must be finite and positive");
  }
};

/// Social-force roll-out of every tracked pedestrian (see SocialForceConfig for the model).
///
/// Per track i with m = min(length(i), L) stored points:
/// - initial velocity v_i(0) = (y_0 - y_{c-1}) / ((c - 1) dt), c = min(m, velocity_points);
/// - desired velocity v_i^0 = (y_0 - y_{m-1}) / ((m - 1) dt), the history average, set to zero
///   when slower than standing_speed_mps; nothing the tracker does not see (goals, preferred
///   speeds) is used;
/// - m == 1: no velocity is known; the pedestrian starts at rest and wants to stand.
/// All tracks are integrated together with semi-implicit Euler sub-steps of at most
/// max_substep_s; the forecast is the position at the end of each planning step.
///
/// The robot, when given, is a moving source: `set_robot_state()` (current position and
/// velocity, extrapolated at constant velocity) or `set_robot_rollout()` (the last executed
/// roll-out, advanced by the steps elapsed since it was planned). It stays set until replaced
/// or `clear_robot()`. Static obstacles: `set_obstacles()` (non-owning pointer).
///
/// Returns false like ConstantVelocityPredictor: when `out.horizon() != H` (out untouched),
/// or when the history holds more tracks than `out.capacity()` or max_pedestrians (then the
/// first ones, in history order, are forecast, interacting among themselves only).
/// Allocates only in the constructor. Cost: O(H * substeps * n^2) for n tracks.
class SocialForcePredictor {
 public:
  SocialForcePredictor() : SocialForcePredictor(SocialForceConfig{}) {}
  /// @throws ConfigError when `config` is invalid.
  explicit SocialForcePredictor(const SocialForceConfig& config) : config_(config) {
    config_.validate();
    const auto n = static_cast<std::size_t>(config_.max_pedestrians);
    pos_.assign(n, Vec2::Zero());
    vel_.assign(n, Vec2::Zero());
    desired_.assign(n, Vec2::Zero());
    acc_.assign(n, Vec2::Zero());
    heading_.assign(n, Vec2::Zero());
    radius_.assign(n, 0.0);
    speed_limit_.assign(n, 0.0);
    robot_path_.assign(static_cast<std::size_t>(config_.horizon) + 1, Vec2::Zero());
  }

  const SocialForceConfig& config() const noexcept { return config_; }

  /// The robot at position `position_m` moving at `velocity_mps` (world frame), assumed to keep
  /// that velocity over the horizon. Call before the predictor, every cycle it changes.
  void set_robot_state(const Vec2& position_m, const Vec2& velocity_mps) noexcept {
    for (int tau = 0; tau <= config_.horizon; ++tau)
      robot_path_[us(tau)] = position_m + (tau * config_.dt_s) * velocity_mps;
    has_robot_ = position_m.allFinite() && velocity_mps.allFinite();
  }

  /// The robot following `rollout` (positions[t] at t planning steps after it was planned),
  /// planned `steps_elapsed` >= 0 cycles ago: at forecast step tau the robot is at
  /// positions[tau + steps_elapsed], held at the last position beyond the roll-out's end.
  void set_robot_rollout(const Rollout& rollout, int steps_elapsed = 1) noexcept {
    const int last = static_cast<int>(rollout.positions.size()) - 1;
    has_robot_ = last >= 0 && steps_elapsed >= 0;
    if (!has_robot_) return;
    for (int tau = 0; tau <= config_.horizon; ++tau) {
      const int t = tau + steps_elapsed < last ? tau + steps_elapsed : last;
      robot_path_[us(tau)] = rollout.positions[us(t)];
      if (!robot_path_[us(tau)].allFinite()) has_robot_ = false;
    }
  }

  /// Robot-blind from now on.
  void clear_robot() noexcept { has_robot_ = false; }
  bool has_robot() const noexcept { return has_robot_; }

  /// Static obstacles repelling the pedestrians (nullptr: none). Not copied: the caller keeps
  /// `obstacles` alive and unchanged while the predictor uses it.
  void set_obstacles(const StaticObstacles* obstacles) noexcept { obstacles_ = obstacles; }

  bool operator()(const TrackHistory& tracks, Forecast& out) noexcept {
    if (out.horizon() != config_.horizon) return false;
    bool complete = true;
    const int n = detail::forecastable_tracks(tracks, out, config_.max_pedestrians, complete);
    const double dt = config_.dt_s;
    for (int i = 0; i < n; ++i) initialise(tracks, i);

    const int substeps = static_cast<int>(std::ceil(dt / config_.max_substep_s - 1e-9));
    const double h = dt / substeps;
    int first = out.size();
    for (int i = 0; i < n; ++i) out.add(tracks.id(i), tracks.radius(i));
    for (int tau = 1; tau <= config_.horizon; ++tau) {
      for (int s = 0; s < substeps; ++s) {
        const double frac = static_cast<double>(s) / substeps;  // within step tau - 1 -> tau
        step(n, h, frac, tau);
      }
      for (int i = 0; i < n; ++i) out.at(first + i, tau) = pos_[us(i)];
    }
    detail::replace_non_finite_forecasts(tracks, out, first, n);
    return complete;
  }

 private:
  static std::size_t us(int v) noexcept { return static_cast<std::size_t>(v); }

  void initialise(const TrackHistory& tracks, int i) noexcept {
    const double dt = config_.dt_s;
    const int m =
        tracks.length(i) < config_.history_length ? tracks.length(i) : config_.history_length;
    const Vec2& y0 = tracks.position(i, 0);
    pos_[us(i)] = y0;
    radius_[us(i)] = tracks.radius(i);
    Vec2 v0 = Vec2::Zero();
    Vec2 vd = Vec2::Zero();
    if (m > 1) {
      const int c = m < config_.velocity_points ? m : config_.velocity_points;
      v0 = (y0 - tracks.position(i, c - 1)) / ((c - 1) * dt);
      vd = (y0 - tracks.position(i, m - 1)) / ((m - 1) * dt);
      if (vd.norm() < config_.standing_speed_mps) {  // standing: jitter is not a velocity
        vd.setZero();
        v0.setZero();
      }
    }
    vel_[us(i)] = v0;
    desired_[us(i)] = vd;
    const double top = v0.norm() > vd.norm() ? v0.norm() : vd.norm();
    const double limit = config_.speed_limit_factor * top;
    speed_limit_[us(i)] = limit > config_.min_speed_limit_mps ? limit : config_.min_speed_limit_mps;
  }

  /// Field-of-view weight of a source in direction `to_source` (unit) for heading `e` (unit
  /// or zero: a pedestrian without heading weighs every direction fully).
  double fov(const Vec2& e, const Vec2& to_source) const noexcept {
    if (e.x() == 0.0 && e.y() == 0.0) return 1.0;
    const double lambda = config_.field_of_view_weight;
    return lambda + (1.0 - lambda) * 0.5 * (1.0 + e.dot(to_source));
  }

  /// One sub-step of length h; `frac` in [0, 1) locates its start within planning step tau.
  void step(int n, double h, double frac, int tau) noexcept {
    const SocialForceConfig& c = config_;
    const double range2 = c.interaction_range_m * c.interaction_range_m;
    for (int i = 0; i < n; ++i) {
      const Vec2& v = vel_[us(i)];
      const double speed = v.norm();
      heading_[us(i)] = speed > 1e-9 ? Vec2(v / speed) : Vec2(Vec2::Zero());
      acc_[us(i)] = (desired_[us(i)] - v) / c.relaxation_time_s;
    }
    if (c.ped_strength_mps2 > 0.0) {
      for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) {
          const Vec2 r = pos_[us(i)] - pos_[us(j)];  // from j to i
          const double d2 = r.squaredNorm();
          if (d2 > range2 || d2 <= 0.0) continue;
          const double d = std::sqrt(d2);
          const Vec2 nji = r / d;
          const double closing = -(vel_[us(i)] - vel_[us(j)]).dot(nji);
          if (closing <= 0.0) continue;
          const double gate =
              closing < c.closing_speed_scale_mps ? closing / c.closing_speed_scale_mps : 1.0;
          const double mag = gate * c.ped_strength_mps2 *
                             std::exp((radius_[us(i)] + radius_[us(j)] - d) / c.ped_range_m);
          acc_[us(i)] += (mag * fov(heading_[us(i)], -nji)) * nji;
          acc_[us(j)] -= (mag * fov(heading_[us(j)], nji)) * nji;
        }
      }
    }
    if (has_robot_ && c.robot_strength_mps2 > 0.0) {
      const Vec2 robot = (1.0 - frac) * robot_path_[us(tau - 1)] + frac * robot_path_[us(tau)];
      for (int i = 0; i < n; ++i) {
        const Vec2 r = pos_[us(i)] - robot;
        const double d2 = r.squaredNorm();
        if (d2 > range2 || d2 <= 0.0) continue;
        const double d = std::sqrt(d2);
        const Vec2 nri = r / d;
        const Vec2 robot_vel = (robot_path_[us(tau)] - robot_path_[us(tau - 1)]) / config_.dt_s;
        const double closing = -(vel_[us(i)] - robot_vel).dot(nri);
        if (closing <= 0.0) continue;
        const double gate =
            closing < c.closing_speed_scale_mps ? closing / c.closing_speed_scale_mps : 1.0;
        const double mag = gate * c.robot_strength_mps2 *
                           std::exp((radius_[us(i)] + c.robot_radius_m - d) / c.robot_range_m);
        acc_[us(i)] += (mag * fov(heading_[us(i)], -nri)) * nri;
      }
    }
    if (obstacles_ != nullptr && c.obstacle_strength_mps2 > 0.0) {
      for (int i = 0; i < n; ++i) {
        const Vec2& p = pos_[us(i)];
        for (const DiscObstacle& o : obstacles_->discs) {
          const Vec2 r = p - o.center;
          const double dc = r.norm();
          if (dc <= 0.0 || dc - o.radius_m > c.interaction_range_m) continue;
          repel(i, r / dc, dc - o.radius_m);
        }
        for (const SegmentObstacle& s : obstacles_->segments) {
          const Vec2 ab = s.b - s.a;
          const double len2 = ab.squaredNorm();
          double t = len2 > 0.0 ? (p - s.a).dot(ab) / len2 : 0.0;
          t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
          const Vec2 r = p - (s.a + t * ab);
          const double d = r.norm();
          if (d <= 0.0 || d > c.interaction_range_m) continue;
          repel(i, r / d, d);
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      Vec2& v = vel_[us(i)];
      v += h * acc_[us(i)];
      const double speed = v.norm();
      if (speed > speed_limit_[us(i)]) v *= speed_limit_[us(i)] / speed;
      pos_[us(i)] += h * v;
    }
  }

  /// Obstacle force on pedestrian i: `normal` points from the obstacle to i, `distance` is
  /// the gap to the obstacle's surface (metres).
  void repel(int i, const Vec2& normal, double distance) noexcept {
    const double mag = config_.obstacle_strength_mps2 *
                       std::exp((radius_[us(i)] - distance) / config_.obstacle_range_m);
    acc_[us(i)] += mag * normal;
  }

  SocialForceConfig config_;
  std::vector<Vec2> pos_, vel_, desired_, acc_, heading_;
  std::vector<double> radius_, speed_limit_;
  std::vector<Vec2> robot_path_;  ///< robot position at forecast steps 0..H
  bool has_robot_ = false;
  const StaticObstacles* obstacles_ = nullptr;
};

static_assert(is_predictor_v<SocialForcePredictor>,
              "SocialForcePredictor must satisfy the predictor contract");
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
static_assert(PredictorFor<SocialForcePredictor>,
              "SocialForcePredictor must satisfy the predictor contract");
#endif

}  // namespace coconav
