// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// CoCoNav and its ablations as `eval::Planner`s: an adapter around the reference composition
/// `CoCoNavPlanner<Unicycle>` (planner.hpp, Algorithm 1) for the closed-loop evaluation.
///
/// The adapter builds the robot model from the `EpisodeContext` (planning step and limits of the
/// simulated robot), uses the same `ConstantVelocityPredictor` as the baselines, and reports the
/// library's observables: the executed mode, N_k, B_k, per-horizon calibration (q_eff, the
/// delayed score and the threshold issued with it), the forecast over J_k, the executed roll-out
/// and the safety ledger. The variants of the paper's tables are configurations of the same
/// class, built by `coconav_variant_config()`; docs/evaluation.md lists the chosen parameters.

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
#include "coconav/eval/planner_interface.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/predict/helbing_molnar.hpp"
#include "coconav/predict/learned.hpp"
#include "coconav/predict/social_force.hpp"

namespace coconav::eval {

/// The CoCoNav-family variants of the paper's Tables I-IV. The ablations (soft-only to aci-mpc)
/// change the paper's Algorithm 1 (`coconav-paper`), as in the paper's tables.
enum class CoCoNavVariant {
  kCoCoNav,        ///< the library's composition: PlannerConfig's defaults (docs/guarantees.md)
  kCoCoNavPaper,   ///< the paper's Algorithm 1: CPI, stacked score, full-horizon certificate
  kCoCoNavOracle,  ///< kCoCoNav with the simulator's true future positions as the forecast
  kCoCoNavSocialForce,  ///< kCoCoNav with SocialForcePredictor
  kCoCoNavLearned,      ///< kCoCoNav with LearnedPredictor (shipped weights)
  /// kCoCoNav with HelbingMolnarPredictor at the crowd model's parameters (a model-matched
  /// predictor: it knows the simulator's force law, not its goals or speeds)
  kCoCoNavHelbingMolnar,
  kSoftOnly,     ///< Table IV "Soft-only MPC": verification off (nominal always executed)
  kQuasiHard,    ///< Table IV "Quasi-hard MPC": penalty weights x1000, verification off
  kPControlMpc,  ///< Table II/III "Conformal P-control MPC": quantile tracker, verification on
  kAciMpc,       ///< Table II "ACI": adaptive conformal inference, verification on
};

/// Command-line name of a variant ("coconav", "soft-only", ...).
inline const char* to_string(CoCoNavVariant v) noexcept {
  switch (v) {
    case CoCoNavVariant::kCoCoNav:
      return "coconav";
    case CoCoNavVariant::kCoCoNavPaper:
      return "coconav-paper";
    case CoCoNavVariant::kCoCoNavOracle:
      return "coconav-oracle";
    case CoCoNavVariant::kCoCoNavSocialForce:
      return "coconav-sf";
    case CoCoNavVariant::kCoCoNavLearned:
      return "coconav-learned";
    case CoCoNavVariant::kCoCoNavHelbingMolnar:
      return "coconav-hm";
    case CoCoNavVariant::kSoftOnly:
      return "soft-only";
    case CoCoNavVariant::kQuasiHard:
      return "quasi-hard";
    case CoCoNavVariant::kPControlMpc:
      return "pcontrol-mpc";
    case CoCoNavVariant::kAciMpc:
      return "aci-mpc";
  }
  return "coconav";
}

/// Which predictor the CoCoNav-family methods of the evaluation use.
enum class EvalPredictorKind {
  kConstantVelocity,  ///< ConstantVelocityPredictor (the predictor every method shares)
  kSocialForce,       ///< SocialForcePredictor (predict/social_force.hpp), robot state included
  kLearned,           ///< LearnedPredictor (predict/learned.hpp) with the shipped weights
  /// HelbingMolnarPredictor (predict/helbing_molnar.hpp) with the crowd model's parameters,
  /// the crowd's obstacles and, in robot-aware crowds, the robot
  kHelbingMolnar,
};

/// Configuration of the adapter. `planner.horizon`, the certifier's robot radius and the robot
/// model are overwritten from the `EpisodeContext` in `reset()`; everything else is used as is.
struct CoCoNavEvalConfig {
  std::string name = "coconav";    ///< reported by `name()`
  PlannerConfig planner;           ///< the whole pipeline (see `evaluation_planner_config`)
  double desired_speed_mps = 0.6;  ///< cruise speed of the MPC reference, m/s, >= 0
  bool fill_predictions = true;    ///< copy the forecast over J_k into PlanningOutput (figures)
  /// Forecast with the simulator's true future positions (PlanningInput::future, requested by
  /// wants_future()); tracks without a future fall back to constant velocity.
  bool oracle = false;
  /// With `oracle`: the forecast is truth + f (predictor - truth), f in [0, 1], i.e. the
  /// predictor's (constant velocity's) error scaled by f. 0 (default): the exact future; 1:
  /// the predictor alone. How much better than constant velocity a predictor must be for a
  /// scene to become navigable (docs/results.md, "How good must the forecasts be").
  double oracle_error_fraction = 0.0;
  /// Continuous deployment: reset() keeps the calibrators' state from the previous episode
  /// (tracks, archive, warm start and ledger start afresh).
  bool carry_calibration = false;
  EvalPredictorKind predictor = EvalPredictorKind::kConstantVelocity;  ///< forecasts of J_k
  /// Weight file of EvalPredictorKind::kLearned. The project's own programs are compiled with
  /// the absolute path of data/predictors/learned_mlp.txt (COCONAV_LEARNED_WEIGHTS_FILE); a
  /// relative path is read from the working directory.
  std::string learned_weights_path =
#ifdef COCONAV_LEARNED_WEIGHTS_FILE
      COCONAV_LEARNED_WEIGHTS_FILE;
#else
      "data/predictors/learned_mlp.txt";
#endif
  /// EvalPredictorKind::kLearned: LearnedPredictorConfig::online_blend (docs/prediction.md,
  /// "Online blend"; on by default, as in LearnedPredictorConfig); the blend starts afresh with
  /// every episode's pipeline.
  bool learned_online_blend = LearnedPredictorConfig{}.online_blend;

