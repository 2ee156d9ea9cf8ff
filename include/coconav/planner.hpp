// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The reference composition: one step of Algorithm 1 of the paper per call.
///
/// `CoCoNavPlanner<Dynamics, Predictor, NominalPlanner>` owns one instance of every stage and
/// runs them in the order of Algorithm 1. Every stage is also usable on its own; the planner
/// exposes them (`calibrator()`, `archive()`, `certifier()`, ...) for inspection, and the
/// predictor and nominal planner are template parameters so that users can substitute theirs.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "coconav/certify/certifier.hpp"
#include "coconav/conformal/calibrator.hpp"
#include "coconav/conformal/horizon_calibrator.hpp"
#include "coconav/contingency/library.hpp"
#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/guidance/route_guidance.hpp"
#include "coconav/models/dynamics.hpp"
#include "coconav/mpc/soft_mpc.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/predict/predictor.hpp"
#include "coconav/safety/ledger.hpp"
#include "coconav/safety/safety_filter.hpp"
#include "coconav/safety/violation.hpp"
#include "coconav/scoring/forecast_archive.hpp"

namespace coconav {

namespace detail {

template <class P, class = void>
struct PredictorHorizon {
  static constexpr bool kKnown = false;
  static int get(const P&) noexcept { return 0; }
};

/// Predictors that expose `config().horizon` (e.g. ConstantVelocityPredictor) are checked
/// against PlannerConfig::horizon at construction: a mismatch would fail every cycle.
template <class P>
struct PredictorHorizon<
    P, std::void_t<decltype(static_cast<int>(std::declval<const P&>().config().horizon))>> {
  static constexpr bool kKnown = true;
  static int get(const P& p) noexcept { return static_cast<int>(p.config().horizon); }
};

/// Nominal planners with `solve_from(x0, ref, forecast, q_eff, obstacles, u_prev, u_init)`
/// (SoftMpc) can be restarted from a contingency (PlannerConfig::nominal_restarts).
template <class N, class = void>
struct HasSolveFrom : std::false_type {};
template <class N>
struct HasSolveFrom<N, std::void_t<decltype(std::declval<N&>().solve_from(
                           std::declval<const double*>(), std::declval<const MpcReference&>(),
                           std::declval<const Forecast&>(), std::declval<const double*>(),
                           std::declval<const StaticObstacles&>(), std::declval<const double*>(),
                           std::declval<const double*>()))>> : std::true_type {};

/// CertifierConfig of the `coconav` composition: pedestrians certified over H_c = 3 steps.
inline CertifierConfig composition_certifier_defaults() noexcept {
  CertifierConfig c;
  c.pedestrian_horizon = 3;
  c.obstacle_recovery = true;
  return c;
}
/// ContingencyConfig of the `coconav` composition: the paper's library plus the evasive members,
/// ranked with goal progress (w_progress = 1 m of margin per metre towards the route guidance
/// waypoint; docs/results.md, "Goal progress in the contingency ranking").
inline ContingencyConfig composition_contingency_defaults() {
  ContingencyConfig c;
  c.include_evasive = true;
  c.w_progress = 1.0;
  return c;
}
/// SoftMpcConfig of the `coconav` composition: the MPC's own defaults (radii capped at 5 m in
/// the penalties; smaller caps let the plan pass closer and were measured to collide more) with
/// a margin target of d_safe + 0.5 m and a closing-speed margin of 1 s (the clearance set of
/// docs/results.md, "Clearance with good forecasts"). The radius normalisation of the shaped
/// penalty (radius_weight_scale_m) is not used: on seeds not used to choose it, it traded
/// collisions for speed (docs/results.md, "Seeds not used for choosing").
inline SoftMpcConfig composition_mpc_defaults() noexcept {
  SoftMpcConfig m;
  m.margin_buffer_m = 0.5;
  m.closing_margin_s = 1.0;
  return m;
}
/// RouteGuidanceConfig of the `coconav` composition: the guidance on, with its own defaults
/// (docs/guidance.md, docs/results.md "Route guidance").
inline RouteGuidanceConfig composition_guidance_defaults() noexcept {
  RouteGuidanceConfig g;
  g.enabled = true;
  return g;
}
/// SafetyFilterConfig of the `coconav` composition.
inline SafetyFilterConfig composition_filter_defaults() noexcept {
  SafetyFilterConfig f;
  f.braking_continuation = true;
  f.continuation_rule = ContinuationRule::kPreferred;
  // The stopped robot must stay clear to the end of the default horizon: a stop that is safe
  // only until standstill is walked into by pedestrians who do not see the robot.
  f.continuation_hold_steps = 12;
  f.fallback = FallbackRule::kLeastViolating;
  // Walls first: a contact with a known wall is certain, so the least-violating fallback does
  // not trade it for pedestrian margin (docs/results.md, "Walls first in the corridor").
  f.static_obstacles_first = true;
  return f;
}

}  // namespace detail

/// How a matured score is judged when it is fed back to the calibrator.
enum class CalibrationFeedback {
  /// e^raw = 1{s > q^raw}, the paper's Eq. compact_error (and the reference code). Once q^raw
  /// < 0 even an exact forecast (s = 0) counts as a miss, and the integrator pumps the radius
  /// up from zero.
  kRawThreshold,
  /// e^eff = 1{s > q^eff} with q^eff = max(0, q^raw): the miss is judged against the radius the
  /// certificate actually used. Proposition 1 holds for e^eff (docs/guarantees.md), and e^eff
  /// is the indicator Theorem 1 charges.
  kEffectiveThreshold,
};

/// Configuration of the whole pipeline. Sizes (horizon, capacities) are copied into every stage
/// by the planner, so they are set here once; the stage configs carry the rest.
///
/// The defaults are the `coconav` composition (docs/guarantees.md, docs/results.md): max joint
/// score, feedback against q^eff, CPI with the scale-relative integrator gain, pedestrians
/// certified over H_c = 3 steps with the braking continuation (preferred, held to the horizon),
/// evasive contingencies ranked with goal progress, the least-violating fallback with static
/// obstacles first, obstacle recovery in the certifier, an MPC margin target of d_safe + 0.5 m
/// with a 1 s closing-speed margin, route guidance of the MPC's reference, and no restart of
/// the relaxed planner.
/// `paper_planner_config()` returns the paper's Algorithm 1 (`coconav-paper`).
struct PlannerConfig {
  int horizon = 12;          ///< H, planning/forecast/calibration steps
  int max_pedestrians = 64;  ///< capacity of tracks, forecasts, archive and MPC penalties
  int history_length = 8;    ///< L, steps of pedestrian history kept for the predictor
  /// Pedestrians within this distance of the robot are safety-relevant: they form J_k (the
  /// forecast that is scored, planned around and certified). Must exceed d_safe + R_r + R_j +
  /// (pedestrian + robot speed) * dt so that no pedestrian left out of J_k can violate the
  /// clearance within one step (docs/guarantees.md, "Relevance"); larger values let the
  /// planner react earlier but make the joint score, hence the radii, larger.
  double relevance_radius_m = 5.0;
  /// Radius of the perception exception B, m: a track of J_{k-1} that vanishes at k while its
  /// one-step forecast lay within this distance of the robot, or a pedestrian observed within
  /// it at k without a continuing track, is B_k = 1. The radius actually used is
  /// min(exception_radius_m, relevance_radius_m) (+inf: the relevance radius, as the paper
  /// preset). Theorem 1's pathwise step needs it to exceed d_safe + R_r + R_j +
  /// (v_ped + v_robot) dt + |one-step forecast displacement|: 2.5 m covers pedestrians up to
  /// 3.5 m/s with constant-velocity forecasts and a 1 m/s robot at dt = 0.2 s, and up to
  /// 1.75 m/s at dt = 0.4 s (docs/guarantees.md, "Relevance"). It only decides what the ledger
  /// charges to B: the planner's actions do not depend on it.
  double exception_radius_m = 2.5;
  /// Prior radius growth, m/s: before the first score of horizon tau matures, CPI and the
  /// quantile tracker issue q^tau = initial_radius_rate_mps * tau * dt instead of
  /// CpiConfig::initial_threshold, so that the start-up transient neither trusts forecasts as
  /// exact (q = 0) nor saturates every horizon to +inf after a run of early misses. 0 restores
  /// the reference behaviour (q_0 = initial_threshold). ACI always starts at +inf.
  double initial_radius_rate_mps = 0.3;
  /// Learning rate of horizon tau's calibrator divided by tau^p, p = this exponent, >= 0: the
  /// score of horizon tau matures tau steps after its threshold was issued, so a correction
  /// reaches the threshold tau steps late, and a rate that suits tau = 1 makes the long
  /// horizons overshoot and swing (docs/calibration.md, "Feedback delay"). Scales
  /// CpiConfig::learning_rate, QuantileTrackerConfig::learning_rate and AciConfig::learning_rate;
  /// tau = 1 (Theorem 1's horizon) is never changed. 0: every horizon uses the configured rate
  /// (the paper).
  double delay_learning_rate_exponent = 0.0;
  /// Per-pedestrian scales from motion, c in s^2/m, >= 0: each relevant track's calibrated
  /// radius is q^tau * sigma_j with sigma_j = s_j min(acceleration_scale_max, 1 + c |a_j|),
  /// |a_j| its recent acceleration (m/s^2, from its last four positions; 0 with fewer than
  /// three) and s_j the predictor's own Forecast::scale (1 unless the predictor sets it). The
  /// calibrators then score d_j / sigma_j, so the joint event and Theorem 1 are the same, with
  /// the radius moved from the walkers that keep their velocity to those that change it
  /// (docs/scoring.md, "Per-pedestrian scales"). 1 in the composition: on 150 seeds per flow not
  /// used for choosing, fewer collisions at equal success (docs/results.md, "Per-pedestrian
  /// scales"). 0: sigma_j = s_j (the paper, where every scale is 1).
  double acceleration_scale_s2pm = 1.0;
  /// Largest motion factor min(max, 1 + c |a_j|) of acceleration_scale_s2pm, >= 1
  /// (+inf: no cap). A walker who turns or stops changes velocity by metres per second within
  /// half a second; without a cap its set alone would block the robot's way.
  double acceleration_scale_max = 2.0;
  /// Per-pedestrian scale of a track observed only once, >= 1: it has no velocity yet, so a
  /// forecast from one position (constant velocity: standing still) misses a walker who walks on
  /// by metres per second, and its error would set the max score, and with it every walker's
  /// radius. sigma_j = s_j new_track_scale for such a track (instead of the motion factor), so
  /// that its own set is the wide one (docs/scoring.md, "Per-pedestrian scales"). 1 (default):
  /// no special case. Measured, not adopted: 3 shrinks the radii at tau <= 3 by a quarter in the
  /// flows at the same coverage, with success and collisions within noise on 120 seeds per flow
  /// (docs/results.md, "New tracks").
  double new_track_scale = 1.0;
  /// Joint score of Eq. (compact_joint_score). kMax (per-pedestrian balls) gives the same joint
  /// event and Theorem 1 as the paper's kStacked, with radii that do not grow with the number
  /// of tracked pedestrians (docs/scoring.md).
  JointScore score = JointScore::kMax;
  /// How matured scores are judged in the calibrator's feedback (kRawThreshold: the paper).
  CalibrationFeedback feedback = CalibrationFeedback::kEffectiveThreshold;
  /// One independent state per horizon tau; CPI with the scale-relative integrator gain.
  CalibratorConfig calibrator = detail::composition_calibrator_defaults();
  /// d_safe, epsilon, robot radius, obstacle margin, pedestrian certificate horizon H_c.
  CertifierConfig certifier = detail::composition_certifier_defaults();
  ContingencyConfig contingency = detail::composition_contingency_defaults();  ///< the library
  SoftMpcConfig mpc = detail::composition_mpc_defaults();  ///< relaxed planner (horizon set here)
  SafetyFilterConfig filter = detail::composition_filter_defaults();  ///< continuation, fallback
  /// Route guidance of the relaxed planner's reference (RouteGuidance): the MPC tracks a
  /// waypoint on a grid route around the crowd's forecast instead of the goal itself. It
  /// changes the proposal only, never the certificate (docs/guidance.md). On in the composition.
  RouteGuidanceConfig guidance = detail::composition_guidance_defaults();
  /// When the nominal roll-out is not certified, re-solve the relaxed planner this many times
  /// (0 or 1) from the roll-out the filter selected (a contingency or the brake) and execute
  /// the new nominal if it is certified: a second initial guess, e.g. on the other side of the
  /// binding pedestrian. Counts against deadline_s together with the first solve. Needs a
  /// nominal planner with `solve_from` (SoftMpc); ignored otherwise and without verification.
  /// 0 in the composition: on development seeds 1-40 the restart lowered SR by 4-28 points in
  /// five of six flow/crowd cells at equal CR (docs/results.md, lever table), and it costs a
  /// second solve.
  int nominal_restarts = 0;
  /// Run the a posteriori verification (Algorithm 1 lines 7-17). `false` executes the nominal
  /// roll-out whenever the solver returns a usable one, certified or not: this is the
  /// "Soft-only MPC" ablation of the paper and is never what a deployment wants.
  bool verify = true;
  /// Hard deadline of the nominal solve, seconds. `SoftMpcConfig::time_budget_s` is the soft
  /// budget of an anytime solver: when it runs out, the best iterate so far is still a
  /// dynamically feasible roll-out and goes to the certifier like any other. A solve whose wall
  /// time exceeds `deadline_s` (the process was preempted, or the solver ignored its budget)
  /// is a blown deadline: its roll-out is discarded and the cycle ends in a certified
  /// contingency or the brake, counted in `StepFaults::deadline_exceeded`. +inf disables it.
  double deadline_s = 0.05;

