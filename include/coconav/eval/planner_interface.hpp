// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The contract between the closed-loop evaluation (simulator, runner, app) and the planners it
/// compares. Every method (CoCoNav, its ablations, the baselines and the sanity reference) is a
/// `coconav::eval::Planner`. The evaluation is never included by the core library.
///
/// One call of `Planner::plan()` is one planning cycle of `dt_s` seconds: the simulator holds
/// the returned command for `dt_s` seconds (stepping the crowd at a finer sub-step) and then calls
/// `plan()` again with the new observation.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "coconav/core/types.hpp"

namespace coconav::eval {

/// Robot state as the simulator knows it (the Unicycle state): metres, radians, m/s, rad/s.
struct RobotState {
  double x = 0.0;      ///< metres, world frame
  double y = 0.0;      ///< metres, world frame
  double theta = 0.0;  ///< heading, radians, counter-clockwise from +x
  double v = 0.0;      ///< linear speed, m/s
  double omega = 0.0;  ///< yaw rate, rad/s
};

/// Actuation limits of the simulated robot (they mirror `UnicycleConfig`, so that a planner can
/// build its own model with exactly the limits the simulator enforces).
struct RobotLimits {
  double v_min_mps = 0.0;
  double v_max_mps = 1.0;
  double omega_max_radps = 1.0;
  double a_max_mps2 = 1.0;
  double alpha_max_radps2 = 2.0;
};

struct PredictedTrack;

/// Everything a planner sees at one planning step k. Pointers stay valid for the duration of the
/// `plan()` call only.
struct PlanningInput {
  std::int64_t step = 0;  ///< planning step k, 0 at episode start
  double time_s = 0.0;    ///< k * dt_s, seconds since episode start
  RobotState robot;
  Vec2 goal = Vec2::Zero();  ///< metres
  /// Pedestrians observed at step k (ids stable within an episode; a respawned pedestrian gets a
  /// new id). Never null when called by the runner.
  const std::vector<PedestrianObservation>* pedestrians = nullptr;
  const StaticObstacles* obstacles = nullptr;  ///< never null when called by the runner
  double dt_s = 0.2;                           ///< planning step, seconds
  /// Only for planners whose wants_future() is true: the true positions of the pedestrians
  /// present now at t_k + tau dt, tau = 1..H (the simulator stepped ahead on a copy of the
  /// world; exact for robot-blind crowds, an approximation for robot-aware ones, where the copy
  /// sees the robot moving on at its current velocity). Null otherwise.
  const std::vector<PredictedTrack>* future = nullptr;
};

/// Which kind of action the planner executed (paper Algorithm 1: nominal, certified
/// contingency, braking). Planners without a safety filter report kOther (or kNominal).
enum class PlanMode { kNominal = 0, kContingency = 1, kBraking = 2, kOther = 3 };

/// Per-horizon calibration diagnostics (optional, filled by CoCoNav-family planners).
/// All vectors are indexed tau-1 (size H) or empty when the planner has no calibration.
struct CalibrationDiagnostics {
  std::vector<double> q_eff;         ///< q_{k+1}^{tau,eff} issued at this step, metres
  std::vector<double> score;         ///< realized delayed score s_k^tau, NaN when unavailable
  std::vector<double> issued_q_raw;  ///< threshold the score was judged against, NaN unavailable
  /// Per tau: the per-pedestrian errors d_{k,j}^tau of the matured forecast, metres (empty
  /// when unavailable).
  std::vector<std::vector<double>> errors;
};

/// One predicted pedestrian (for figures): positions at tau = 1..H, metres.
struct PredictedTrack {
  TrackId id = 0;
  double radius_m = 0.25;
  std::vector<Vec2> positions;  ///< index tau-1
};

/// The planner's answer for step k: the command held for dt_s, plus optional diagnostics.
struct PlanningOutput {
  double v_cmd = 0.0;      ///< m/s (the Unicycle clamps it to its limits)
  double omega_cmd = 0.0;  ///< rad/s
  PlanMode mode = PlanMode::kOther;
  bool no_certified_action = false;   ///< N_k
  bool perception_exception = false;  ///< B_k
  /// Optional: q_eff per tau (same as calibration.q_eff; kept at top level for convenience).
  std::vector<double> q_eff;
  CalibrationDiagnostics calibration;       ///< optional
  std::vector<PredictedTrack> predictions;  ///< optional, for figures only
  std::vector<Vec2> planned_path;           ///< optional: executed-candidate positions, metres
};

/// Per-episode information handed to `Planner::reset()`.
struct EpisodeContext {
  std::uint64_t seed = 0;  ///< per-episode seed (planners with randomness derive from it)
  double dt_s = 0.2;       ///< planning step, seconds
  int horizon = 12;        ///< planning/forecast horizon H, steps
  Vec2 goal = Vec2::Zero();
  RobotState start;
  const StaticObstacles* obstacles = nullptr;  ///< valid for the whole episode
  double robot_radius_m = 0.35;
  double pedestrian_radius_m = 0.25;
  double goal_tolerance_m = 0.3;
  RobotLimits limits;
  /// The simulated crowd's model (World::crowd_reacts_to_robot, World::crowd_obstacles), read
  /// only by the model-based predictor of `coconav-hm`.
  bool crowd_reacts_to_robot = false;
  const StaticObstacles* crowd_obstacles = nullptr;  ///< valid for the whole episode
};

/// Safety-ledger numbers of one episode (safety/ledger.hpp `LedgerReport`), for planners that
/// keep a ledger. Rates are fractions of `steps`.
struct LedgerSummary {
  std::int64_t steps = 0;
  double violation_rate = 0.0;                              ///< mean V
  double miss_rate = 0.0;                                   ///< mean e^{1,raw}
  double exception_rate = 0.0;                              ///< mean(B + N)
  double r_T = 0.0;                                         ///< Proposition 1 remainder
  double bound = std::numeric_limits<double>::quiet_NaN();  ///< delta + r_T + mean(B+N)
  std::int64_t nominal = 0;
  std::int64_t contingency = 0;
  std::int64_t braking = 0;
  std::int64_t no_certified = 0;
  std::int64_t perception_exceptions = 0;
  std::int64_t pathwise_failures = 0;
};

/// A method under evaluation. The runner builds a fresh instance for every episode (so that
/// results never depend on what ran before, on the thread or on the shard) and still calls
/// `reset()` once before the first `plan()`; instances are used by one thread at a time.
class Planner {
 public:
  virtual ~Planner() = default;
  /// Method name as used on the command line ("coconav", "mppi", ...).
  virtual std::string name() const = 0;
  /// Starts a new episode: forget all state (calibration, warm starts, histories).
  virtual void reset(const EpisodeContext& context) = 0;
  /// One planning cycle (should not throw; the runner treats an exception as a planner failure).
  virtual PlanningOutput plan(const PlanningInput& input) = 0;
  /// True when the planner wants PlanningInput::future (the oracle forecast of the simulator).
  virtual bool wants_future() const { return false; }
  /// Ledger numbers of the current episode, or empty for planners without a ledger.
  virtual std::optional<LedgerSummary> ledger() const { return std::nullopt; }
};

}  // namespace coconav::eval
