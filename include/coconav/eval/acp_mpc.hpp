// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// ACP-MPC baseline (Dixit et al. 2023, "Adaptive conformal prediction for motion planning among
/// dynamic agents"), with the conventions of the public ECP-MPC re-implementation:
///   - one ACI state per horizon tau, its coverage judged with a lag: the score s_k^tau of the
///     forecast issued at k - tau against the radius issued with that forecast;
///   - alpha_{t+1}^tau = alpha_t^tau + gamma (alpha - err_t^tau);
///   - radius r^tau = empirical (1 - alpha_t^tau)-quantile of the past scores of horizon tau; when
///     alpha_t^tau <= 0 (the quantile would be infinite) it is capped at the physical bound
///     v_ped_max * tau * dt;
///   - score = max over pedestrians of the displacement error (JointScore::kMax);
///   - the sets are HARD constraints on a sampled control lattice: a candidate path is feasible
///     when every point keeps ||p_tau - yhat_j^tau|| >= R_r + R_j + r^tau (and clears the static
///     obstacles); the cheapest feasible path is executed; none feasible -> stop.
///
/// The project's `AdaptiveConformal` (conformal/aci.hpp) follows the reference ACI code instead
/// (burn-in phases, +inf when alpha_t <= 1/(k+1), "higher" quantile), so the ECP-MPC rule lives
/// here as `AcpHorizonAci`; it reuses the project's score window and NumPy-"linear" quantile.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "coconav/conformal/aci.hpp"
#include "coconav/conformal/defaults.hpp"
#include "coconav/conformal/detail/score_window.hpp"
#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/eval/planner_interface.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/scoring/forecast_archive.hpp"

namespace coconav::eval {

/// ACI parameters of ACP-MPC (one state per horizon).
struct AcpAciConfig {
  double alpha = calibration_defaults::kAlpha;  ///< target miscoverage, in (0, 1)
  /// gamma of alpha_{t+1} = alpha_t + gamma (alpha - err_t), >= 0 (the project's ACI default).
  double learning_rate = calibration_defaults::kAciLearningRate;
  int window_length = static_cast<int>(calibration_defaults::kAciWindowLength);  ///< scores kept
  /// Pedestrian speed bound of the physical cap v * tau * dt used when alpha_t <= 0, m/s.
  double max_pedestrian_speed_mps = 1.5;

  void validate() const {
    using coconav::detail::require;
    require(alpha > 0.0 && alpha < 1.0, "AcpAciConfig::alpha", "must be in (0, 1)");
    require(std::isfinite(learning_rate) && learning_rate >= 0.0, "AcpAciConfig::learning_rate",
            "must be finite and >= 0");
    require(window_length >= 1, "AcpAciConfig::window_length", "must be at least 1");
    require(std::isfinite(max_pedestrian_speed_mps) && max_pedestrian_speed_mps >= 0.0,
            "AcpAciConfig::max_pedestrian_speed_mps", "must be finite and >= 0");
  }
};

/// ECP-MPC's ACI for one horizon tau. The radius it issues is
///   physical_bound                          if alpha_t <= 0 or no score yet,
///   min of the scores (quantile at level 0)  if alpha_t >= 1,
///   quantile_linear(scores, 1 - alpha_t)     otherwise,
/// over the last `window_length` scores (NumPy's default quantile). update() never allocates.
class AcpHorizonAci {
 public:
  /// @param physical_bound_m  v_ped_max * tau * dt, metres, >= 0.
  /// @throws ConfigError if `config` is invalid or the bound is negative / non-finite.
  AcpHorizonAci(const AcpAciConfig& config, double physical_bound_m)
      : config_((config.validate(), config)),
        bound_(physical_bound_m),
        scores_(static_cast<std::size_t>(config.window_length)),
        scratch_(static_cast<std::size_t>(config.window_length), 0.0) {
    coconav::detail::require(std::isfinite(physical_bound_m) && physical_bound_m >= 0.0,
                             "AcpHorizonAci::physical_bound_m", "must be finite and >= 0");
    reset();
  }