  void validate() const {
    detail::require(horizon >= 1, "PlannerConfig::horizon", "must be at least 1");
    detail::require(max_pedestrians >= 1, "PlannerConfig::max_pedestrians", "must be at least 1");
    detail::require(history_length >= 1, "PlannerConfig::history_length", "must be at least 1");
    detail::require(deadline_s > 0.0, "PlannerConfig::deadline_s", "must be > 0 (+inf: none)");
    detail::require(std::isfinite(initial_radius_rate_mps) && initial_radius_rate_mps >= 0.0,
                    "PlannerConfig::initial_radius_rate_mps", "must be finite and >= 0");
    detail::require(
        std::isfinite(delay_learning_rate_exponent) && delay_learning_rate_exponent >= 0.0,
        "PlannerConfig::delay_learning_rate_exponent", "must be finite and >= 0");
    detail::require(std::isfinite(acceleration_scale_s2pm) && acceleration_scale_s2pm >= 0.0,
                    "PlannerConfig::acceleration_scale_s2pm", "must be finite and >= 0");
    detail::require(std::isfinite(new_track_scale) && new_track_scale >= 1.0,
                    "PlannerConfig::new_track_scale", "must be finite and >= 1");
    detail::require(acceleration_scale_max >= 1.0, "PlannerConfig::acceleration_scale_max",
                    "must be >= 1 (+inf: no cap)");
    detail::require(relevance_radius_m > 0.0 && !std::isnan(relevance_radius_m),
                    "PlannerConfig::relevance_radius_m", "must be positive");
    detail::require(exception_radius_m > 0.0 && !std::isnan(exception_radius_m),
                    "PlannerConfig::exception_radius_m",
                    "must be positive (+inf: the relevance radius)");
    detail::require(score == JointScore::kStacked || score == JointScore::kMax,
                    "PlannerConfig::score", "unknown joint score");
    detail::require(feedback == CalibrationFeedback::kRawThreshold ||
                        feedback == CalibrationFeedback::kEffectiveThreshold,
                    "PlannerConfig::feedback", "unknown calibration feedback");
    detail::require(filter.continuation_hold_steps >= 0,
                    "PlannerConfig::filter.continuation_hold_steps", "must be >= 0");
    detail::require(nominal_restarts == 0 || nominal_restarts == 1,
                    "PlannerConfig::nominal_restarts", "must be 0 or 1");
    detail::require(
        filter.fallback == FallbackRule::kBrake || filter.fallback == FallbackRule::kLeastViolating,
        "PlannerConfig::filter.fallback", "unknown fallback rule");
    detail::require(filter.continuation_rule == ContinuationRule::kRequired ||
                        filter.continuation_rule == ContinuationRule::kPreferred,
                    "PlannerConfig::filter.continuation_rule", "unknown continuation rule");
    calibrator.validate();
    certifier.validate();
    contingency.validate();
    guidance.validate();
    // The MPC as the planner builds it (horizon and geometry copied from here), so that
    // validate() alone reports what the constructor would throw.
    SoftMpcConfig m = mpc;
    m.horizon = horizon;
    m.robot_radius_m = certifier.robot_radius_m;
    m.d_safe_m = certifier.d_safe_m;
    m.validate();
  }
};

/// What the robot and the crowd can do within one planning step, for the radius conditions of
/// Theorem 1 (docs/guarantees.md, "Relevance"). Speeds are upper bounds, not typical values.
struct ReachAssumptions {
  double dt_s = 0.2;                      ///< planning step, s (> 0)
  double robot_speed_max_mps = 1.0;       ///< the robot's largest speed, m/s (>= 0)
  double pedestrian_speed_max_mps = 2.5;  ///< the fastest pedestrian's speed, m/s (>= 0)
  double pedestrian_radius_max_m = 0.25;  ///< the largest pedestrian body radius R_j, m (>= 0)
  /// Largest distance of a one-step forecast from the last observed position, m (>= 0); NaN
  /// (default): pedestrian_speed_max_mps * dt_s, which bounds constant-velocity forecasts.
  double forecast_step_max_m = std::numeric_limits<double>::quiet_NaN();