  /// @throws ConfigError naming the first invalid field.
  void validate() const {
    coconav::detail::require(!name.empty(), "CoCoNavEvalConfig::name", "must not be empty");
    coconav::detail::require(std::isfinite(desired_speed_mps) && desired_speed_mps >= 0.0,
                             "CoCoNavEvalConfig::desired_speed_mps", "must be finite and >= 0");
    coconav::detail::require(oracle_error_fraction >= 0.0 && oracle_error_fraction <= 1.0,
                             "CoCoNavEvalConfig::oracle_error_fraction", "must be in [0, 1]");
    planner.validate();
  }
};

/// The evaluation's timing and capacity settings on top of `base`: timing is iteration-limited
/// only (the MPC's soft time budget and the planner's hard deadline are +inf) so that results do
/// not depend on the load of the machine; the measured cycle time is still reported.
inline PlannerConfig with_evaluation_settings(PlannerConfig c, int horizon, int history_length,
                                              int max_pedestrians, double robot_radius_m) {
  const double inf = std::numeric_limits<double>::infinity();
  c.horizon = horizon;
  c.history_length = history_length;
  c.max_pedestrians = max_pedestrians;
  c.relevance_radius_m = 5.0;
  c.initial_radius_rate_mps = 0.3;
  c.certifier.robot_radius_m = robot_radius_m;
  c.certifier.d_safe_m = 0.1;
  c.certifier.epsilon_m = 0.02;
  c.mpc.max_pedestrians = max_pedestrians < 32 ? max_pedestrians : 32;
  c.mpc.max_iterations = 20;
  c.mpc.time_budget_s = inf;
  c.deadline_s = inf;
  c.verify = true;
  return c;
}

/// The `coconav` pipeline of the closed-loop evaluation: PlannerConfig's defaults with the
/// evaluation settings (docs/evaluation.md "CoCoNav parameters").
inline PlannerConfig evaluation_planner_config(int horizon = 12, int history_length = 8,
                                               int max_pedestrians = 64,
                                               double robot_radius_m = 0.35) {
  return with_evaluation_settings(PlannerConfig{}, horizon, history_length, max_pedestrians,
                                  robot_radius_m);
}

/// The `coconav-paper` pipeline: paper_planner_config() with the evaluation settings.
inline PlannerConfig evaluation_paper_config(int horizon = 12, int history_length = 8,
                                             int max_pedestrians = 64,
                                             double robot_radius_m = 0.35) {
  return with_evaluation_settings(paper_planner_config(), horizon, history_length, max_pedestrians,
                                  robot_radius_m);
}

/// Cruise speed of the `coconav` composition in the evaluation, m/s (the simulated robot's
/// v_max); the paper preset and the ablations keep MethodOptions::desired_speed_mps.
inline constexpr double kCompositionCruiseMps = 1.0;

/// The adapter configuration of one variant, from the shared settings of the evaluation.
inline CoCoNavEvalConfig coconav_variant_config(CoCoNavVariant v, int horizon, int history_length,
                                                int max_pedestrians, double robot_radius_m,
                                                double desired_speed_mps) {
  CoCoNavEvalConfig c;
  c.name = to_string(v);
  const bool composition = v == CoCoNavVariant::kCoCoNav || v == CoCoNavVariant::kCoCoNavOracle ||
                           v == CoCoNavVariant::kCoCoNavSocialForce ||
                           v == CoCoNavVariant::kCoCoNavLearned ||
                           v == CoCoNavVariant::kCoCoNavHelbingMolnar;
  c.planner =
      composition
          ? evaluation_planner_config(horizon, history_length, max_pedestrians, robot_radius_m)
          : evaluation_paper_config(horizon, history_length, max_pedestrians, robot_radius_m);
  // The composition cruises at the robot's top speed: a robot that stays in a crowd longer
  // meets more pedestrians who do not see it (measured on the development seeds, docs/results.md).
  c.desired_speed_mps =
      composition ? std::max(desired_speed_mps, kCompositionCruiseMps) : desired_speed_mps;
  switch (v) {
    case CoCoNavVariant::kCoCoNav:
    case CoCoNavVariant::kCoCoNavPaper:
      break;
    case CoCoNavVariant::kCoCoNavOracle:
      c.oracle = true;
      break;
    case CoCoNavVariant::kCoCoNavSocialForce:
      c.predictor = EvalPredictorKind::kSocialForce;
      break;
    case CoCoNavVariant::kCoCoNavLearned:
      c.predictor = EvalPredictorKind::kLearned;
      break;
    case CoCoNavVariant::kCoCoNavHelbingMolnar:
      c.predictor = EvalPredictorKind::kHelbingMolnar;
      break;
    case CoCoNavVariant::kSoftOnly:
      c.planner.verify = false;
      break;
    case CoCoNavVariant::kQuasiHard:
      c.planner.verify = false;
      c.planner.mpc.weights.pedestrian *= 1000.0;
      c.planner.mpc.weights.obstacle *= 1000.0;
      break;
    case CoCoNavVariant::kPControlMpc:
      c.planner.calibrator.method = CalibratorMethod::kQuantileTracker;
      break;
    case CoCoNavVariant::kAciMpc:
      c.planner.calibrator.method = CalibratorMethod::kAci;
      break;
  }
  return c;
}

/// One parameter of the pipeline that `apply_planner_override()` can set by name, as the
/// benchmark's `--set KEY=VALUE` exposes it (docs/evaluation.md, "Overriding parameters").
struct PlannerOverrideKey {
  const char* key;  ///< dotted path of the field in `PlannerConfig`, e.g. "certifier.d_safe_m"
  bool integer;     ///< the field is an `int`: the value must be integral
  const char* description;              ///< one line for the help text
  void (*set)(PlannerConfig&, double);  ///< writes the value (no validation)
};

/// The keys `apply_planner_override()` knows, in help-text order.
inline const std::vector<PlannerOverrideKey>& planner_override_keys() {
  static const std::vector<PlannerOverrideKey> keys = {
      {"certifier.d_safe_m", false, "required clearance d_safe, m",
       [](PlannerConfig& c, double v) { c.certifier.d_safe_m = v; }},
      {"certifier.epsilon_m", false, "verification reserve epsilon, m",
       [](PlannerConfig& c, double v) { c.certifier.epsilon_m = v; }},
      {"certifier.obstacle_margin_m", false, "certificate clearance to static obstacles, m",
       [](PlannerConfig& c, double v) { c.certifier.obstacle_margin_m = v; }},
      {"mpc.weights.pedestrian", false, "MPC pedestrian penalty weight, 1/m^2",
       [](PlannerConfig& c, double v) { c.mpc.weights.pedestrian = v; }},
      {"mpc.weights.obstacle", false, "MPC obstacle penalty weight, 1/m^2",
       [](PlannerConfig& c, double v) { c.mpc.weights.obstacle = v; }},
      {"mpc.weights.goal_tracking", false, "MPC goal-tracking weight, 1/m^2",
       [](PlannerConfig& c, double v) { c.mpc.weights.goal_tracking = v; }},
      {"mpc.weights.terminal", false, "MPC terminal weight, 1/m^2",
       [](PlannerConfig& c, double v) { c.mpc.weights.terminal = v; }},
      {"mpc.weights.speed", false, "MPC speed-tracking weight, (s/m)^2",
       [](PlannerConfig& c, double v) { c.mpc.weights.speed = v; }},
      {"mpc.weights.smoothness", false, "MPC command-smoothness weight",
       [](PlannerConfig& c, double v) { c.mpc.weights.smoothness = v; }},
      {"mpc.margin_buffer_m", false, "MPC margin target above d_safe, m",
       [](PlannerConfig& c, double v) { c.mpc.margin_buffer_m = v; }},
      {"mpc.obstacle_margin_m", false, "MPC target clearance to static obstacles, m",
       [](PlannerConfig& c, double v) { c.mpc.obstacle_margin_m = v; }},
      {"mpc.penalty_softness_m", false, "width of the MPC penalty knee, m",
       [](PlannerConfig& c, double v) { c.mpc.penalty_softness_m = v; }},
      {"mpc.q_cap_m", false, "largest radius the MPC plans around, m",
       [](PlannerConfig& c, double v) { c.mpc.q_cap_m = v; }},
      {"mpc.q_cap_rate_mps", false, "MPC radius growth cap, m/s (radius <= rate * tau * dt)",
       [](PlannerConfig& c, double v) { c.mpc.q_cap_rate_mps = v; }},
      {"mpc.radius_weight_scale_m", false,
       "MPC radius-normalised penalty scale, m (default off; 1e12 = off)",
       [](PlannerConfig& c, double v) { c.mpc.radius_weight_scale_m = v; }},
      {"mpc.closing_margin_s", false, "MPC closing-speed margin, s",
       [](PlannerConfig& c, double v) { c.mpc.closing_margin_s = v; }},
      {"mpc.pedestrian_discount", false, "MPC pedestrian weight factor per step, in (0, 1]",
       [](PlannerConfig& c, double v) { c.mpc.pedestrian_discount = v; }},
      {"mpc.max_iterations", true, "Levenberg-Marquardt steps per solve",
       [](PlannerConfig& c, double v) { c.mpc.max_iterations = static_cast<int>(v); }},
      {"mpc.max_pedestrians", true, "pedestrians penalised per solve",
       [](PlannerConfig& c, double v) { c.mpc.max_pedestrians = static_cast<int>(v); }},
      {"relevance_radius_m", false, "safety-relevance radius of J_k, m",
       [](PlannerConfig& c, double v) { c.relevance_radius_m = v; }},
      {"exception_radius_m", false,
       "radius of the perception exception B, m (capped at relevance_radius_m; inf: equal)",
       [](PlannerConfig& c, double v) { c.exception_radius_m = v; }},
      {"initial_radius_rate_mps", false, "prior radius growth before the first score, m/s",
       [](PlannerConfig& c, double v) { c.initial_radius_rate_mps = v; }},
      {"calibrator.alpha", false, "target miscoverage delta (CPI, quantile tracker and ACI)",
       [](PlannerConfig& c, double v) {
         c.calibrator.cpi.alpha = v;
         c.calibrator.quantile_tracker.alpha = v;
         c.calibrator.aci.alpha = v;
       }},
      {"calibrator.cpi.learning_rate", false, "CPI learning rate",
       [](PlannerConfig& c, double v) { c.calibrator.cpi.learning_rate = v; }},
      {"calibrator.cpi.k_i", false, "CPI integrator gain K_I, m",
       [](PlannerConfig& c, double v) { c.calibrator.cpi.k_i = v; }},
      {"calibrator.cpi.proportional_k_i", true,
       "CPI integrator gain relative to the recent score range: 0 no (paper), 1 yes",
       [](PlannerConfig& c, double v) { c.calibrator.cpi.proportional_k_i = v != 0.0; }},
      {"calibrator.cpi.c_sat", false, "CPI saturation constant C_sat",
       [](PlannerConfig& c, double v) { c.calibrator.cpi.c_sat = v; }},
      {"calibrator.method", true, "calibrator: 0 CPI, 1 quantile tracker (P-control), 2 ACI",
       [](PlannerConfig& c, double v) {
         c.calibrator.method = v == 1.0   ? CalibratorMethod::kQuantileTracker
                               : v == 2.0 ? CalibratorMethod::kAci
                               : v == 0.0 ? CalibratorMethod::kCpi
                                          : static_cast<CalibratorMethod>(99);
       }},
      {"score", true, "joint score: 0 stacked (paper), 1 max",
       [](PlannerConfig& c, double v) {
         c.score = v == 0.0 ? JointScore::kStacked
                            : (v == 1.0 ? JointScore::kMax : static_cast<JointScore>(99));
       }},
      {"feedback", true, "calibrator feedback: 0 miss against q_raw (paper), 1 against q_eff",
       [](PlannerConfig& c, double v) {
         c.feedback = v == 0.0   ? CalibrationFeedback::kRawThreshold
                      : v == 1.0 ? CalibrationFeedback::kEffectiveThreshold
                                 : static_cast<CalibrationFeedback>(99);
       }},
      {"certifier.pedestrian_horizon", true, "pedestrian certificate horizon H_c (0: all H)",
       [](PlannerConfig& c, double v) { c.certifier.pedestrian_horizon = static_cast<int>(v); }},
      {"mpc.q_cap_exempt_steps", true, "leading steps exempt from the MPC radius growth cap",
       [](PlannerConfig& c, double v) { c.mpc.q_cap_exempt_steps = static_cast<int>(v); }},
      {"certifier.obstacle_recovery", true,
       "inside an obstacle's margin: 0 nothing certified, 1 certified if not closer",
       [](PlannerConfig& c, double v) { c.certifier.obstacle_recovery = v != 0.0; }},
      {"filter.braking_continuation", true, "certify the braking continuation: 0 no, 1 yes",
       [](PlannerConfig& c, double v) { c.filter.braking_continuation = v != 0.0; }},
      {"filter.continuation_rule", true,
       "failed continuation: 0 not certified, 1 certified on its own (weak tier)",
       [](PlannerConfig& c, double v) {
         c.filter.continuation_rule = v == 0.0   ? ContinuationRule::kRequired
                                      : v == 1.0 ? ContinuationRule::kPreferred
                                                 : static_cast<ContinuationRule>(99);
       }},
      {"delay_learning_rate_exponent", false,
       "calibrator learning rate of horizon tau divided by tau^p (p >= 0; 0: paper)",
       [](PlannerConfig& c, double v) { c.delay_learning_rate_exponent = v; }},
      {"filter.evasive_continuations", true,
       "evasive continuations when the braking one fails: 0 no, 1 yes",
       [](PlannerConfig& c, double v) { c.filter.evasive_continuations = v != 0.0; }},
      {"filter.continuation_hold_steps", true, "steps the stopped continuation stays certified",
       [](PlannerConfig& c, double v) { c.filter.continuation_hold_steps = static_cast<int>(v); }},
      {"filter.fallback", true, "when nothing is certified: 0 brake (paper), 1 least violating",
       [](PlannerConfig& c, double v) {
         c.filter.fallback = v == 0.0   ? FallbackRule::kBrake
                             : v == 1.0 ? FallbackRule::kLeastViolating
                                        : static_cast<FallbackRule>(99);
       }},
      {"filter.static_obstacles_first", true,
       "least-violating fallback: clear of static obstacles first: 0 no, 1 yes",
       [](PlannerConfig& c, double v) { c.filter.static_obstacles_first = v != 0.0; }},
      {"new_track_scale", false, "per-pedestrian scale of a track observed once (>= 1; 1: off)",
       [](PlannerConfig& c, double v) { c.new_track_scale = v; }},
      {"acceleration_scale_s2pm", false,
       "per-pedestrian scale sigma = 1 + c |a| of the calibrated radius, c in s^2/m (0: off)",
       [](PlannerConfig& c, double v) { c.acceleration_scale_s2pm = v; }},
      {"acceleration_scale_max", false, "largest motion factor of that scale, >= 1",
       [](PlannerConfig& c, double v) { c.acceleration_scale_max = v; }},
      {"contingency.include_evasive", true, "evasive contingencies: 0 no (paper), 1 yes",
       [](PlannerConfig& c, double v) { c.contingency.include_evasive = v != 0.0; }},
      {"contingency.side_step_speed_mps", false, "least speed of the evasive side-steps, m/s",
       [](PlannerConfig& c, double v) { c.contingency.side_step_speed_mps = v; }},
      {"contingency.w_progress", false, "J_sec: metres of margin per metre of goal progress",
       [](PlannerConfig& c, double v) { c.contingency.w_progress = v; }},
      {"desired_speed_mps", false,
       "cruise speed of the MPC reference, m/s (set on the adapter, not in PlannerConfig)",
       [](PlannerConfig&, double) {}},
      {"oracle_error_fraction", false,
       "coconav-oracle: forecast = truth + f (constant velocity - truth), f in [0, 1] (adapter)",
       [](PlannerConfig&, double) {}},
      {"learned_online_blend", true,
       "coconav-learned: online blend of the network's residual, 0 off, 1 on (adapter)",
       [](PlannerConfig&, double) {}},
      {"verify", true, "a posteriori verification: 0 off (soft-only), 1 on",
       [](PlannerConfig& c, double v) { c.verify = v != 0.0; }},
      {"mpc.goal_slowdown_radius_m", false, "MPC speed reference slows inside this radius, m",
       [](PlannerConfig& c, double v) { c.mpc.goal_slowdown_radius_m = v; }},
      {"nominal_restarts", true, "re-solves of the MPC from the selected contingency (0 or 1)",
       [](PlannerConfig& c, double v) { c.nominal_restarts = static_cast<int>(v); }},
      {"mpc.lattice_levels", true, "MPC lattice of initial guesses, levels per control (0: off)",
       [](PlannerConfig& c, double v) { c.mpc.lattice_levels = static_cast<int>(v); }},
      {"mpc.lattice_split_steps", true, "steps of the first phase of the lattice guesses",
       [](PlannerConfig& c, double v) { c.mpc.lattice_split_steps = static_cast<int>(v); }},
      {"guidance.enabled", true, "route guidance of the MPC reference: 0 off, 1 on",
       [](PlannerConfig& c, double v) { c.guidance.enabled = v != 0.0; }},
      {"guidance.crowd_weight", false, "route guidance: cost of a metre at a forecast position",
       [](PlannerConfig& c, double v) { c.guidance.crowd_weight = v; }},
      {"guidance.crowd_sigma_m", false, "route guidance: width of each forecast position's cost, m",
       [](PlannerConfig& c, double v) { c.guidance.crowd_sigma_m = v; }},
      {"guidance.cell_m", false, "route guidance: grid cell size, m",
       [](PlannerConfig& c, double v) { c.guidance.cell_m = v; }},
      {"guidance.padding_m", false, "route guidance: grid margin around robot and goal, m",
       [](PlannerConfig& c, double v) { c.guidance.padding_m = v; }},
      {"guidance.lookahead_m", false, "route guidance: waypoint distance along the route, m",
       [](PlannerConfig& c, double v) { c.guidance.lookahead_m = v; }},
      {"guidance.obstacle_clearance_m", false,
       "route guidance: cells this close to a static obstacle are closed, m",
       [](PlannerConfig& c, double v) { c.guidance.obstacle_clearance_m = v; }},
  };
  return keys;
}

/// Sets the field named `key` (see `planner_override_keys()`) of `config` to `value`. The result
/// is not validated here: call `config.validate()` once all overrides are applied.
/// @throws ConfigError (field "PlannerOverride::key") for an unknown key, or (field
///         "PlannerOverride::value") for a non-finite value or a non-integral value of an
///         integer field.
inline void apply_planner_override(PlannerConfig& config, const std::string& key, double value) {
  for (const PlannerOverrideKey& k : planner_override_keys()) {
    if (key != k.key) continue;
    if (!std::isfinite(value))
      throw ConfigError("PlannerOverride::value", "'" + key + "' must be finite");
    if (k.integer && (std::trunc(value) != value || std::fabs(value) > 1e9))
      throw ConfigError("PlannerOverride::value", "'" + key + "' must be an integer");
    k.set(config, value);
    return;
  }
  throw ConfigError("PlannerOverride::key", "unknown key '" + key + "'");
}

/// The evaluation's predictor: constant velocity, social force or the learned one, with the
/// simulator's true future positions substituted for every track that has one when `future` is
/// set (the oracle).
class EvalPredictor {
 public:
  struct Horizon {
    int horizon = 12;
  };
  /// @throws ConfigError when a predictor's configuration or the weight file is invalid.
  EvalPredictor(const ConstantVelocityConfig& config, EvalPredictorKind kind, double dt_s,
                int max_pedestrians, const std::string& weights_path,
                bool crowd_reacts_to_robot = false,
                bool online_blend = LearnedPredictorConfig{}.online_blend)
      : cv_(config), kind_(kind), horizon_{config.horizon} {
    if (kind == EvalPredictorKind::kSocialForce) {
      SocialForceConfig c;
      c.history_length = config.history_length;
      c.horizon = config.horizon;
      c.dt_s = dt_s;
      c.max_pedestrians = max_pedestrians;
      sf_ = std::make_shared<SocialForcePredictor>(c);
    } else if (kind == EvalPredictorKind::kLearned) {
      LearnedPredictorConfig c;
      c.horizon = config.horizon;
      c.dt_s = dt_s;
      c.max_pedestrians = max_pedestrians;
      c.online_blend = online_blend;
      learned_ = std::make_shared<LearnedPredictor>(c, weights_path);
    } else if (kind == EvalPredictorKind::kHelbingMolnar) {
      HelbingMolnarConfig c;  // the crowd model's parameters (docs/evaluation.md)
      c.horizon = config.horizon;
      c.dt_s = dt_s;
      c.max_pedestrians = max_pedestrians;
      c.robot_v0_m2ps2 = crowd_reacts_to_robot ? c.ped_v0_m2ps2 : 0.0;
      hm_ = std::make_shared<HelbingMolnarPredictor>(c);
    }
  }
  const Horizon& config() const noexcept { return horizon_; }
  /// True future positions for this cycle (index tau-1), or nullptr: constant velocity only.
  void set_future(const std::vector<PredictedTrack>* future) noexcept { future_ = future; }
  /// Fraction f of the predictor's error kept when the future is set (CoCoNavEvalConfig).
  void set_error_fraction(double f) noexcept { error_fraction_ = f; }
  /// The robot's state for the social-force predictor (ignored by the others).
  void set_robot(const Vec2& position, const Vec2& velocity) noexcept {
    if (sf_) sf_->set_robot_state(position, velocity);
    if (hm_) hm_->set_robot_state(position, velocity);
  }
  /// The obstacles the pedestrians avoid, for the Helbing-Molnar predictor (not copied).
  void set_crowd_obstacles(const StaticObstacles* obstacles) noexcept {
    if (hm_) hm_->set_obstacles(obstacles);
  }
  void set_obstacles(const StaticObstacles* obstacles) noexcept {
    if (sf_) sf_->set_obstacles(obstacles);
  }

