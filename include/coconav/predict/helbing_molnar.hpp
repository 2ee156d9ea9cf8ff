// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// A model-based predictor for crowds that follow Helbing and Molnar's social-force model
/// (1995): the tracked pedestrians are rolled forward together under the model's elliptical
/// pedestrian repulsion, its obstacle repulsion and, optionally, a repulsion from the robot;
/// each pedestrian's desired velocity is recovered from its own recent track by inverting the
/// model's equation of motion.

#include <cmath>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/predict/predictor.hpp"

namespace coconav {

/// Parameters of HelbingMolnarPredictor. Lengths in m, times in s, V0 and U0 in m^2/s^2.
///
/// Pedestrian a, at r_a with velocity v_a and desired velocity w_a, accelerates by
///   dv_a/dt = (w_a - v_a) / relaxation_time_s
///           + sum_b  f(r_a - r_b, v_b) weighted by the field of view   (other pedestrians)
///           + f(r_a - r_robot, v_robot) weighted likewise                (robot, robot_v0 > 0)
///           + sum_o  (U0 / R) exp(-d_ao / R) n_oa                        (discs and segments)
/// with f = -grad V0 exp(-b / sigma), b the semi-minor axis of the ellipse through r_a with foci
/// r_b and r_b + v_b step_time_s (Helbing and Molnar's Eq. 4), d_ao the distance from a's
/// centre to the obstacle's surface, and the field-of-view weight 1 for sources within
/// fov_deg / 2 of w_a's direction and out_of_view_factor otherwise. Speeds are capped at
/// speed_cap_factor |w_a|. The defaults are the model's published values (the `socialforce`
/// package), which are also those of the project's crowd simulator.
///
/// Desired velocity: over the newest `inversion_intervals` intervals of the track, the observed
/// acceleration a_obs = (v_after - v_before) / dt and the forces on the observed state give
/// w = v_before + relaxation_time_s (a_obs - forces); the estimate is their mean. Only the
/// tracker's positions are used (no goals, no preferred speeds). A track with two points keeps
/// its velocity (w = v); a track with one point stands.
struct HelbingMolnarConfig {
  int horizon = 12;                 ///< H, forecast steps, >= 1
  double dt_s = 0.4;                ///< planning step, s, > 0 (the planner's dynamics dt)
  int max_pedestrians = 64;         ///< tracks forecast per call (scratch size), >= 1
  double max_substep_s = 0.2;       ///< longest integration sub-step, s, > 0
  int inversion_intervals = 2;      ///< intervals averaged for the desired velocity, >= 1
  double relaxation_time_s = 0.5;   ///< tau of the driving term, s, > 0
  double ped_v0_m2ps2 = 2.1;        ///< pedestrian repulsion strength V0, >= 0
  double ped_sigma_m = 0.3;         ///< pedestrian repulsion range sigma, m, > 0
  double step_time_s = 0.4;         ///< time scale of the source's step in the ellipse, s, >= 0
  double obstacle_u0_m2ps2 = 10.0;  ///< obstacle repulsion strength U0, >= 0
  double obstacle_r_m = 0.2;        ///< obstacle repulsion range R, m, > 0
  double fov_deg = 200.0;           ///< full field-of-view angle, degrees, in (0, 360]
  double out_of_view_factor = 0.5;  ///< weight of sources outside the field of view, [0, 1]
  double speed_cap_factor = 1.3;    ///< speed cap as a multiple of |w|, >= 1
  /// Robot repulsion strength (the robot as one more pedestrian, V0 and sigma as above):
  /// 0 (default) for pedestrians who do not react to the robot; ped_v0_m2ps2 when they treat
  /// it as one more walker.
  double robot_v0_m2ps2 = 0.0;
  /// Pedestrian and robot sources farther than this are ignored, m, > 0. At 3 m the default
  /// repulsion is below 0.003 m/s^2; the cut saves most of the cost in sparse crowds.
  double interaction_range_m = 3.0;