  void validate() const {
    detail::require(std::isfinite(dt_s) && dt_s > 0.0, "ReachAssumptions::dt_s",
                    "must be finite and > 0");
    detail::require(std::isfinite(robot_speed_max_mps) && robot_speed_max_mps >= 0.0,
                    "ReachAssumptions::robot_speed_max_mps", "must be finite and >= 0");
    detail::require(std::isfinite(pedestrian_speed_max_mps) && pedestrian_speed_max_mps >= 0.0,
                    "ReachAssumptions::pedestrian_speed_max_mps", "must be finite and >= 0");
    detail::require(std::isfinite(pedestrian_radius_max_m) && pedestrian_radius_max_m >= 0.0,
                    "ReachAssumptions::pedestrian_radius_max_m", "must be finite and >= 0");
    detail::require(std::isnan(forecast_step_max_m) ||
                        (std::isfinite(forecast_step_max_m) && forecast_step_max_m >= 0.0),
                    "ReachAssumptions::forecast_step_max_m", "must be NaN or finite and >= 0");
  }
};

/// The smallest PlannerConfig::relevance_radius_m for which no pedestrian left out of J_k can
/// violate the clearance at k+1: d_safe + R_r + R_j + (v_ped + v_robot) dt, metres (certifier:
/// d_safe and R_r). Throws ConfigError naming the field of a bad argument.
inline double minimum_relevance_radius_m(const CertifierConfig& certifier,
                                         const ReachAssumptions& a) {
  certifier.validate();
  a.validate();
  return certifier.d_safe_m + certifier.robot_radius_m + a.pedestrian_radius_max_m +
         (a.pedestrian_speed_max_mps + a.robot_speed_max_mps) * a.dt_s;
}

/// The smallest PlannerConfig::exception_radius_m for which Theorem 1's pathwise step holds: a
/// track whose one-step forecast lay farther away when it vanished cannot violate the clearance
/// at the next step. minimum_relevance_radius_m plus the forecast's one-step distance from the
/// last observation (ReachAssumptions::forecast_step_max_m), metres. With the evaluation's
/// values (d_safe 0.1 m, R_r 0.35 m, R_j 0.25 m, walkers up to 2.34 m/s, a 1 m/s robot,
/// dt = 0.2 s, constant velocity) it is 1.84 m; the default 2.5 m covers 3.5 m/s walkers.
inline double minimum_exception_radius_m(const CertifierConfig& certifier,
                                         const ReachAssumptions& a) {
  const double base = minimum_relevance_radius_m(certifier, a);
  const double jump = std::isnan(a.forecast_step_max_m) ? a.pedestrian_speed_max_mps * a.dt_s
                                                        : a.forecast_step_max_m;
  return base + jump;
}

/// The calibrator configuration of each horizon tau = 1..H (index tau-1) that CoCoNavPlanner
/// builds from `c` at planning step `dt` (seconds): PlannerConfig::calibrator, with the learning
/// rates divided by tau^p (PlannerConfig::delay_learning_rate_exponent, tau >= 2) and the prior
/// thresholds initial_radius_rate_mps * tau * dt (PlannerConfig::initial_radius_rate_mps).
inline std::vector<CalibratorConfig> planner_calibrator_configs(const PlannerConfig& c, double dt) {
  std::vector<CalibratorConfig> out(static_cast<std::size_t>(c.horizon), c.calibrator);
  if (c.delay_learning_rate_exponent > 0.0) {
    for (int tau = 2; tau <= c.horizon; ++tau) {
      const double f = std::pow(static_cast<double>(tau), -c.delay_learning_rate_exponent);
      CalibratorConfig& h = out[static_cast<std::size_t>(tau - 1)];
      h.cpi.learning_rate *= f;
      h.quantile_tracker.learning_rate *= f;
      h.aci.learning_rate *= f;
    }
  }
  if (c.initial_radius_rate_mps > 0.0) {
    for (int tau = 1; tau <= c.horizon; ++tau) {
      const double q0 = c.initial_radius_rate_mps * tau * dt;
      out[static_cast<std::size_t>(tau - 1)].cpi.initial_threshold = q0;
      out[static_cast<std::size_t>(tau - 1)].quantile_tracker.initial_threshold = q0;
    }
  }
  return out;
}

/// The paper's Algorithm 1 (`coconav-paper`): stacked joint score, feedback against q^raw, CPI
/// with the fixed integrator gain, the MPC's own objective, pedestrians certified at every tau,
/// the paper's library, Z_br when nothing is certified, one solve per cycle, no per-pedestrian
/// scales, B charged within the whole relevance radius. Everything else as PlannerConfig's
/// defaults.
inline PlannerConfig paper_planner_config() {
  PlannerConfig c;
  c.score = JointScore::kStacked;
  c.feedback = CalibrationFeedback::kRawThreshold;
  c.calibrator = CalibratorConfig{};  // CPI with the fixed integrator gain K_I = 5 m
  c.certifier = CertifierConfig{};
  c.contingency = ContingencyConfig{};
  c.mpc = SoftMpcConfig{};  // the paper's objective: no radius normalisation, no closing margin
  c.filter = SafetyFilterConfig{};
  c.nominal_restarts = 0;
  c.acceleration_scale_s2pm = 0.0;     // every pedestrian scale 1
  c.guidance = RouteGuidanceConfig{};  // the MPC tracks the goal itself
  // B is charged within the relevance radius itself, as the paper's figures were measured.
  c.exception_radius_m = std::numeric_limits<double>::infinity();
  return c;
}

/// What the user hands the planner each cycle. Pointers are borrowed for the call only.
template <class Dynamics>
struct PlannerInput {
  using State = Eigen::Matrix<double, Dynamics::kStateSize, 1>;
  double time_s = 0.0;          ///< observation time stamp, seconds; must strictly increase
  State state = State::Zero();  ///< robot state x_k
  /// Tracked pedestrians Y_k (ids, positions, radii). nullptr means "no pedestrians".
  const std::vector<PedestrianObservation>* pedestrians = nullptr;
  /// Static obstacles S_o. nullptr means none.
  const StaticObstacles* obstacles = nullptr;
  MpcReference reference;  ///< goal and desired speed for J_track
};

/// Faults seen in one cycle. Each one degrades the cycle to a certified contingency or the
/// brake; none of them throws.
struct StepFaults {
  bool time_rejected = false;        ///< time stamp not increasing: frame ignored, robot brakes
  bool state_non_finite = false;     ///< x_k has NaN/inf: robot brakes, N_k = 1
  int observations_rejected = 0;     ///< NaN, duplicate or overflowing pedestrian entries
  bool predictor_failed = false;     ///< predictor returned false or a non-finite forecast
  bool predictor_threw = false;      ///< predictor threw (caught here)
  bool forecast_incomplete = false;  ///< a tracked pedestrian was left without a forecast
  bool solver_unusable = false;      ///< the nominal solver failed or returned non-finite output
  bool deadline_exceeded = false;    ///< the solve overran PlannerConfig::deadline_s
  /// The solver stopped on SoftMpcConfig::time_budget_s before converging (not a fault of
  /// the input: the roll-out is still certified or rejected as usual, but a budget that is hit
  /// on most cycles is too small for this build or machine; see docs/mpc.md).
  bool solver_budget_hit = false;
  bool any() const noexcept {
    return time_rejected || state_non_finite || observations_rejected > 0 || predictor_failed ||
           predictor_threw || forecast_incomplete || solver_unusable || deadline_exceeded;
  }
};

/// Running count of StepFaults since construction or reset(): how often each fault degraded a
/// cycle (for logs and soak tests; the ledger counts the B, N and modes they caused).
struct FaultTally {
  std::int64_t steps = 0;                  ///< cycles run
  std::int64_t steps_with_fault = 0;       ///< cycles with StepFaults::any()
  std::int64_t time_rejected = 0;          ///< cycles
  std::int64_t state_non_finite = 0;       ///< cycles
  std::int64_t observations_rejected = 0;  ///< observations (summed over cycles)
  std::int64_t predictor_failed = 0;       ///< cycles
  std::int64_t predictor_threw = 0;        ///< cycles
  std::int64_t forecast_incomplete = 0;    ///< cycles
  std::int64_t solver_unusable = 0;        ///< cycles
  std::int64_t deadline_exceeded = 0;      ///< cycles
  std::int64_t solver_budget_hit = 0;      ///< cycles whose solve stopped on its time budget

