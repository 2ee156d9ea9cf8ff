// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Deterministic crowd scenes shared by every benchmark of `coconav_bench`, so that CoCoNav and
/// the baselines are timed on the same inputs.
///
/// The robot shuttles between two goals 10 m apart on the x axis, past two pillars. `n`
/// pedestrians walk around it: each crosses the disc of radius `spawn_radius_m` centred on the
/// robot along a line aimed at a point within 2 m of the robot, at 0.6-1.4 m/s, with a random
/// walk on its heading (so constant-velocity forecasts err and the calibrators see real scores)
/// and a mild push away from the robot inside 1.5 m. A pedestrian that leaves the disc is
/// replaced by a new one entering on the far side with a fresh id (a track death and a birth).
/// Everything is drawn from std::mt19937 with a fixed seed; the scene never allocates after
/// construction.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "coconav/core/types.hpp"
#include "coconav/models/unicycle.hpp"

namespace coconav::bench {

/// Parameters of a crowd scene (metres, seconds).
struct CrowdSceneConfig {
  int pedestrians = 12;               ///< n, constant over time
  double spawn_radius_m = 7.0;        ///< pedestrians live within this distance of the robot
  double dt_s = 0.2;                  ///< one advance() step
  double heading_noise_radps = 0.3;   ///< std of the heading random walk, rad/sqrt(s)
  double min_speed_mps = 0.6;         ///< pedestrian speed range
  double max_speed_mps = 1.4;         ///< pedestrian speed range
  double pedestrian_radius_m = 0.25;  ///< R_j
  std::uint32_t seed = 20240611u;     ///< fixed: every run sees the same scene
};

/// A moving crowd around a robot; see the file comment.
class CrowdScene {
 public:
  explicit CrowdScene(const CrowdSceneConfig& config) : config_(config), gen_(config.seed) {
    const auto n = static_cast<std::size_t>(config_.pedestrians);
    walkers_.resize(n);
    observations_.resize(n);
    obstacles_.discs.push_back({Vec2(3.0, 1.2), 0.3});
    obstacles_.discs.push_back({Vec2(7.0, -1.2), 0.3});
    // Start: uniform in the disc around the robot's start, not within 1 m of it.
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (Walker& w : walkers_) {
      double r = 0.0;
      double a = 0.0;
      do {
        r = config_.spawn_radius_m * std::sqrt(unit(gen_));
        a = 2.0 * M_PI * unit(gen_);
      } while (r < 1.0);
      w.p = Vec2(r * std::cos(a), r * std::sin(a));
      w.heading = 2.0 * M_PI * unit(gen_);
      w.speed = speed(unit(gen_));
      w.id = next_id_++;
    }
    publish();
  }

  /// Moves every pedestrian by one step around the robot at `robot` (metres).
  void advance(const Vec2& robot) noexcept {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::normal_distribution<double> noise(0.0, 1.0);
    const double sigma = config_.heading_noise_radps * std::sqrt(config_.dt_s);
    for (Walker& w : walkers_) {
      w.heading += sigma * noise(gen_);
      Vec2 v = w.speed * Vec2(std::cos(w.heading), std::sin(w.heading));
      const Vec2 away = w.p - robot;
      const double d = away.norm();
      if (d < 1.5 && d > 1e-9) v += (1.5 - d) * 0.8 * away / d;  // mild avoidance
      w.p += v * config_.dt_s;
      if ((w.p - robot).norm() > config_.spawn_radius_m) respawn(w, robot, unit);
    }
    publish();
  }

  const std::vector<PedestrianObservation>& observations() const noexcept { return observations_; }
  const StaticObstacles& obstacles() const noexcept { return obstacles_; }
  int size() const noexcept { return config_.pedestrians; }
  /// Tracks that ended (and were replaced by new ones) so far.
  std::int64_t respawns() const noexcept { return respawns_; }

 private:
  struct Walker {
    Vec2 p = Vec2::Zero();
    double heading = 0.0;
    double speed = 1.0;
    TrackId id = 0;
  };

  double speed(double u) const noexcept {
    return config_.min_speed_mps + (config_.max_speed_mps - config_.min_speed_mps) * u;
  }

  // Enters on the boundary, aimed at a point within 2 m of the robot (it crosses the robot's
  // neighbourhood), with a new id.
  void respawn(Walker& w, const Vec2& robot, std::uniform_real_distribution<double>& unit) {
    const double a = 2.0 * M_PI * unit(gen_);
    w.p = robot + 0.98 * config_.spawn_radius_m * Vec2(std::cos(a), std::sin(a));
    const double ra = 2.0 * M_PI * unit(gen_);
    const Vec2 aim = robot + 4.0 * unit(gen_) * Vec2(std::cos(ra), std::sin(ra));
    const Vec2 dir = aim - w.p;
    w.heading = std::atan2(dir.y(), dir.x());
    w.speed = speed(unit(gen_));
    w.id = next_id_++;
    ++respawns_;
  }

  void publish() noexcept {
    for (std::size_t j = 0; j < walkers_.size(); ++j) {
      observations_[j].id = walkers_[j].id;
      observations_[j].position = walkers_[j].p;
      observations_[j].radius_m = config_.pedestrian_radius_m;
    }
  }

  CrowdSceneConfig config_;
  std::mt19937 gen_;
  std::vector<Walker> walkers_;
  std::vector<PedestrianObservation> observations_;
  StaticObstacles obstacles_;
  TrackId next_id_ = 1;
  std::int64_t respawns_ = 0;
};

/// The robot's side of the scene: a Unicycle state that executes the commands it is given and
/// a goal that alternates between (0, 0) and (10, 0) whenever the robot gets within 0.5 m.
class Shuttle {
 public:
  using State = Eigen::Matrix<double, Unicycle::kStateSize, 1>;

  explicit Shuttle(const Unicycle& robot) : robot_(robot) { state_ << 0.0, 0.0, 0.0, 0.0, 0.0; }

  /// Executes `u` (v_cmd, omega_cmd) for one dt; switches the goal when reached.
  void execute(const double* u) noexcept {
    State next;
    robot_.step(state_.data(), u, next.data());
    state_ = next;
    if ((position() - goal()).norm() < 0.5) leg_ = 1 - leg_;
  }

  const State& state() const noexcept { return state_; }
  Vec2 position() const noexcept { return Vec2(state_[Unicycle::kX], state_[Unicycle::kY]); }
  Vec2 goal() const noexcept { return leg_ == 0 ? Vec2(10.0, 0.0) : Vec2(0.0, 0.0); }

 private:
  Unicycle robot_;
  State state_;
  int leg_ = 0;
};

}  // namespace coconav::bench