  /// @throws ConfigError naming the field.
  void validate() const {
    using detail::require;
    const auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
    const auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
    require(horizon >= 1, "HelbingMolnarConfig::horizon", "must be at least 1");
    require(pos(dt_s), "HelbingMolnarConfig::dt_s", "must be finite and positive");
    require(max_pedestrians >= 1, "HelbingMolnarConfig::max_pedestrians", "must be at least 1");
    require(pos(max_substep_s), "HelbingMolnarConfig::max_substep_s",
            "must be finite and positive");
    require(inversion_intervals >= 1 && inversion_intervals <= 16,
            "HelbingMolnarConfig::inversion_intervals", "must be in [1, 16]");
    require(pos(relaxation_time_s), "HelbingMolnarConfig::relaxation_time_s",
            "must be finite and positive");
    require(nonneg(ped_v0_m2ps2), "HelbingMolnarConfig::ped_v0_m2ps2",
            "must be finite and non-negative");
    require(pos(ped_sigma_m), "HelbingMolnarConfig::ped_sigma_m", "must be finite and positive");
    require(nonneg(step_time_s), "HelbingMolnarConfig::step_time_s",
            "must be finite and non-negative");
    require(nonneg(obstacle_u0_m2ps2), "HelbingMolnarConfig::obstacle_u0_m2ps2",
            "must be finite and non-negative");
    require(pos(obstacle_r_m), "HelbingMolnarConfig::obstacle_r_m", "must be finite and positive");
    require(fov_deg > 0.0 && fov_deg <= 360.0, "HelbingMolnarConfig::fov_deg",
            "must be in (0, 360]");
    require(out_of_view_factor >= 0.0 && out_of_view_factor <= 1.0,
            "HelbingMolnarConfig::out_of_view_factor", "must be in [0, 1]");
    require(std::isfinite(speed_cap_factor) && speed_cap_factor >= 1.0,
            "HelbingMolnarConfig::speed_cap_factor", "must be finite and at least 1");
    require(nonneg(robot_v0_m2ps2), "HelbingMolnarConfig::robot_v0_m2ps2",
            "must be finite and non-negative");
    require(pos(interaction_range_m), "HelbingMolnarConfig::interaction_range_m",
            "must be finite and positive");
  }
};

/// Helbing-Molnar roll-out of every tracked pedestrian (see HelbingMolnarConfig).
///
/// The robot, when its repulsion is on, is given every cycle by `set_robot_state()` (current
/// position and velocity); the predictor keeps the last inversion_intervals + 1 of them for the
/// inversion and extrapolates the robot at constant velocity over the horizon. Static
/// obstacles: `set_obstacles()` (non-owning pointer; give it the obstacles the pedestrians
/// avoid, not a robot-only map).
///
/// Returns false like ConstantVelocityPredictor: when `out.horizon() != H` (out untouched), or
/// when the history holds more tracks than `out.capacity()` or max_pedestrians (then the first
/// ones, in history order, are forecast, interacting among themselves only). A non-finite
/// state (possible only from non-finite robot or obstacle inputs) gives that track its
/// constant-velocity forecast. Allocates only in the constructor. Cost
/// O((H * substeps + inversion_intervals) * n^2) for n tracks (pairs beyond
/// interaction_range_m cost a distance test only).
class HelbingMolnarPredictor {
 public:
  HelbingMolnarPredictor() : HelbingMolnarPredictor(HelbingMolnarConfig{}) {}
  /// @throws ConfigError when `config` is invalid.
  explicit HelbingMolnarPredictor(const HelbingMolnarConfig& config) : config_(config) {
    config_.validate();
    const auto n = us(config_.max_pedestrians);
    pos_.assign(n, Vec2::Zero());
    vel_.assign(n, Vec2::Zero());
    desired_.assign(n, Vec2::Zero());
    dir_.assign(n, Vec2::Zero());
    acc_.assign(n, Vec2::Zero());
    valid_.assign(n, 0);
    count_.assign(n, 0);
    robot_pos_.assign(us(config_.inversion_intervals) + 2, Vec2::Zero());
    robot_vel_.assign(us(config_.inversion_intervals) + 2, Vec2::Zero());
    cos_half_fov_ = std::cos(0.5 * config_.fov_deg * 3.14159265358979323846 / 180.0);
  }

  const HelbingMolnarConfig& config() const noexcept { return config_; }

  /// The robot now (world frame, m and m/s). Call once per cycle, before the predictor; lag l
  /// of the inversion uses the state given l calls ago.
  void set_robot_state(const Vec2& position_m, const Vec2& velocity_mps) noexcept {
    for (std::size_t l = robot_pos_.size() - 1; l > 0; --l) {
      robot_pos_[l] = robot_pos_[l - 1];
      robot_vel_[l] = robot_vel_[l - 1];
    }
    robot_pos_[0] = position_m;
    robot_vel_[0] = velocity_mps;
    const bool finite = position_m.allFinite() && velocity_mps.allFinite();
    robot_states_ = finite
                        ? (robot_states_ < static_cast<int>(robot_pos_.size()) ? robot_states_ + 1
                                                                               : robot_states_)
                        : 0;
  }
  /// Forgets the robot (no robot force until the next set_robot_state()).
  void clear_robot() noexcept { robot_states_ = 0; }

  /// Obstacles the pedestrians avoid (nullptr: none). Not copied.
  void set_obstacles(const StaticObstacles* obstacles) noexcept { obstacles_ = obstacles; }