  void add(const StepFaults& f) noexcept {
    ++steps;
    steps_with_fault += f.any() ? 1 : 0;
    time_rejected += f.time_rejected ? 1 : 0;
    state_non_finite += f.state_non_finite ? 1 : 0;
    observations_rejected += f.observations_rejected;
    predictor_failed += f.predictor_failed ? 1 : 0;
    predictor_threw += f.predictor_threw ? 1 : 0;
    forecast_incomplete += f.forecast_incomplete ? 1 : 0;
    solver_unusable += f.solver_unusable ? 1 : 0;
    deadline_exceeded += f.deadline_exceeded ? 1 : 0;
    solver_budget_hit += f.solver_budget_hit ? 1 : 0;
  }
};

/// Everything one cycle decided and why.
template <class Dynamics>
struct StepReport {
  using Control = Eigen::Matrix<double, Dynamics::kControlSize, 1>;
  std::int64_t k = 0;                 ///< planning step index (0 on the first call)
  Control command = Control::Zero();  ///< u_k, the first control of Z_sel
  Mode mode = Mode::kBraking;         ///< which roll-out was executed
  ContingencyKind contingency = ContingencyKind::kBrake;  ///< when mode == kContingency
  Certificate nominal;            ///< certificate of Z_nom (invalid when no nominal)
  Certificate selected;           ///< certificate of Z_sel
  MpcReport solver;               ///< report of the relaxed planner (first solve)
  bool restarted = false;         ///< the relaxed planner was re-solved from a contingency
  bool restart_selected = false;  ///< ... and its certified roll-out was executed
  MpcReport restart_solver;       ///< report of that second solve (when restarted)
  /// The goal the relaxed planner tracked: the guidance waypoint (PlannerConfig::guidance),
  /// or the input's goal. Meaningful when a solve ran.
  Vec2 reference_goal = Vec2::Zero();
  bool guided = false;  ///< the guidance ran this cycle (RouteGuidance::report() has its route)
  bool perception_exception = false;  ///< B_k
  bool no_certified_action = false;   ///< N_k
  bool violation = false;             ///< V_k, judged on the observed pedestrians
  bool miss_one_step = false;         ///< e^{1,raw}_k
  int tracked = 0;                    ///< |J_k|
  StepFaults faults;
  const double* q_eff = nullptr;  ///< H radii q_{k+1}^{tau,eff}, valid until the next step()
  const double* q_raw = nullptr;  ///< H thresholds q_{k+1}^{tau,raw}
  double cycle_time_s = 0.0;      ///< wall time of this step()
};

/// Algorithm 1 as one class.
///
/// Preconditions: `Dynamics` satisfies the dynamics contract (docs/functor_contracts.md) and is
/// the model the robot actually follows at the planning step; `Predictor` satisfies the
/// predictor contract. All storage is allocated in the constructor; `step()` allocates nothing
/// once the solver has warmed up, never throws and never prints.
template <class Dynamics, class Predictor = ConstantVelocityPredictor,
          class NominalPlanner = SoftMpc<Dynamics>>
class CoCoNavPlanner {
  static_assert(is_dynamics_v<Dynamics>, "Dynamics does not satisfy the dynamics contract");
  static_assert(is_predictor_v<Predictor>, "Predictor does not satisfy the predictor contract");