  double radius() const noexcept { return radius_; }
  double alpha_t() const noexcept { return alpha_t_; }
  double physical_bound() const noexcept { return bound_; }
  std::int64_t steps() const noexcept { return steps_; }
  /// True when the last issued radius is the physical cap (alpha_t <= 0 or no scores).
  bool capped() const noexcept { return capped_; }

  /// Consumes the lagged score of horizon tau, judged against the radius issued with its forecast.
  /// Returns err_t (true on a miss). Non-finite scores and NaN radii are ignored (false).
  bool update(double score, double issued_radius) noexcept {
    if (!std::isfinite(score) || std::isnan(issued_radius)) return false;
    const bool err = score > issued_radius;
    alpha_t_ += config_.learning_rate * (config_.alpha - (err ? 1.0 : 0.0));
    scores_.push(score);
    ++steps_;
    radius_ = compute_radius();
    return err;
  }

  void reset() noexcept {
    alpha_t_ = config_.alpha;
    steps_ = 0;
    scores_.clear();
    radius_ = compute_radius();
  }

 private:
  double compute_radius() noexcept {
    capped_ = false;
    if (scores_.empty() || alpha_t_ <= 0.0) {
      capped_ = true;
      return bound_;
    }
    const std::size_t n = scores_.copy_newest(scores_.capacity(), scratch_.data());
    const double level = alpha_t_ >= 1.0 ? 0.0 : 1.0 - alpha_t_;
    return coconav::detail::quantile_linear(scratch_.data(), n, level);
  }

  AcpAciConfig config_;
  double bound_;
  coconav::detail::ScoreWindow scores_;
  std::vector<double> scratch_;
  double alpha_t_ = 0.0;
  double radius_ = 0.0;
  bool capped_ = true;
  std::int64_t steps_ = 0;
};

/// The sampled control lattice and the cost of ACP-MPC.
struct AcpMpcConfig {
  int horizon = 12;                                  ///< N, steps of dt_s
  double dt_s = 0.2;                                 ///< planning step, seconds
  std::vector<double> v_values{-0.8, 0.0, 0.8};      ///< lattice speeds, m/s
  std::vector<double> omega_values{-0.7, 0.0, 0.7};  ///< lattice yaw rates, rad/s
  int hold_steps = 4;         ///< each lattice control is held this many steps; horizon % hold == 0
  double stage_weight = 1.0;  ///< sum_{tau=1..N} ||p_tau - goal||^2, per m^2
  double control_weight = 1e-3;   ///< sum_{tau=0..N-1} ||u_tau||^2 (lattice commands)
  double terminal_weight = 10.0;  ///< ||p_N - goal||^2, per m^2
  double robot_radius_m = 0.35;   ///< R_r, metres
  int max_pedestrians = 64;       ///< constrained tracks per cycle; extra tracks are counted
  /// Limits of the Unicycle the candidate paths are rolled out with (dt_s replaced by dt_s
  /// above). The defaults let every lattice command through in one step (the ECP-MPC model has
  /// no acceleration limits); the evaluation adapter uses the simulated robot's limits instead.
  UnicycleConfig robot{0.2, -0.8, 0.8, 0.7, 10.0, 10.0};

  int segments() const noexcept { return hold_steps > 0 ? horizon / hold_steps : 0; }
  /// (|v_values| * |omega_values|)^(horizon / hold_steps); 9^3 = 729 by default.
  int num_paths() const noexcept {
    const int per = static_cast<int>(v_values.size() * omega_values.size());
    int n = 1;
    for (int s = 0; s < segments(); ++s) n *= per;
    return n;
  }
  UnicycleConfig model_config() const {
    UnicycleConfig c = robot;
    c.dt_s = dt_s;
    return c;
  }