  bool operator()(const TrackHistory& tracks, Forecast& out) noexcept {
    bool ok = false;
    switch (kind_) {
      case EvalPredictorKind::kSocialForce:
        ok = (*sf_)(tracks, out);
        break;
      case EvalPredictorKind::kLearned:
        ok = (*learned_)(tracks, out);
        break;
      case EvalPredictorKind::kHelbingMolnar:
        ok = (*hm_)(tracks, out);
        break;
      case EvalPredictorKind::kConstantVelocity:
        ok = cv_(tracks, out);
        break;
    }
    if (!ok) return false;
    if (future_ == nullptr) return true;
    const int h = out.horizon();
    for (int j = 0; j < out.size(); ++j) {
      for (const PredictedTrack& f : *future_) {
        if (f.id != out.id(j) || static_cast<int>(f.positions.size()) < h) continue;
        for (int tau = 1; tau <= h; ++tau) {
          const Vec2& truth = f.positions[static_cast<std::size_t>(tau - 1)];
          out.at(j, tau) = truth + error_fraction_ * (out.at(j, tau) - truth);
        }
        break;
      }
    }
    return true;
  }

 private:
  ConstantVelocityPredictor cv_;
  EvalPredictorKind kind_;
  Horizon horizon_;
  // Shared so that the predictor stays copyable (the planner takes it by value); each pipeline
  // builds its own.
  std::shared_ptr<SocialForcePredictor> sf_;
  std::shared_ptr<LearnedPredictor> learned_;
  std::shared_ptr<HelbingMolnarPredictor> hm_;
  const std::vector<PredictedTrack>* future_ = nullptr;
  double error_fraction_ = 0.0;
};

/// `CoCoNavPlanner<Unicycle>` behind the evaluation interface. The pipeline is rebuilt in every
/// `reset()` (the robot model comes from the episode); nothing carries over between episodes
/// unless `carry_calibration` keeps the calibrators' state.
class CoCoNavEvalPlanner final : public Planner {
 public:
  using Pipeline = CoCoNavPlanner<Unicycle, EvalPredictor>;

