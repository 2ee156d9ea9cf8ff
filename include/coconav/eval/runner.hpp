// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Closed-loop episode runner: a Planner drives the Unicycle through a World (simulated crowd or
/// recorded replay). Per planning step k (dt = 0.2 s by default):
///   1. the planner observes the ground-truth pedestrians at t_k (optionally range-limited and
///      noisy) and returns a command, timed with a steady clock;
///   2. the Unicycle (models/unicycle.hpp) advances one planning step with the command held;
///   3. the world advances in `substeps` sub-steps (0.05 s by default); at each sub-step the robot
///      position is interpolated linearly between x_k and x_{k+1} and the metrics (clearance,
///      contact, proxemics) are measured on it;
///   4. the episode ends on success (robot centre within the goal tolerance of the goal), on the
///      time limit (a failure), or when plan() throws (a failure, flagged planner_error).

#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <memory>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/eval/crowd_sim.hpp"
#include "coconav/eval/metrics.hpp"
#include "coconav/eval/planner_interface.hpp"
#include "coconav/eval/scenarios.hpp"
#include "coconav/eval/world.hpp"
#include "coconav/models/unicycle.hpp"

namespace coconav::eval {

/// Robot, timing and measurement options of an episode.
struct EpisodeOptions {
  double planning_dt_s = 0.2;     ///< planner and Unicycle step, seconds
  int substeps = 4;               ///< simulation sub-steps per planning step (0.05 s)
  double time_limit_s = 90.0;     ///< reaching the goal later is a failure (timeout), seconds
  double goal_tolerance_m = 0.3;  ///< success radius around the goal (robot centre), metres
  int horizon = 12;               ///< H handed to the planner in the EpisodeContext, steps
  double robot_radius_m = 0.35;
  RobotLimits limits;  ///< Unicycle limits (dt comes from planning_dt_s)
  double sensing_range_m = std::numeric_limits<double>::infinity();  ///< centre distance
  double observation_noise_m = 0.0;  ///< std of Gaussian position noise per axis, metres
  bool record_trace = false;         ///< fill EpisodeResult::trace (figures)
  bool record_predictions = false;   ///< also keep PlanningOutput::predictions in the trace
  ProxemicBands proxemics;

  void validate() const {
    coconav::detail::require(planning_dt_s > 0.0, "EpisodeOptions::planning_dt_s",
                             "must be positive");
    coconav::detail::require(substeps >= 1, "EpisodeOptions::substeps", "must be at least 1");
    coconav::detail::require(time_limit_s > 0.0, "EpisodeOptions::time_limit_s",
                             "must be positive");
    coconav::detail::require(goal_tolerance_m > 0.0, "EpisodeOptions::goal_tolerance_m",
                             "must be positive");
    coconav::detail::require(horizon >= 1, "EpisodeOptions::horizon", "must be at least 1");
    coconav::detail::require(robot_radius_m > 0.0, "EpisodeOptions::robot_radius_m",
                             "must be positive");
    coconav::detail::require(sensing_range_m > 0.0, "EpisodeOptions::sensing_range_m",
                             "must be positive");
    coconav::detail::require(observation_noise_m >= 0.0, "EpisodeOptions::observation_noise_m",
                             "must be non-negative");
  }

