// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// What the episode runner needs from a pedestrian world: the simulated crowd (scenarios.hpp)
/// and the recorded-crowd replay (replay.hpp) both implement it.

#include <memory>
#include <string>
#include <vector>

#include "coconav/core/types.hpp"
#include "coconav/eval/crowd_sim.hpp"

namespace coconav::eval {

/// A pedestrian world advanced in simulation sub-steps. Positions are ground truth (the runner
/// derives observations and metrics from them).
class World {
 public:
  virtual ~World() = default;
  /// Seconds since the episode start.
  virtual double time_s() const = 0;
  /// Advances by one sub-step of dt_s; `robot` is the robot's state at the start of the
  /// sub-step (worlds that are robot-blind ignore it).
  virtual void advance(double dt_s, const ExternalAgent& robot) = 0;
  /// Appends the pedestrians present now (id, position, radius) to `out` (cleared first).
  virtual void pedestrians(std::vector<PedestrianObservation>& out) const = 0;
  virtual const StaticObstacles& obstacles() const = 0;
  virtual Vec2 robot_start() const = 0;
  virtual double robot_start_heading() const = 0;  ///< radians
  virtual Vec2 robot_goal() const = 0;
  /// An independent copy in the same state (for the oracle forecast), or nullptr when the
  /// world cannot be copied.
  virtual std::unique_ptr<World> clone() const { return nullptr; }
  /// The crowd model, for model-based predictors (`coconav-hm`): whether the pedestrians react
  /// to the robot, and the obstacles they avoid (nullptr: not a simulated crowd). The other
  /// planners do not read them.
  virtual bool crowd_reacts_to_robot() const { return false; }
  virtual const StaticObstacles* crowd_obstacles() const { return nullptr; }
};

}  // namespace coconav::eval