  void validate() const {
    using coconav::detail::require;
    require(horizon >= 1, "AcpMpcConfig::horizon", "must be at least 1");
    require(std::isfinite(dt_s) && dt_s > 0.0, "AcpMpcConfig::dt_s", "must be finite and > 0");
    require(!v_values.empty() && v_values.size() <= 16, "AcpMpcConfig::v_values",
            "must hold 1..16 speeds");
    require(!omega_values.empty() && omega_values.size() <= 16, "AcpMpcConfig::omega_values",
            "must hold 1..16 yaw rates");
    for (double v : v_values) require(std::isfinite(v), "AcpMpcConfig::v_values", "must be finite");
    for (double w : omega_values)
      require(std::isfinite(w), "AcpMpcConfig::omega_values", "must be finite");
    require(hold_steps >= 1 && horizon % hold_steps == 0, "AcpMpcConfig::hold_steps",
            "must be >= 1 and divide horizon");
    const int blocks = horizon / std::max(hold_steps, 1);  // exact: hold_steps divides horizon
    require(std::pow(static_cast<double>(v_values.size() * omega_values.size()),
                     static_cast<double>(blocks)) <= 1.0e5,
            "AcpMpcConfig::hold_steps", "lattice larger than 1e5 paths");
    require(std::isfinite(stage_weight) && stage_weight >= 0.0, "AcpMpcConfig::stage_weight",
            "must be finite and >= 0");
    require(std::isfinite(control_weight) && control_weight >= 0.0, "AcpMpcConfig::control_weight",
            "must be finite and >= 0");
    require(std::isfinite(terminal_weight) && terminal_weight >= 0.0,
            "AcpMpcConfig::terminal_weight", "must be finite and >= 0");
    require(std::isfinite(robot_radius_m) && robot_radius_m >= 0.0, "AcpMpcConfig::robot_radius_m",
            "must be finite and >= 0");
    require(max_pedestrians >= 0, "AcpMpcConfig::max_pedestrians", "must be >= 0");
    model_config().validate();
  }
};

/// Outcome of one lattice search.
struct AcpMpcResult {
  bool feasible = false;          ///< some path satisfied every hard constraint
  bool non_finite_input = false;  ///< state, goal or radii not usable: stopped
  int path = -1;                  ///< index of the executed lattice path, -1 when stopped
  int feasible_paths = 0;         ///< how many of the num_paths() candidates were feasible
  double cost = std::numeric_limits<double>::infinity();  ///< cost of the executed path
  double v_cmd = 0.0;                                     ///< m/s (0 when stopped)
  double omega_cmd = 0.0;                                 ///< rad/s (0 when stopped)
  int pedestrians_used = 0;
  int pedestrians_rejected = 0;  ///< non-finite forecasts or over capacity
};

/// The lattice planner with hard inflated-disc constraints. Paths are rolled out with the
/// Unicycle from the current state; all storage is allocated in the constructor.
class AcpMpc {
 public:
  /// @throws ConfigError from `config.validate()`.
  explicit AcpMpc(const AcpMpcConfig& config = AcpMpcConfig{})
      : config_((config.validate(), config)), model_(config_.model_config()) {
    const int n = config_.num_paths();
    const int segs = config_.segments();
    const int per = static_cast<int>(config_.v_values.size() * config_.omega_values.size());
    controls_.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(segs));
    for (int p = 0; p < n; ++p) {
      int code = p;
      for (int s = 0; s < segs; ++s) {  // digit s of p in base `per` is the control of segment s
        controls_[index(p, s)] = code % per;
        code /= per;
      }
    }
    positions_.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(config_.horizon + 1),
                      Vec2::Zero());
    costs_.assign(static_cast<std::size_t>(n), 0.0);
    feasible_.assign(static_cast<std::size_t>(n), 0);
    usable_.assign(static_cast<std::size_t>(std::max(config_.max_pedestrians, 1)), 0);
  }

  const AcpMpcConfig& config() const noexcept { return config_; }
  int num_paths() const noexcept { return static_cast<int>(costs_.size()); }

  /// Lattice command (v, omega) of path `p` at step tau in [0, horizon).
  Vec2 control(int p, int tau) const noexcept {
    const int c = controls_[index(p, tau / config_.hold_steps)];
    const int nw = static_cast<int>(config_.omega_values.size());
    return Vec2(config_.v_values[static_cast<std::size_t>(c / nw)],
                config_.omega_values[static_cast<std::size_t>(c % nw)]);
  }
  /// Position p_tau of path `p` from the last solve(), tau in [0, horizon].
  const Vec2& position(int p, int tau) const noexcept {
    return positions_[static_cast<std::size_t>(p) * static_cast<std::size_t>(config_.horizon + 1) +
                      static_cast<std::size_t>(tau)];
  }
  bool feasible(int p) const noexcept { return feasible_[static_cast<std::size_t>(p)] != 0; }
  double cost(int p) const noexcept { return costs_[static_cast<std::size_t>(p)]; }

  /// Rolls out every lattice path from `x0`, keeps those that satisfy, for tau = 1..N and every
  /// forecast track j, ||p_tau - yhat_j^tau|| >= R_r + R_j + radii[tau-1] and clear the static
  /// obstacles (||p - c|| >= R_r + R_disc, dist(p, segment) >= R_r), and returns the cheapest;
  /// none feasible -> stop (v = omega = 0). `radii` holds `horizon` values (metres; +inf allowed).
  /// `forecast.horizon()` must be >= horizon (extra steps are ignored). Never throws or allocates.
  const AcpMpcResult& solve(const double* x0, const Vec2& goal, const Forecast& forecast,
                            const double* radii, const StaticObstacles& obstacles) noexcept {
    result_ = AcpMpcResult{};
    const int h = config_.horizon;
    bool ok = goal.allFinite() && radii != nullptr && forecast.horizon() >= h;
    for (int i = 0; i < Unicycle::kStateSize && ok; ++i) ok = std::isfinite(x0[i]);
    for (int tau = 0; tau < h && ok; ++tau) ok = !std::isnan(radii[tau]) && radii[tau] >= 0.0;
    if (!ok) {
      result_.non_finite_input = true;
      return result_;
    }
    // Usable tracks (finite forecasts), at most max_pedestrians of them.
    int used = 0;
    for (int j = 0; j < forecast.size(); ++j) {
      bool finite = std::isfinite(forecast.radius(j));
      for (int tau = 1; tau <= h && finite; ++tau) finite = forecast.at(j, tau).allFinite();
      if (!finite || used >= config_.max_pedestrians) {
        ++result_.pedestrians_rejected;
        continue;
      }
      usable_[static_cast<std::size_t>(used++)] = j;
    }
    num_usable_ = used;
    result_.pedestrians_used = used;

    const int n = num_paths();
    for (int p = 0; p < n; ++p) {
      double x[Unicycle::kStateSize];
      double xn[Unicycle::kStateSize];
      std::copy(x0, x0 + Unicycle::kStateSize, x);
      pos(p, 0) = Vec2(x[Unicycle::kX], x[Unicycle::kY]);
      double cost = 0.0;
      bool feasible = true;
      for (int tau = 0; tau < h; ++tau) {
        const Vec2 c = control(p, tau);
        const double u[2] = {c.x(), c.y()};
        model_.step(x, u, xn);
        std::copy(xn, xn + Unicycle::kStateSize, x);
        const Vec2 q(x[Unicycle::kX], x[Unicycle::kY]);
        pos(p, tau + 1) = q;
        cost += config_.stage_weight * (q - goal).squaredNorm() +
                config_.control_weight * c.squaredNorm();
        if (feasible) feasible = clear_of_everything(q, tau + 1, forecast, radii, obstacles);
      }
      cost += config_.terminal_weight * (pos(p, h) - goal).squaredNorm();
      costs_[static_cast<std::size_t>(p)] = cost;
      feasible_[static_cast<std::size_t>(p)] = feasible ? 1 : 0;
      if (feasible) {
        ++result_.feasible_paths;
        if (cost < result_.cost) {
          result_.cost = cost;
          result_.path = p;
        }
      }
    }
    result_.feasible = result_.path >= 0;
    if (result_.feasible) {
      const Vec2 u0 = control(result_.path, 0);
      result_.v_cmd = u0.x();
      result_.omega_cmd = u0.y();
    }
    return result_;
  }

  const AcpMpcResult& result() const noexcept { return result_; }

 private:
  std::size_t index(int p, int s) const noexcept {
    return static_cast<std::size_t>(p) * static_cast<std::size_t>(config_.segments()) +
           static_cast<std::size_t>(s);
  }
  Vec2& pos(int p, int tau) noexcept {
    return positions_[static_cast<std::size_t>(p) * static_cast<std::size_t>(config_.horizon + 1) +
                      static_cast<std::size_t>(tau)];
  }

  // Hard constraints at step tau over the tracks selected in solve().
  bool clear_of_everything(const Vec2& q, int tau, const Forecast& forecast, const double* radii,
                           const StaticObstacles& obstacles) const noexcept {
    const double rr = config_.robot_radius_m;
    const double r = radii[tau - 1];
    for (int u = 0; u < num_usable_; ++u) {
      const int j = usable_[static_cast<std::size_t>(u)];
      const double need = rr + forecast.radius(j) + r;  // may be +inf: never satisfied
      if (!((q - forecast.at(j, tau)).norm() >= need)) return false;
    }
    for (const DiscObstacle& d : obstacles.discs)
      if ((q - d.center).norm() < rr + d.radius_m) return false;
    for (const SegmentObstacle& s : obstacles.segments)
      if (distance_to_segment(q, s.a, s.b) < rr) return false;
    return true;
  }

  AcpMpcConfig config_;
  Unicycle model_;
  std::vector<int> controls_;  // num_paths x segments, index into v_values x omega_values
  std::vector<Vec2> positions_;
  std::vector<double> costs_;
  std::vector<char> feasible_;
  std::vector<int> usable_;  // forecast indices of the constrained tracks (finite, in capacity)
  int num_usable_ = 0;
  AcpMpcResult result_;
};