  /// @throws ConfigError when the configuration is invalid.
  explicit CoCoNavEvalPlanner(const CoCoNavEvalConfig& config = CoCoNavEvalConfig{})
      : config_(validated(config)) {}

  std::string name() const override { return config_.name; }

  /// Builds the Unicycle from the episode's dt and limits and a fresh pipeline with the
  /// episode's horizon and robot radius. @throws ConfigError on an inconsistent context.
  void reset(const EpisodeContext& context) override {
    UnicycleConfig u;
    u.dt_s = context.dt_s;
    u.v_min_mps = context.limits.v_min_mps;
    u.v_max_mps = context.limits.v_max_mps;
    u.omega_max_radps = context.limits.omega_max_radps;
    u.a_max_mps2 = context.limits.a_max_mps2;
    u.alpha_max_radps2 = context.limits.alpha_max_radps2;
    PlannerConfig c = config_.planner;
    c.horizon = context.horizon;
    c.certifier.robot_radius_m = context.robot_radius_m;
    const ConstantVelocityConfig cv{c.history_length, c.horizon};
    std::vector<CalibratorStateSnapshot> carried;
    if (config_.carry_calibration && pipeline_ && pipeline_->config().horizon == c.horizon)
      carried = pipeline_->calibration().snapshot();
    pipeline_ = std::make_unique<Pipeline>(
        Unicycle(u),
        EvalPredictor(cv, config_.predictor, context.dt_s, c.max_pedestrians,
                      config_.learned_weights_path, context.crowd_reacts_to_robot,
                      config_.learned_online_blend),
        c);
    pipeline_->predictor().set_crowd_obstacles(context.crowd_obstacles);
    if (!carried.empty()) pipeline_->restore_calibration(carried);
    horizon_ = c.horizon;
  }

