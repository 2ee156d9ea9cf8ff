// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// `GoalSeekingPlanner` ("straight"): drives straight at the goal and ignores every pedestrian
/// and obstacle. A sanity reference for the simulator and the metrics (how often does the crowd
/// hit a robot that does not avoid anything?), not a baseline of the paper.

#include <algorithm>
#include <cmath>
#include <string>

#include "coconav/core/error.hpp"
#include "coconav/eval/planner_interface.hpp"

namespace coconav::eval {

struct GoalSeekingConfig {
  double desired_speed_mps = 0.6;  ///< cruise speed, m/s
  double heading_gain = 1.5;       ///< omega_cmd = gain * heading error, 1/s
  double slow_radius_m = 1.0;      ///< speed ramps down linearly inside this distance, metres

  void validate() const {
    coconav::detail::require(desired_speed_mps > 0.0, "GoalSeekingConfig::desired_speed_mps",
                             "must be positive");
    coconav::detail::require(heading_gain > 0.0, "GoalSeekingConfig::heading_gain",
                             "must be positive");
    coconav::detail::require(slow_radius_m > 0.0, "GoalSeekingConfig::slow_radius_m",
                             "must be positive");
  }
};

class GoalSeekingPlanner final : public Planner {
 public:
  explicit GoalSeekingPlanner(const GoalSeekingConfig& config = GoalSeekingConfig{})
      : config_(config) {
    config_.validate();
  }

  std::string name() const override { return "straight"; }
  void reset(const EpisodeContext& context) override { limits_ = context.limits; }

  /// omega = gain * wrap(bearing - theta), v = v_des * max(0, cos(error)) * min(1, d / r_slow),
  /// both clipped to the limits.
  PlanningOutput plan(const PlanningInput& in) override {
    PlanningOutput out;
    const Vec2 d = in.goal - Vec2(in.robot.x, in.robot.y);
    const double dist = d.norm();
    const double err =
        std::remainder(std::atan2(d.y(), d.x()) - in.robot.theta, 2.0 * 3.14159265358979323846);
    out.omega_cmd =
        std::clamp(config_.heading_gain * err, -limits_.omega_max_radps, limits_.omega_max_radps);
    const double v = config_.desired_speed_mps * std::max(0.0, std::cos(err)) *
                     std::min(1.0, dist / config_.slow_radius_m);
    out.v_cmd = std::clamp(v, limits_.v_min_mps, limits_.v_max_mps);
    out.mode = PlanMode::kNominal;
    return out;
  }

 private:
  GoalSeekingConfig config_;
  RobotLimits limits_;
};

}  // namespace coconav::eval