/// Options of the evaluation adapter.
struct AcpMpcPlannerConfig {
  AcpMpcConfig mpc;
  AcpAciConfig aci;
  int history_length = 8;  ///< constant-velocity window, steps
  int max_tracks = 64;
  void validate() const {
    mpc.validate();
    aci.validate();
    coconav::detail::require(history_length >= 1, "AcpMpcPlannerConfig::history_length",
                             "must be at least 1");
    coconav::detail::require(max_tracks >= 1, "AcpMpcPlannerConfig::max_tracks",
                             "must be at least 1");
  }
};

/// ACP-MPC behind the evaluation interface: TrackHistory -> ForecastArchive (kMax, lagged
/// scores) -> per-horizon AcpHorizonAci -> ConstantVelocityPredictor -> AcpMpc.
/// reset() takes the horizon, dt, robot radius and robot limits from the EpisodeContext.
class AcpMpcPlanner final : public Planner {
 public:
  explicit AcpMpcPlanner(const AcpMpcPlannerConfig& config = AcpMpcPlannerConfig{})
      : config_((config.validate(), config)),
        tracks_(TrackHistoryConfig{config_.history_length, config_.max_tracks}),
        archive_(archive_config(config_.mpc.horizon, config_.max_tracks)),
        mpc_(config_.mpc) {
    build_aci(config_.mpc.horizon, config_.mpc.dt_s);
  }

