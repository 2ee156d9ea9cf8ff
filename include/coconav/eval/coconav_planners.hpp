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

namespace coconav::eval {

/// The CoCoNav-family variants of the paper's Tables I-IV.
enum class CoCoNavVariant {
  kCoCoNav,      ///< the paper's method: CPI, stacked score, soft MPC, verification on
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

/// Configuration of the adapter. `planner.horizon`, the certifier's robot radius and the robot
/// model are overwritten from the `EpisodeContext` in `reset()`; everything else is used as is.
struct CoCoNavEvalConfig {
  std::string name = "coconav";    ///< reported by `name()`
  PlannerConfig planner;           ///< the whole pipeline (see `evaluation_planner_config`)
  double desired_speed_mps = 0.6;  ///< cruise speed of the MPC reference, m/s, >= 0
  bool fill_predictions = true;    ///< copy the forecast over J_k into PlanningOutput (figures)

  /// @throws ConfigError naming the first invalid field.
  void validate() const {
    coconav::detail::require(!name.empty(), "CoCoNavEvalConfig::name", "must not be empty");
    coconav::detail::require(std::isfinite(desired_speed_mps) && desired_speed_mps >= 0.0,
                             "CoCoNavEvalConfig::desired_speed_mps", "must be finite and >= 0");
    planner.validate();
  }
};

/// The pipeline parameters used for the closed-loop evaluation (chosen on the development seeds
/// 1-20, see docs/evaluation.md "CoCoNav parameters"). Timing is iteration-limited only: the
/// MPC's soft time budget and the planner's hard deadline are +inf, so that results do not
/// depend on the load of the machine; the measured cycle time is still reported.
inline PlannerConfig evaluation_planner_config(int horizon = 12, int history_length = 8,
                                               int max_pedestrians = 64,
                                               double robot_radius_m = 0.35) {
  const double inf = std::numeric_limits<double>::infinity();
  PlannerConfig c;
  c.horizon = horizon;
  c.history_length = history_length;
  c.max_pedestrians = max_pedestrians;
  c.relevance_radius_m = 5.0;
  c.initial_radius_rate_mps = 0.3;
  c.score = JointScore::kStacked;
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

/// The adapter configuration of one variant, from the shared settings of the evaluation.
inline CoCoNavEvalConfig coconav_variant_config(CoCoNavVariant v, int horizon, int history_length,
                                                int max_pedestrians, double robot_radius_m,
                                                double desired_speed_mps) {
  CoCoNavEvalConfig c;
  c.name = to_string(v);
  c.planner = evaluation_planner_config(horizon, history_length, max_pedestrians, robot_radius_m);
  c.desired_speed_mps = desired_speed_mps;
  switch (v) {
    case CoCoNavVariant::kCoCoNav:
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
      {"mpc.max_iterations", true, "Levenberg-Marquardt steps per solve",
       [](PlannerConfig& c, double v) { c.mpc.max_iterations = static_cast<int>(v); }},
      {"mpc.max_pedestrians", true, "pedestrians penalised per solve",
       [](PlannerConfig& c, double v) { c.mpc.max_pedestrians = static_cast<int>(v); }},
      {"relevance_radius_m", false, "safety-relevance radius of J_k, m",
       [](PlannerConfig& c, double v) { c.relevance_radius_m = v; }},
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
      {"calibrator.cpi.c_sat", false, "CPI saturation constant C_sat",
       [](PlannerConfig& c, double v) { c.calibrator.cpi.c_sat = v; }},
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

/// `CoCoNavPlanner<Unicycle>` behind the evaluation interface. The pipeline is rebuilt in every
/// `reset()` (the robot model comes from the episode), so nothing carries over between episodes.
class CoCoNavEvalPlanner final : public Planner {
 public:
  using Pipeline = CoCoNavPlanner<Unicycle>;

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
    pipeline_ = std::make_unique<Pipeline>(Unicycle(u), ConstantVelocityPredictor(cv), c);
    horizon_ = c.horizon;
  }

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
    const Pipeline::Report& r = pipeline_->step(in);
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
    if (!r.faults.time_rejected && !r.faults.state_non_finite && ar.per_tau.size() >= h) {
      for (std::size_t t = 0; t < h; ++t) {
        if (!ar.per_tau[t].available) continue;
        out.calibration.score[t] = ar.per_tau[t].score;
        out.calibration.issued_q_raw[t] = ar.per_tau[t].issued_q_raw;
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