  bool wants_future() const override { return config_.oracle; }

  /// One cycle of Algorithm 1. Never throws once `reset()` succeeded (the pipeline does not);
  /// without `reset()` it brakes and reports N_k = B_k = 1.
  PlanningOutput plan(const PlanningInput& input) override {
    PlanningOutput out;
    if (!pipeline_) {
      out.mode = PlanMode::kBraking;
      out.no_certified_action = true;
      out.perception_exception = true;
      return out;
    }
    Pipeline::Input in;
    in.time_s = input.time_s;
    in.state << input.robot.x, input.robot.y, input.robot.theta, input.robot.v, input.robot.omega;
    in.pedestrians = input.pedestrians;
    in.obstacles = input.obstacles;
    in.reference.goal = input.goal;
    in.reference.desired_speed_mps = config_.desired_speed_mps;
    pipeline_->predictor().set_future(config_.oracle ? input.future : nullptr);
    pipeline_->predictor().set_error_fraction(config_.oracle_error_fraction);
    pipeline_->predictor().set_robot(
        Vec2(input.robot.x, input.robot.y),
        input.robot.v * Vec2(std::cos(input.robot.theta), std::sin(input.robot.theta)));
    pipeline_->predictor().set_obstacles(input.obstacles);
    const Pipeline::Report& r = pipeline_->step(in);
    pipeline_->predictor().set_future(nullptr);
    out.v_cmd = r.command[Unicycle::kVCmd];
    out.omega_cmd = r.command[Unicycle::kOmegaCmd];
    out.mode = to_plan_mode(r.mode);
    out.no_certified_action = r.no_certified_action;
    out.perception_exception = r.perception_exception;

    const auto h = static_cast<std::size_t>(horizon_);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.calibration.q_eff.assign(r.q_eff, r.q_eff + horizon_);
    out.q_eff = out.calibration.q_eff;
    out.calibration.score.assign(h, nan);
    out.calibration.issued_q_raw.assign(h, nan);
    const ArchiveReport& ar = pipeline_->archive().report();
    out.calibration.errors.assign(h, {});
    if (!r.faults.time_rejected && !r.faults.state_non_finite && ar.per_tau.size() >= h) {
      for (std::size_t t = 0; t < h; ++t) {
        if (!ar.per_tau[t].available) continue;
        out.calibration.score[t] = ar.per_tau[t].score;
        // The threshold the miss is judged against by this configuration's feedback rule.
        double issued = ar.per_tau[t].issued_q_raw;
        if (pipeline_->config().feedback == CalibrationFeedback::kEffectiveThreshold &&
            issued < 0.0)
          issued = 0.0;
        out.calibration.issued_q_raw[t] = issued;
        const int tau = static_cast<int>(t) + 1;
        const double* e = pipeline_->archive().errors(tau);
        out.calibration.errors[t].assign(e, e + pipeline_->archive().error_count(tau));
      }
    }
    if (config_.fill_predictions) {
      const Forecast& f = pipeline_->forecast();
      out.predictions.reserve(static_cast<std::size_t>(f.size()));
      for (int j = 0; j < f.size(); ++j) {
        PredictedTrack p;
        p.id = f.id(j);
        p.radius_m = f.radius(j);
        p.positions.reserve(h);
        for (int tau = 1; tau <= horizon_; ++tau) p.positions.push_back(f.at(j, tau));
        if (p.positions.empty() || !p.positions.front().allFinite()) continue;
        out.predictions.push_back(std::move(p));
      }
    }
    const Rollout& z = pipeline_->selected_rollout();
    out.planned_path.reserve(static_cast<std::size_t>(z.positions.size()));
    for (const Vec2& p : z.positions) out.planned_path.push_back(p);
    return out;
  }