  bool operator()(const TrackHistory& tracks, Forecast& out) noexcept {
    if (out.horizon() != config_.horizon) return false;
    bool complete = true;
    const int n = detail::forecastable_tracks(tracks, out, config_.max_pedestrians, complete);
    const double dt = config_.dt_s;
    estimate_desired(tracks, n);
    for (int i = 0; i < n; ++i) {
      pos_[us(i)] = tracks.position(i, 0);
      vel_[us(i)] = tracks.length(i) > 1
                        ? Vec2((tracks.position(i, 0) - tracks.position(i, 1)) / dt)
                        : Vec2(Vec2::Zero());
    }
    const int substeps = static_cast<int>(std::ceil(dt / config_.max_substep_s - 1e-9));
    const double h = dt / substeps;
    const bool robot = has_robot(0);
    const int first = out.size();
    for (int i = 0; i < n; ++i) out.add(tracks.id(i), tracks.radius(i));
    for (int tau = 1; tau <= config_.horizon; ++tau) {
      for (int s = 0; s < substeps; ++s) {
        const double t = ((tau - 1) + static_cast<double>(s) / substeps) * dt;
        const Vec2 rp = robot_pos_[0] + t * robot_vel_[0];
        for (int i = 0; i < n; ++i) {
          acc_[us(i)] = (desired_[us(i)] - vel_[us(i)]) / config_.relaxation_time_s +
                        forces(i, n, pos_, vel_, dir_[us(i)], nullptr, robot, rp, robot_vel_[0]);
        }
        for (int i = 0; i < n; ++i) {
          Vec2& v = vel_[us(i)];
          v += h * acc_[us(i)];
          const double limit = config_.speed_cap_factor * desired_[us(i)].norm();
          const double speed = v.norm();
          if (speed > limit) v *= speed > 0.0 ? limit / speed : 0.0;
          pos_[us(i)] += h * v;
        }
      }
      for (int i = 0; i < n; ++i) out.at(first + i, tau) = pos_[us(i)];
    }
    detail::replace_non_finite_forecasts(tracks, out, first, n);
    return complete;
  }

  /// The desired velocity w of track i (m/s) estimated by the last call (i < tracks forecast).
  const Vec2& desired_velocity(int i) const noexcept { return desired_[us(i)]; }

 private:
  static std::size_t us(int v) noexcept { return static_cast<std::size_t>(v); }

  bool has_robot(int lag) const noexcept {
    return config_.robot_v0_m2ps2 > 0.0 && robot_states_ > lag;
  }

  /// Repulsion on an agent at r_a from a source at r_b moving with v_b: -grad V0 exp(-b/sigma).
  Vec2 pair(const Vec2& r_a, const Vec2& r_b, const Vec2& v_b, double v0) const noexcept {
    constexpr double kMin = 1e-3;
    const Vec2 r = r_a - r_b;
    const Vec2 s = v_b * config_.step_time_s;
    const double n1_raw = r.norm();
    const Vec2 n1 = n1_raw > kMin ? Vec2(r / n1_raw) : Vec2(1.0, 0.0);
    const double n1_len = n1_raw > kMin ? n1_raw : kMin;
    const Vec2 rs = r - s;
    const double n2_raw = rs.norm();
    const Vec2 n2 = n2_raw > kMin ? Vec2(rs / n2_raw) : n1;
    const double n2_len = n2_raw > kMin ? n2_raw : kMin;
    const double sum = n1_len + n2_len;
    const double b2 = 0.25 * (sum * sum - s.squaredNorm());
    const double b = std::sqrt(b2 > kMin * kMin ? b2 : kMin * kMin);
    return (v0 / config_.ped_sigma_m) * std::exp(-b / config_.ped_sigma_m) *
           (sum * (n1 + n2) / (4.0 * b));
  }

  double view(const Vec2& e, const Vec2& f) const noexcept {
    const double fn = f.norm();
    if (fn <= 0.0 || e.squaredNorm() <= 0.0) return 1.0;
    return (-f).dot(e) >= fn * cos_half_fov_ ? 1.0 : config_.out_of_view_factor;
  }

