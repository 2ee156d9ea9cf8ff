// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The registry of evaluated methods: `make_planner(name, options)` builds a fresh planner.
///
/// To add a method: include its header below and add one line to `method_registry()`. Names
/// used by the tables: coconav (the library's composition), coconav-paper (Algorithm 1),
/// coconav-oracle (coconav with true future positions), mppi, acp-mpc, st-planner, soft-only,
/// quasi-hard, pcontrol-mpc, aci-mpc (ablations of coconav-paper). "straight" (GoalSeekingPlanner)
/// is a sanity reference only; "search-oracle", "search-oracle-h12", "search-cv", "search-cvp",
/// "search-sf" and "search-hm" (SearchReferencePlanner) are feasibility references.

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "coconav/eval/acp_mpc.hpp"
#include "coconav/eval/coconav_planners.hpp"
#include "coconav/eval/goal_seeking.hpp"
#include "coconav/eval/mppi.hpp"
#include "coconav/eval/planner_interface.hpp"
#include "coconav/eval/search_reference.hpp"
#include "coconav/eval/st_planner.hpp"

namespace coconav::eval {

/// One `--set KEY=VALUE` of the benchmark: a named field of the CoCoNav pipeline's
/// `PlannerConfig` (keys: `planner_override_keys()` in coconav_planners.hpp).
struct PlannerOverride {
  std::string key;     ///< e.g. "certifier.d_safe_m"
  double value = 0.0;  ///< the new value, in the field's unit
};

/// Settings shared by every method so that all of them plan with the same step, horizon,
/// predictor history, robot and limits as the simulator. Add fields freely (with defaults).
struct MethodOptions {
  double dt_s = 0.2;         ///< planning step, seconds (= EpisodeOptions::planning_dt_s)
  int horizon = 12;          ///< planning/forecast horizon H, steps
  int history_length = 8;    ///< predictor history, steps
  int max_pedestrians = 64;  ///< capacity of forecasts/tracks
  double robot_radius_m = 0.35;
  double pedestrian_radius_m = 0.25;
  double desired_speed_mps = 0.6;  ///< cruise speed of the reference, m/s
  double goal_tolerance_m = 0.3;
  RobotLimits limits;
  /// Applied in order, after the variant's own changes (so `mpc.weights.pedestrian` sets the
  /// absolute weight, also for quasi-hard), to the `PlannerConfig` of the CoCoNav-family methods
  /// (`MethodEntry::uses_planner_config`); the baselines ignore them. Values replace the
  /// evaluation defaults of `evaluation_planner_config()`.
  std::vector<PlannerOverride> planner_overrides;
  /// Continuous deployment (`--continuous`): the CoCoNav-family methods keep their calibrators'
  /// state from one episode of a configuration to the next (run_jobs runs the trials of a
  /// configuration in seed order with one planner).
  bool continuous = false;
};

/// One registry entry. `reference` marks sanity references that `all` leaves out;
/// `uses_planner_config` marks the CoCoNav-family methods, which apply
/// `MethodOptions::planner_overrides`.
struct MethodEntry {
  std::string name;
  std::function<std::unique_ptr<Planner>(const MethodOptions&)> make;
  bool reference = false;
  bool uses_planner_config = false;
};

/// All registered methods, in table order.
inline const std::vector<MethodEntry>& method_registry() {
  static const std::vector<MethodEntry> registry = [] {
    std::vector<MethodEntry> r;
    r.push_back({"straight",
                 [](const MethodOptions& o) -> std::unique_ptr<Planner> {
                   GoalSeekingConfig c;
                   c.desired_speed_mps = o.desired_speed_mps;
                   return std::make_unique<GoalSeekingPlanner>(c);
                 },
                 true, false});
    // Feasibility references (search_reference.hpp): 4 s against the true futures, the same
    // with the 2.4 s forecast horizon, 4 s against constant-velocity extrapolations of the true
    // current velocities, and 4 s against the library's predictors on the observed tracks.
    const auto search_entry = [](const char* name, int steps, SearchForecast forecast) {
      return MethodEntry{
          name,
          [name, steps, forecast](const MethodOptions& o) -> std::unique_ptr<Planner> {
            SearchReferenceConfig c;
            c.horizon_steps = steps;
            c.forecast = forecast;
            c.forecast_horizon = o.horizon;
            c.history_length = o.history_length;
            c.dt_s = o.dt_s;
            return std::make_unique<SearchReferencePlanner>(c, name);
          },
          true, false};
    };
    r.push_back(search_entry("search-oracle", 20, SearchForecast::kOracle));
    r.push_back(search_entry("search-oracle-h12", 12, SearchForecast::kOracle));
    r.push_back(search_entry("search-cv", 20, SearchForecast::kTrueVelocity));
    r.push_back(search_entry("search-cvp", 20, SearchForecast::kConstantVelocityTracks));
    r.push_back(search_entry("search-sf", 20, SearchForecast::kSocialForceTracks));
    r.push_back(search_entry("search-hm", 20, SearchForecast::kHelbingMolnarTracks));
    // Baselines (paper Table I order), then CoCoNav and its ablations.
    r.push_back({"st-planner",
                 [](const MethodOptions& o) -> std::unique_ptr<Planner> {
                   StPlannerAdapterConfig c;
                   c.history_length = o.history_length;
                   c.max_tracks = o.max_pedestrians;
                   return std::make_unique<StPlanner>(c);
                 },
                 false, false});
    r.push_back({"mppi",
                 [](const MethodOptions& o) -> std::unique_ptr<Planner> {
                   MppiPlannerConfig c;
                   c.history_length = o.history_length;
                   c.max_tracks = o.max_pedestrians;
                   return std::make_unique<MppiPlanner>(c);
                 },
                 false, false});
    r.push_back({"acp-mpc",
                 [](const MethodOptions& o) -> std::unique_ptr<Planner> {
                   AcpMpcPlannerConfig c;
                   c.history_length = o.history_length;
                   c.max_tracks = o.max_pedestrians;
                   return std::make_unique<AcpMpcPlanner>(c);
                 },
                 false, false});
    const auto coconav_entry = [](CoCoNavVariant v, bool reference) {
      return MethodEntry{to_string(v),
                         [v](const MethodOptions& o) -> std::unique_ptr<Planner> {
                           CoCoNavEvalConfig c = coconav_variant_config(
                               v, o.horizon, o.history_length, o.max_pedestrians, o.robot_radius_m,
                               o.desired_speed_mps);
                           for (const PlannerOverride& p : o.planner_overrides) {
                             apply_planner_override(c.planner, p.key, p.value);
                             if (p.key == "desired_speed_mps") c.desired_speed_mps = p.value;
                             if (p.key == "oracle_error_fraction") {
                               c.oracle_error_fraction = p.value;
                             }
                             if (p.key == "learned_online_blend") {
                               c.learned_online_blend = p.value != 0.0;
                             }
                           }
                           c.carry_calibration = o.continuous;
                           return std::make_unique<CoCoNavEvalPlanner>(c);
                         },
                         reference, true};
    };
    r.push_back(coconav_entry(CoCoNavVariant::kCoCoNav, false));
    r.push_back(coconav_entry(CoCoNavVariant::kCoCoNavPaper, false));
    r.push_back(coconav_entry(CoCoNavVariant::kCoCoNavOracle, false));
    r.push_back(coconav_entry(CoCoNavVariant::kCoCoNavSocialForce, true));
    r.push_back(coconav_entry(CoCoNavVariant::kCoCoNavHelbingMolnar, true));
    r.push_back(coconav_entry(CoCoNavVariant::kCoCoNavLearned, true));
    r.push_back(coconav_entry(CoCoNavVariant::kSoftOnly, false));
    r.push_back(coconav_entry(CoCoNavVariant::kQuasiHard, false));
    r.push_back(coconav_entry(CoCoNavVariant::kPControlMpc, false));
    r.push_back(coconav_entry(CoCoNavVariant::kAciMpc, false));
    return r;
  }();
  return registry;
}

/// Names of the registered methods; `include_references` adds the references ("straight", the
/// search references and the predictor variants).
inline std::vector<std::string> method_names(bool include_references = false) {
  std::vector<std::string> names;
  for (const MethodEntry& e : method_registry())
    if (include_references || !e.reference) names.push_back(e.name);
  return names;
}

inline bool is_method(const std::string& name) {
  for (const MethodEntry& e : method_registry())
    if (e.name == name) return true;
  return false;
}

/// Whether `name` is a registered CoCoNav-family method (one that applies
/// `MethodOptions::planner_overrides`).
inline bool uses_planner_config(const std::string& name) {
  for (const MethodEntry& e : method_registry())
    if (e.name == name) return e.uses_planner_config;
  return false;
}

/// Position of `name` in the registry (table order), or the registry size when unknown.
inline std::size_t method_rank(const std::string& name) {
  const auto& reg = method_registry();
  for (std::size_t i = 0; i < reg.size(); ++i)
    if (reg[i].name == name) return i;
  return reg.size();
}

/// A fresh planner for `name`. @throws std::invalid_argument for an unknown name; ConfigError
/// (a std::invalid_argument) for an unknown override key or an invalid overridden value.
inline std::unique_ptr<Planner> make_planner(const std::string& name,
                                             const MethodOptions& options) {
  for (const MethodEntry& e : method_registry())
    if (e.name == name) return e.make(options);
  throw std::invalid_argument("unknown method '" + name + "'");
}

}  // namespace coconav::eval