  /// The ledger of the current episode (safety/ledger.hpp): V, e, B, N and the Theorem 1 bound.
  std::optional<LedgerSummary> ledger() const override {
    if (!pipeline_) return std::nullopt;
    const LedgerReport l = pipeline_->ledger().report();
    LedgerSummary s;
    s.steps = l.steps;
    s.violation_rate = l.violation_rate;
    s.miss_rate = l.miss_rate;
    s.exception_rate = l.exception_rate;
    s.r_T = l.r_T;
    s.bound = l.bound;
    s.nominal = l.nominal;
    s.contingency = l.contingency;
    s.braking = l.braking;
    s.no_certified = l.no_certified;
    s.perception_exceptions = l.perception_exceptions;
    s.pathwise_failures = l.pathwise_failures;
    return s;
  }

  const CoCoNavEvalConfig& config() const noexcept { return config_; }
  /// The pipeline of the current episode (nullptr before the first `reset()`).
  const Pipeline* pipeline() const noexcept { return pipeline_.get(); }

 private:
  static const CoCoNavEvalConfig& validated(const CoCoNavEvalConfig& c) {
    c.validate();
    return c;
  }
  static PlanMode to_plan_mode(Mode m) noexcept {
    switch (m) {
      case Mode::kNominal:
        return PlanMode::kNominal;
      case Mode::kContingency:
        return PlanMode::kContingency;
      case Mode::kBraking:
        return PlanMode::kBraking;
    }
    return PlanMode::kOther;
  }

  CoCoNavEvalConfig config_;
  std::unique_ptr<Pipeline> pipeline_;
  int horizon_ = 12;
};

}  // namespace coconav::eval