  /// Every force but the driving term on agent i of the state (p, v), with i's desired
  /// direction e (unit or zero). `valid` (or nullptr: all) masks the sources.
  Vec2 forces(int i, int n, const std::vector<Vec2>& p, const std::vector<Vec2>& v, const Vec2& e,
              const std::vector<char>* valid, bool robot, const Vec2& robot_p,
              const Vec2& robot_v) const noexcept {
    Vec2 a = Vec2::Zero();
    const double range2 = config_.interaction_range_m * config_.interaction_range_m;
    if (config_.ped_v0_m2ps2 > 0.0) {
      for (int j = 0; j < n; ++j) {
        if (j == i || (valid != nullptr && (*valid)[us(j)] == 0)) continue;
        if ((p[us(i)] - p[us(j)]).squaredNorm() > range2) continue;
        const Vec2 f = pair(p[us(i)], p[us(j)], v[us(j)], config_.ped_v0_m2ps2);
        a += view(e, f) * f;
      }
    }
    if (robot && (p[us(i)] - robot_p).squaredNorm() <= range2) {
      const Vec2 f = pair(p[us(i)], robot_p, robot_v, config_.robot_v0_m2ps2);
      a += view(e, f) * f;
    }
    if (obstacles_ != nullptr && config_.obstacle_u0_m2ps2 > 0.0) {
      const double k = config_.obstacle_u0_m2ps2 / config_.obstacle_r_m;
      const Vec2& r = p[us(i)];
      for (const DiscObstacle& o : obstacles_->discs) {
        const Vec2 d = r - o.center;
        const double nd = d.norm();
        const Vec2 dir = nd > 1e-9 ? Vec2(d / nd) : Vec2(1.0, 0.0);
        const double gap = nd - o.radius_m > 1e-3 ? nd - o.radius_m : 1e-3;
        a += k * std::exp(-gap / config_.obstacle_r_m) * dir;
      }
      for (const SegmentObstacle& sg : obstacles_->segments) {
        const Vec2 ab = sg.b - sg.a;
        const double len2 = ab.squaredNorm();
        double t = len2 > 0.0 ? (r - sg.a).dot(ab) / len2 : 0.0;
        t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
        const Vec2 d = r - (sg.a + t * ab);
        const double nd = d.norm();
        const Vec2 dir = nd > 1e-9 ? Vec2(d / nd) : Vec2(1.0, 0.0);
        const double gap = nd > 1e-3 ? nd : 1e-3;
        a += k * std::exp(-gap / config_.obstacle_r_m) * dir;
      }
    }
    return a;
  }

  /// desired_ and dir_ of the first n tracks, by inverting the equation of motion.
  void estimate_desired(const TrackHistory& tracks, int n) noexcept {
    const double dt = config_.dt_s;
    for (int i = 0; i < n; ++i) {
      desired_[us(i)] = tracks.length(i) > 1
                            ? Vec2((tracks.position(i, 0) - tracks.position(i, 1)) / dt)
                            : Vec2(Vec2::Zero());
      acc_[us(i)].setZero();  // sum of the estimates
      count_[us(i)] = 0;
    }
    for (int l = 1; l <= config_.inversion_intervals; ++l) {
      // The observed state at lag l: positions y_l, velocities (y_l - y_{l+1}) / dt.
      bool any = false;
      for (int j = 0; j < n; ++j) {
        valid_[us(j)] = tracks.length(j) > l + 1 ? 1 : 0;
        if (valid_[us(j)] == 0) continue;
        any = true;
        pos_[us(j)] = tracks.position(j, l);
        vel_[us(j)] = (tracks.position(j, l) - tracks.position(j, l + 1)) / dt;
      }
      if (!any) break;
      const bool robot = has_robot(l);
      const Vec2 rp = robot ? robot_pos_[us(l)] : Vec2(Vec2::Zero());
      const Vec2 rv = robot ? robot_vel_[us(l)] : Vec2(Vec2::Zero());
      for (int i = 0; i < n; ++i) {
        if (valid_[us(i)] == 0) continue;
        const Vec2& before = vel_[us(i)];
        const Vec2 after = (tracks.position(i, l - 1) - tracks.position(i, l)) / dt;
        const double speed = before.norm();
        const Vec2 e = speed > 1e-9 ? Vec2(before / speed) : Vec2(Vec2::Zero());
        const Vec2 f = forces(i, n, pos_, vel_, e, &valid_, robot, rp, rv);
        acc_[us(i)] += before + config_.relaxation_time_s * ((after - before) / dt - f);
        ++count_[us(i)];
      }
    }
    for (int i = 0; i < n; ++i) {
      if (count_[us(i)] > 0) {
        const Vec2 w = acc_[us(i)] / count_[us(i)];
        if (w.allFinite()) desired_[us(i)] = w;
      }
      const double s = desired_[us(i)].norm();
      dir_[us(i)] = s > 1e-9 ? Vec2(desired_[us(i)] / s) : Vec2(Vec2::Zero());
    }
  }

  HelbingMolnarConfig config_;
  const StaticObstacles* obstacles_ = nullptr;
  std::vector<Vec2> pos_, vel_, desired_, dir_, acc_;
  std::vector<char> valid_;
  std::vector<int> count_;
  std::vector<Vec2> robot_pos_, robot_vel_;
  int robot_states_ = 0;
  double cos_half_fov_ = 0.0;
};

}  // namespace coconav