 public:
  using Input = PlannerInput<Dynamics>;
  using Report = StepReport<Dynamics>;
  static constexpr int kNx = Dynamics::kStateSize;
  static constexpr int kNu = Dynamics::kControlSize;

  /// @throws ConfigError when the configuration is inconsistent.
  CoCoNavPlanner(const Dynamics& dynamics, Predictor predictor, const PlannerConfig& config)
      : dynamics_(dynamics),
        predictor_(checked(std::move(predictor), config)),
        config_(validated(config)),
        history_(TrackHistoryConfig{config.history_length, config.max_pedestrians}),
        archive_(make_archive_config(config)),
        calibrator_(planner_calibrator_configs(config, dynamics.dt())),
        raw_forecast_(config.horizon, config.max_pedestrians),
        forecast_(config.horizon, config.max_pedestrians),
        nominal_(dynamics, make_mpc_config(config)),
        guidance_(config.guidance),
        certifier_(config.certifier),
        library_(dynamics, config.contingency, config.horizon),
        filter_(config.filter, config.horizon),
        ledger_(LedgerConfig{config.calibrator.alpha(), c_sat_of(config.calibrator)}) {
    q_raw_.assign(static_cast<std::size_t>(config.horizon), 0.0);
    q_eff_.assign(static_cast<std::size_t>(config.horizon), 0.0);
    reset();
    // A predictor configured for another horizon would fail on every cycle (and the robot
    // would brake forever): ask it once for a forecast of this horizon, on no tracks.
    raw_forecast_.clear();
    detail::require(predictor_(static_cast<const TrackHistory&>(history_), raw_forecast_),
                    "PlannerConfig::horizon",
                    "the predictor refuses forecasts of this horizon (is its own horizon "
                    "configured to the same H?)");
    raw_forecast_.clear();
  }