  UnicycleConfig unicycle() const {
    UnicycleConfig u;
    u.dt_s = planning_dt_s;
    u.v_min_mps = limits.v_min_mps;
    u.v_max_mps = limits.v_max_mps;
    u.omega_max_radps = limits.omega_max_radps;
    u.a_max_mps2 = limits.a_max_mps2;
    u.alpha_max_radps2 = limits.alpha_max_radps2;
    return u;
  }
};

/// The true positions of the pedestrians in `now` over the next `options.horizon` planning
/// steps, from a copy of `world` stepped ahead with the robot moving on at its current velocity
/// (state `x`). A pedestrian that leaves the copy keeps its last position. Empty when the world
/// cannot be copied.
inline void predict_truth(const World& world, const std::vector<PedestrianObservation>& now,
                          const double* x, const EpisodeOptions& options,
                          std::vector<PredictedTrack>& future,
                          std::vector<PedestrianObservation>& scratch) {
  future.clear();
  std::unique_ptr<World> copy = world.clone();
  if (!copy) return;
  for (const PedestrianObservation& o : now) {
    PredictedTrack t;
    t.id = o.id;
    t.radius_m = o.radius_m;
    t.positions.reserve(static_cast<std::size_t>(options.horizon));
    future.push_back(std::move(t));
  }
  const double dt_sim = options.planning_dt_s / options.substeps;
  const Vec2 vel(x[3] * std::cos(x[2]), x[3] * std::sin(x[2]));
  Vec2 robot(x[0], x[1]);
  for (int tau = 1; tau <= options.horizon; ++tau) {
    for (int j = 0; j < options.substeps; ++j) {
      copy->advance(dt_sim, ExternalAgent{robot, vel});
      robot += dt_sim * vel;
    }
    copy->pedestrians(scratch);
    for (std::size_t i = 0; i < future.size(); ++i) {
      Vec2 p = tau > 1 ? future[i].positions.back() : now[i].position;
      for (const PedestrianObservation& o : scratch) {
        if (o.id == future[i].id) {
          p = o.position;
          break;
        }
      }
      future[i].positions.push_back(p);
    }
  }
}

/// Runs one episode of `planner` in `world` (already constructed from its seed). Fills all
/// metric fields of the result; identity fields (scenario, peds, method, seed, shift) are left
/// to the caller except `method` and `seed`.
inline EpisodeResult run_world_episode(World& world, std::uint64_t seed, Planner& planner,
                                       const EpisodeOptions& options) {
  options.validate();
  const Unicycle robot_model(options.unicycle());
  const double dt = options.planning_dt_s;
  const double dt_sim = dt / options.substeps;
  // Integer number of planning steps within the time limit (floating-point safe).
  const auto max_steps = static_cast<std::int64_t>(std::floor(options.time_limit_s / dt + 1e-9));

  EpisodeResult r;
  r.method = planner.name();
  r.seed = seed;
  r.start = world.robot_start();
  r.goal = world.robot_goal();
  EpisodeMetrics metrics(options.robot_radius_m, options.proxemics);
  Rng noise_rng(mix_seed(seed, 0x0B5E));

  double x[Unicycle::kStateSize] = {r.start.x(), r.start.y(), world.robot_start_heading(), 0.0,
                                    0.0};
  EpisodeContext ctx;
  ctx.seed = seed;
  ctx.dt_s = dt;
  ctx.horizon = options.horizon;
  ctx.goal = r.goal;
  ctx.start = RobotState{x[0], x[1], x[2], x[3], x[4]};
  ctx.obstacles = &world.obstacles();
  ctx.robot_radius_m = options.robot_radius_m;
  ctx.goal_tolerance_m = options.goal_tolerance_m;
  ctx.limits = options.limits;
  ctx.crowd_reacts_to_robot = world.crowd_reacts_to_robot();
  ctx.crowd_obstacles = world.crowd_obstacles();
  if (options.record_trace) {
    r.trace.obstacles = world.obstacles();
    r.trace.start = r.start;
    r.trace.goal = r.goal;
    r.trace.robot_radius_m = options.robot_radius_m;
  }

  std::vector<PedestrianObservation> truth, observed, ahead;
  std::vector<PredictedTrack> future;
  const bool wants_future = planner.wants_future();
  try {
    planner.reset(ctx);
  } catch (const std::exception&) {
    r.planner_error = true;
    return r;
  }

  for (std::int64_t k = 0;; ++k) {
    world.pedestrians(truth);
    const Vec2 p0(x[0], x[1]);
    if ((p0 - r.goal).norm() <= options.goal_tolerance_m) {
      metrics.substep(p0, truth, world.obstacles(), r);
      r.success = true;
      r.time_s = static_cast<double>(k) * dt;
      break;
    }
    if (k >= max_steps) {
      metrics.substep(p0, truth, world.obstacles(), r);
      r.timeout = true;
      r.time_s = static_cast<double>(k) * dt;
      break;
    }
    observed.clear();
    for (const PedestrianObservation& o : truth) {
      if ((o.position - p0).norm() > options.sensing_range_m) continue;
      PedestrianObservation ob = o;
      if (options.observation_noise_m > 0.0)
        ob.position += options.observation_noise_m * Vec2(noise_rng.normal(), noise_rng.normal());
      observed.push_back(ob);
    }
    PlanningInput in;
    in.step = k;
    in.time_s = static_cast<double>(k) * dt;
    in.robot = RobotState{x[0], x[1], x[2], x[3], x[4]};
    in.goal = r.goal;
    in.pedestrians = &observed;
    in.obstacles = &world.obstacles();
    in.dt_s = dt;
    if (wants_future) {
      predict_truth(world, truth, x, options, future, ahead);
      in.future = &future;
    }
    PlanningOutput out;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      out = planner.plan(in);
    } catch (const std::exception&) {
      r.planner_error = true;
      r.time_s = in.time_s;
      break;
    }
    const auto t1 = std::chrono::steady_clock::now();
    metrics.plan_step(out, std::chrono::duration<double, std::milli>(t1 - t0).count(), r);

    double u[Unicycle::kControlSize] = {out.v_cmd, out.omega_cmd};
    if (!std::isfinite(u[0]) || !std::isfinite(u[1])) u[0] = u[1] = 0.0;  // treated as stop
    double xn[Unicycle::kStateSize];
    robot_model.step(x, u, xn);
    const Vec2 p1(xn[0], xn[1]);
    const Vec2 vel = (p1 - p0) / dt;

    if (options.record_trace) {
      TraceStep ts;
      ts.step = k;
      ts.time_s = in.time_s;
      ts.robot = in.robot;
      ts.v_cmd = out.v_cmd;
      ts.omega_cmd = out.omega_cmd;
      ts.mode = out.mode;
      ts.no_certified_action = out.no_certified_action;
      ts.perception_exception = out.perception_exception;
      ts.pedestrians = truth;
      ts.q_eff = out.calibration.q_eff.empty() ? out.q_eff : out.calibration.q_eff;
      ts.score = out.calibration.score;
      ts.issued_q_raw = out.calibration.issued_q_raw;
      if (options.record_predictions) ts.predictions = out.predictions;
      double c = std::numeric_limits<double>::infinity();
      for (const PedestrianObservation& o : truth)
        c = std::min(c, clearance(p0, o.position, options.robot_radius_m, o.radius_m));
      ts.min_clearance_m = c;
      r.trace.steps.push_back(std::move(ts));
    }

    for (int j = 0; j < options.substeps; ++j) {
      const double f = static_cast<double>(j) / options.substeps;
      const Vec2 pj = (1.0 - f) * p0 + f * p1;
      if (j > 0) world.pedestrians(truth);
      metrics.substep(pj, truth, world.obstacles(), r, vel.norm());
      world.advance(dt_sim, ExternalAgent{pj, vel});
    }
    EpisodeMetrics::moved(p0, p1, r);
    for (int i = 0; i < Unicycle::kStateSize; ++i) x[i] = xn[i];
  }
  metrics.finish(r);
  try {
    r.ledger = planner.ledger();
  } catch (const std::exception&) {
    r.ledger.reset();
  }
  return r;
}

/// Runs one simulated episode: the world is sampled from (config, seed), the planner is reset
/// with the seed, and the result carries the scenario identity.
inline EpisodeResult run_episode(const ScenarioConfig& config, std::uint64_t seed, Planner& planner,
                                 const EpisodeOptions& options) {
  CrowdWorld world(config, seed);
  EpisodeResult r = run_world_episode(world, seed, planner, options);
  r.scenario = to_string(config.flow);
  r.peds = config.num_pedestrians;
  r.shift = config.shift.enabled;
  return r;
}

}  // namespace coconav::eval