  std::string name() const override { return "acp-mpc"; }

  void reset(const EpisodeContext& context) override {
    AcpMpcConfig c = config_.mpc;
    c.horizon = context.horizon;
    c.dt_s = context.dt_s;
    c.robot_radius_m = context.robot_radius_m;
    c.robot.v_min_mps = context.limits.v_min_mps;
    c.robot.v_max_mps = context.limits.v_max_mps;
    c.robot.omega_max_radps = context.limits.omega_max_radps;
    c.robot.a_max_mps2 = context.limits.a_max_mps2;
    c.robot.alpha_max_radps2 = context.limits.alpha_max_radps2;
    if (c.horizon % c.hold_steps != 0) c.hold_steps = 1;  // keep the lattice well defined
    mpc_ = AcpMpc(c);
    archive_ = ForecastArchive(archive_config(c.horizon, config_.max_tracks));
    tracks_.reset();
    forecast_ = Forecast(c.horizon, config_.max_tracks);
    predictor_ =
        ConstantVelocityPredictor(ConstantVelocityConfig{config_.history_length, c.horizon});
    build_aci(c.horizon, c.dt_s);
  }

  PlanningOutput plan(const PlanningInput& input) override {
    PlanningOutput out;
    static const std::vector<PedestrianObservation> kNone;
    static const StaticObstacles kNoObstacles;
    const std::vector<PedestrianObservation>& peds =
        input.pedestrians != nullptr ? *input.pedestrians : kNone;
    const int h = mpc_.config().horizon;
    const Vec2 robot(input.robot.x, input.robot.y);
    const TrackUpdateStatus st = tracks_.update(input.step, peds);
    const ArchiveReport& report = archive_.evaluate(input.step, tracks_, robot);
    out.calibration.score.assign(static_cast<std::size_t>(h),
                                 std::numeric_limits<double>::quiet_NaN());
    out.calibration.issued_q_raw = out.calibration.score;
    for (int tau = 1; tau <= h; ++tau) {
      const HorizonScore& hs = report.per_tau[static_cast<std::size_t>(tau - 1)];
      if (!hs.available) continue;
      aci_[static_cast<std::size_t>(tau - 1)].update(hs.score, hs.issued_q_raw);
      out.calibration.score[static_cast<std::size_t>(tau - 1)] = hs.score;
      out.calibration.issued_q_raw[static_cast<std::size_t>(tau - 1)] = hs.issued_q_raw;
    }
    for (int tau = 1; tau <= h; ++tau)
      radii_[static_cast<std::size_t>(tau - 1)] = aci_[static_cast<std::size_t>(tau - 1)].radius();
    forecast_.clear();
    const bool predicted = predictor_(tracks_, forecast_);
    archive_.issue(input.step, forecast_, radii_.data(), robot);
    const double x0[Unicycle::kStateSize] = {input.robot.x, input.robot.y, input.robot.theta,
                                             input.robot.v, input.robot.omega};
    const AcpMpcResult& r =
        mpc_.solve(x0, input.goal, forecast_, radii_.data(),
                   input.obstacles != nullptr ? *input.obstacles : kNoObstacles);
    out.v_cmd = r.v_cmd;
    out.omega_cmd = r.omega_cmd;
    out.mode = r.feasible ? PlanMode::kNominal : PlanMode::kBraking;
    out.no_certified_action = !r.feasible;
    out.perception_exception = report.perception_exception() || !predicted || st.time_rejected ||
                               st.rejected_non_finite > 0;
    out.q_eff = radii_;
    out.calibration.q_eff = radii_;
    if (r.feasible) {
      out.planned_path.reserve(static_cast<std::size_t>(h) + 1);
      for (int tau = 0; tau <= h; ++tau) out.planned_path.push_back(mpc_.position(r.path, tau));
    }
    return out;
  }

  const AcpMpc& mpc() const noexcept { return mpc_; }
  const AcpHorizonAci& aci(int tau) const noexcept {
    return aci_[static_cast<std::size_t>(tau - 1)];
  }

 private:
  static ArchiveConfig archive_config(int horizon, int max_tracks) {
    ArchiveConfig a;
    a.horizon = horizon;
    a.max_tracks = max_tracks;
    a.score = JointScore::kMax;
    return a;
  }
  void build_aci(int horizon, double dt_s) {
    aci_.clear();
    aci_.reserve(static_cast<std::size_t>(horizon));
    for (int tau = 1; tau <= horizon; ++tau) {
      aci_.emplace_back(config_.aci,
                        config_.aci.max_pedestrian_speed_mps * static_cast<double>(tau) * dt_s);
    }
    radii_.assign(static_cast<std::size_t>(horizon), 0.0);
  }

  AcpMpcPlannerConfig config_;
  TrackHistory tracks_;
  ForecastArchive archive_;
  AcpMpc mpc_;
  Forecast forecast_{12, 64};
  ConstantVelocityPredictor predictor_;
  std::vector<AcpHorizonAci> aci_;
  std::vector<double> radii_;
};

}  // namespace coconav::eval