  /// One cycle of Algorithm 1: score, calibrate, predict, solve, certify, select, archive.
  const Report& step(const Input& in) noexcept {
    const auto t0 = std::chrono::steady_clock::now();
    Report& r = report_;
    r = Report{};
    r.k = k_;
    const Vec2 p = dynamics_.position(in.state.data());
    static const std::vector<PedestrianObservation> kNone;
    const std::vector<PedestrianObservation>& peds = in.pedestrians ? *in.pedestrians : kNone;
    static const StaticObstacles kNoObstacles;
    const StaticObstacles& obstacles = in.obstacles ? *in.obstacles : kNoObstacles;

    // A non-finite stamp is rejected even on the first call: accepting NaN or +inf would make
    // every later stamp compare as "not increasing" and lock the planner in the brake.
    const bool time_ok = std::isfinite(in.time_s) && (k_ == 0 || in.time_s > last_time_s_);
    const bool state_ok = in.state.allFinite();
    r.faults.time_rejected = !time_ok;
    r.faults.state_non_finite = !state_ok;

    // Lines 1-3: observe, evaluate the delayed scores, update the calibrators. A frame with a
    // bad time stamp or state is not used for calibration at all.
    // V_k is judged on every frame, rejected or not (a non-finite state or pedestrian counts
    // as a violation: its clearance cannot be shown to be safe).
    r.violation = violation(p, config_.certifier.robot_radius_m, peds, config_.certifier.d_safe_m);
    bool b = false;
    if (time_ok && state_ok) {
      last_time_s_ = in.time_s;
      const TrackUpdateStatus ts = history_.update(k_, peds);
      r.faults.observations_rejected =
          ts.rejected_non_finite + ts.rejected_duplicate + ts.rejected_overflow;
      // A rejected entry is a pedestrian whose position we cannot use: conservatively a
      // perception exception (its forecast, if any, cannot be scored or trusted).
      b = r.faults.observations_rejected > 0 || ts.time_rejected;
      const ArchiveReport& ar = archive_.evaluate(k_, history_, p);
      b = b || ar.perception_exception();
      // A certified action at k-1 whose forecast could not be archived leaves step k unscored:
      // nothing else would charge a violation at k, so it is a perception exception.
      b = b || (k_ > 0 && !ar.one_step_issued && !last_no_certified_);
      for (int tau = 1; tau <= config_.horizon; ++tau) {
        const HorizonScore& hs = ar.per_tau[static_cast<std::size_t>(tau - 1)];
        if (!hs.available) continue;
        double issued = hs.issued_q_raw;
        if (config_.feedback == CalibrationFeedback::kEffectiveThreshold && issued < 0.0)
          issued = 0.0;  // e^eff = 1{s > max(0, q^raw)}; NaN stays NaN (rejected)
        const CalibrationUpdate u = calibrator_.update(tau, hs.score, issued);
        if (tau == 1) {
          // A one-step score the calibrator refuses (non-finite after overflow) cannot show
          // coverage: charged to B rather than silently counted as covered.
          if (u.status == CalibrationStatus::kOk) {
            r.miss_one_step = u.miss;
          } else {
            b = true;
          }
        }
      }
    } else {
      b = true;
    }
    r.perception_exception = b;
    // The ledger pairs V_{k}, e_{k}, B_{k} with N_{k-1} (Theorem 1, shifted by one).
    if (k_ > 0) {
      ledger_.record(LedgerEntry{r.violation, r.miss_one_step, b, last_no_certified_, last_mode_});
    }
    for (int tau = 1; tau <= config_.horizon; ++tau) {
      q_raw_[static_cast<std::size_t>(tau - 1)] = calibrator_.q_raw(tau);
      q_eff_[static_cast<std::size_t>(tau - 1)] = calibrator_.q_eff(tau);
    }
    r.q_raw = q_raw_.data();
    r.q_eff = q_eff_.data();

    // Line 4: predict. A failing predictor leaves no valid forecast: nothing can be certified
    // against the tracked pedestrians, so the filter ends in the brake with N_k = 1.
    bool forecast_ok = time_ok && state_ok;
    forecast_.clear();
    if (forecast_ok) {
      forecast_ok = run_predictor(r.faults, p);
      r.tracked = forecast_.size();
    }

    // Lines 5-6: the relaxed planner proposes Z_nom (never trusted as safe).
    const Rollout* nominal = nullptr;
    MpcReference reference = in.reference;
    if (forecast_ok && config_.guidance.enabled) {
      reference.goal = guidance_.waypoint(p, in.reference.goal, raw_forecast_, obstacles);
      r.guided = true;
    }
    r.reference_goal = reference.goal;
    if (forecast_ok) {
      // The smoothness term is anchored on the command actually applied last cycle, which
      // is a contingency's or the brake's when the nominal was rejected.
      r.solver = nominal_.solve(in.state.data(), reference, forecast_, q_eff_.data(), obstacles,
                                u_prev_.data());
      r.faults.solver_unusable = !r.solver.usable;
      r.faults.deadline_exceeded = !(r.solver.solve_time_s <= config_.deadline_s);
      r.faults.solver_budget_hit = r.solver.status == MpcStatus::kTimeBudget;
      // A rejected observation (NaN, duplicate, beyond capacity) is a pedestrian the forecast
      // does not cover: the nominal, planned around an incomplete crowd, is not executed; the
      // cycle ends in a certified contingency or the brake (and B_k = 1, above).
      if (r.solver.usable && !r.faults.deadline_exceeded && r.faults.observations_rejected == 0)
        nominal = &nominal_.rollout();
    }

    // Lines 7-17: verify and select. The contingency library is generated from the current
    // state and the command applied last cycle.
    library_.set_target(reference.goal);
    if (state_ok) {
      library_.generate(in.state.data(), u_prev_.data());
    } else {
      library_.generate(safe_state_.data(), u_prev_.data());
    }
    if (!forecast_ok) invalidate_forecast();
    const FilterDecision& d =
        filter_.select(nominal, library_, certifier_, forecast_, q_eff_.data(), obstacles);
    const Rollout* chosen = &filter_.selected();
    // Restart of the relaxed planner from the selected roll-out (a second initial guess).
    if constexpr (detail::HasSolveFrom<NominalPlanner>::value) {
      // Only when the nominal was not selected: the restart overwrites the nominal's roll-out,
      // which must stay intact while it is Z_sel (a weak-tier nominal is kept as it is).
      if (config_.verify && config_.nominal_restarts > 0 && forecast_ok &&
          d.mode != Mode::kNominal && r.faults.observations_rejected == 0 &&
          !r.faults.deadline_exceeded && chosen->controls.allFinite()) {
        r.restarted = true;
        r.restart_solver = nominal_.solve_from(in.state.data(), reference, forecast_, q_eff_.data(),
                                               obstacles, u_prev_.data(), chosen->controls.data());
        const bool in_time =
            r.solver.solve_time_s + r.restart_solver.solve_time_s <= config_.deadline_s;
        r.faults.solver_budget_hit =
            r.faults.solver_budget_hit || r.restart_solver.status == MpcStatus::kTimeBudget;
        if (r.restart_solver.usable && in_time &&
            filter_.offer_nominal(nominal_.rollout(), library_, certifier_, forecast_,
                                  q_eff_.data(), obstacles)) {
          r.restart_selected = true;
          chosen = &filter_.selected();
        }
      }
    }
    r.nominal = d.nominal;
    r.selected = d.selected;
    r.mode = d.mode;
    r.contingency = d.kind;
    r.no_certified_action = d.no_certified_action;
    if (!config_.verify && nominal != nullptr) {
      // Soft-only ablation: execute the nominal whatever its certificate says.
      chosen = nominal;
      r.mode = Mode::kNominal;
      r.selected = d.nominal;
      r.no_certified_action = !d.nominal.certified;
    }

    // Line 18: archive the issued forecast with its thresholds q_{k+1}^{tau,raw}.
    if (forecast_ok) archive_.issue(k_, forecast_, q_raw_.data(), p);

    // Line 19: execute the first control.
    r.command = chosen->controls.col(0);
    if (!r.command.allFinite()) r.command.setZero();
    u_prev_ = r.command;
    if (state_ok) safe_state_ = in.state;
    last_no_certified_ = r.no_certified_action;
    last_mode_ = r.mode;
    faults_.add(r.faults);
    ++k_;
    r.cycle_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }

  /// Forgets every track, forecast, calibration state and ledger entry.
  void reset() noexcept {
    calibrator_.reset();
    start_episode();
  }

  /// A new episode of the same deployment: forgets tracks, the forecast archive, the warm
  /// start, the fault tally and the ledger, and keeps the calibrators' state (the radii carry
  /// over). The step index and time stamps start again (time may restart from any value).
  void start_episode() noexcept {
    history_.reset();
    archive_.reset();
    nominal_.reset();
    ledger_ = SafetyLedger(LedgerConfig{config_.calibrator.alpha(), c_sat_of(config_.calibrator)});
    forecast_.clear();
    faults_ = FaultTally{};
    u_prev_.setZero();
    safe_state_.setZero();
    k_ = 0;
    last_time_s_ = -std::numeric_limits<double>::infinity();
    last_no_certified_ = false;
    last_mode_ = Mode::kBraking;
  }

  /// Continues the calibrators from a saved state (HorizonCalibrator::snapshot(), or a file
  /// read with conformal/calibration_state.hpp), e.g. an offline calibration on recorded data.
  /// Call between cycles. @throws ConfigError when the state does not fit (the calibrators are
  /// then unchanged).
  void restore_calibration(const std::vector<CalibratorStateSnapshot>& states) {
    calibrator_.restore(states);
  }
  /// The calibrators, for saving their state (conformal/calibration_state.hpp).
  const HorizonCalibrator& calibration() const noexcept { return calibrator_; }

  const PlannerConfig& config() const noexcept { return config_; }
  const Report& last_report() const noexcept { return report_; }
  const SafetyLedger& ledger() const noexcept { return ledger_; }
  /// Faults counted since construction or reset().
  const FaultTally& faults() const noexcept { return faults_; }
  const HorizonCalibrator& calibrator() const noexcept { return calibrator_; }
  const ForecastArchive& archive() const noexcept { return archive_; }
  const TrackHistory& tracks() const noexcept { return history_; }
  const Forecast& forecast() const noexcept { return forecast_; }
  const Certifier& certifier() const noexcept { return certifier_; }
  const ContingencyLibrary<Dynamics>& contingencies() const noexcept { return library_; }
  const Rollout& selected_rollout() const noexcept { return filter_.selected(); }
  /// The safety filter; `filter().decision()` is the last cycle's selection in full (e.g.
  /// FilterDecision::continuation_certified).
  const SafetyFilter<Dynamics>& filter() const noexcept { return filter_; }
  NominalPlanner& nominal_planner() noexcept { return nominal_; }
  /// The route guidance (its report() is the last cycle's route when StepReport::guided).
  const RouteGuidance& guidance() const noexcept { return guidance_; }
  Predictor& predictor() noexcept { return predictor_; }
  const Dynamics& dynamics() const noexcept { return dynamics_; }

 private:
  static const PlannerConfig& validated(const PlannerConfig& c) {
    c.validate();
    return c;
  }
  // Runs before config_ is initialised (member order), so it validates the config first: a
  // bad field is reported by name before the predictor's horizon is compared with it.
  static Predictor checked(Predictor&& p, const PlannerConfig& c) {
    c.validate();
    if constexpr (detail::PredictorHorizon<Predictor>::kKnown) {
      detail::require(detail::PredictorHorizon<Predictor>::get(p) == c.horizon,
                      "PlannerConfig::horizon", "differs from the predictor's horizon");
    }
    return std::move(p);
  }
  static ArchiveConfig make_archive_config(const PlannerConfig& c) {
    ArchiveConfig a;
    a.horizon = c.horizon;
    a.max_tracks = c.max_pedestrians;
    a.score = c.score;
    a.relevance_radius_m = std::min(c.exception_radius_m, c.relevance_radius_m);
    return a;
  }
  static SoftMpcConfig make_mpc_config(const PlannerConfig& c) {
    SoftMpcConfig m = c.mpc;
    m.horizon = c.horizon;
    m.robot_radius_m = c.certifier.robot_radius_m;
    m.d_safe_m = c.certifier.d_safe_m;
    return m;
  }
  /// Proposition 1 holds for CPI only; the other calibrators carry no finite-sample bound.
  static double c_sat_of(const CalibratorConfig& c) {
    return c.method == CalibratorMethod::kCpi ? c.cpi.c_sat
                                              : std::numeric_limits<double>::infinity();
  }

  /// The motion factor of track i (history index): coconav::motion_scale with this
  /// configuration's scales at the dynamics' step.
  double motion_scale(int i) const noexcept {
    return coconav::motion_scale(history_, i, dynamics_.dt(), config_.acceleration_scale_s2pm,
                                 config_.acceleration_scale_max, config_.new_track_scale);
  }

  /// Runs the user's predictor on every track, catching everything, then keeps the forecasts
  /// of the safety-relevant tracks (J_k: within relevance_radius_m of the robot). Fails when a
  /// relevant track has no forecast or a non-finite one.
  bool run_predictor(StepFaults& f, const Vec2& robot) noexcept {
    bool ok = false;
    raw_forecast_.clear();
    try {
      ok = predictor_(static_cast<const TrackHistory&>(history_), raw_forecast_);
    } catch (...) {
      f.predictor_threw = true;
      ok = false;
    }
    if (raw_forecast_.horizon() != config_.horizon ||
        raw_forecast_.capacity() != config_.max_pedestrians) {
      // The predictor replaced `out` (against the contract): restore the storage so that the
      // next cycle starts from the right sizes (allocates, on this fault path only).
      raw_forecast_ = Forecast(config_.horizon, config_.max_pedestrians);
      ok = false;
    }
    if (!ok) {
      f.predictor_failed = true;
      return false;
    }
    const double r2 = config_.relevance_radius_m * config_.relevance_radius_m;
    for (int i = 0; i < history_.size(); ++i) {
      if ((history_.position(i, 0) - robot).squaredNorm() > r2) continue;
      const int src = raw_forecast_.find(history_.id(i));
      if (src < 0) {
        f.forecast_incomplete = true;
        return false;
      }
      // The body radius is the observed one: a predictor cannot shrink a pedestrian.
      const int dst = forecast_.add(history_.id(i), history_.radius(i));
      if (dst < 0) {  // more relevant tracks than capacity: cannot certify against all
        f.forecast_incomplete = true;
        return false;
      }
      for (int tau = 1; tau <= config_.horizon; ++tau) {
        const Vec2& y = raw_forecast_.at(src, tau);
        if (!y.allFinite()) {
          f.predictor_failed = true;
          return false;
        }
        forecast_.at(dst, tau) = y;
      }
      const double sigma = raw_forecast_.scale(src) * motion_scale(i);
      if (!(std::isfinite(sigma) && sigma > 0.0)) {
        f.predictor_failed = true;
        return false;
      }
      forecast_.set_scale(dst, sigma);
    }
    return true;
  }

  /// Makes the certifier reject every roll-out while pedestrians are tracked: one entry per
  /// tracked pedestrian with a non-finite forecast. With no tracked pedestrian and a valid
  /// state the forecast is simply empty.
  void invalidate_forecast() noexcept {
    forecast_.clear();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const int n = !history_.empty() ? history_.size() : 1;
    for (int i = 0; i < n && i < forecast_.capacity(); ++i) {
      const int j = forecast_.add(i < history_.size() ? history_.id(i) : -1, 0.0);
      for (int tau = 1; tau <= config_.horizon; ++tau) forecast_.at(j, tau) = Vec2(nan, nan);
    }
  }

  Dynamics dynamics_;
  Predictor predictor_;
  PlannerConfig config_;
  TrackHistory history_;
  ForecastArchive archive_;
  HorizonCalibrator calibrator_;
  Forecast raw_forecast_;  ///< the predictor's output for every track
  Forecast forecast_;      ///< Yhat_k over J_k, the safety-relevant tracks
  NominalPlanner nominal_;
  RouteGuidance guidance_;
  Certifier certifier_;
  ContingencyLibrary<Dynamics> library_;
  SafetyFilter<Dynamics> filter_;
  SafetyLedger ledger_;
  std::vector<double> q_raw_;
  std::vector<double> q_eff_;
  Report report_;
  FaultTally faults_;
  Eigen::Matrix<double, kNu, 1> u_prev_ = Eigen::Matrix<double, kNu, 1>::Zero();
  Eigen::Matrix<double, kNx, 1> safe_state_ = Eigen::Matrix<double, kNx, 1>::Zero();
  std::int64_t k_ = 0;
  double last_time_s_ = 0.0;
  bool last_no_certified_ = false;
  Mode last_mode_ = Mode::kBraking;
};

}  // namespace coconav
