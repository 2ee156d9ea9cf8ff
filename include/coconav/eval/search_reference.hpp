// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// `SearchReferencePlanner` ("search-oracle", "search-oracle-h12", "search-cv", "search-cvp",
/// "search-sf", "search-hm"): an exhaustive search over three-segment command sequences against
/// the simulator's true pedestrian futures or a predictor's forecasts.
/// A feasibility reference, not a method: it reads PlanningInput::future (the oracle), has no
/// calibration, no certificate and no ledger, and costs about 5 ms per cycle. It answers "can
/// this robot get through this crowd at all?", so that a failure of the composition can be put
/// on the scene, the forecasts or the planner (docs/results.md, "Can the corridor be crossed").
///
/// Each cycle it rolls out every sequence of three held commands (v, omega) from a grid (by
/// default v in {0, 0.5, 1} m/s x omega in {-1, -0.5, 0, 0.5, 1} rad/s, 15^3 = 3375 sequences)
/// over `horizon_steps` steps of dt, through an acceleration-limited unicycle with the
/// simulator's limits (explicit Euler in the heading; the simulator's Unicycle turns at mid-step),
/// and measures the smallest surface clearance to every pedestrian (radius sum subtracted) and to
/// every static obstacle. Pedestrian positions are the oracle's for tau = 1..H and are extrapolated
/// at the velocity of the last two oracle steps beyond H (or, with SearchForecast::kTrueVelocity,
/// the oracle's first step extrapolated at constant velocity over the whole horizon: a
/// constant-velocity predictor that knows each walker's true current velocity). With the tracked
/// kinds the positions are a library predictor's forecast from the observed tracks (the history the
/// composition's predictor sees), extrapolated the same way beyond H: the constant-velocity
/// predictor of `coconav`, the social-force predictor of `coconav-sf` (robot state included) or the
/// model-matched Helbing-Molnar predictor of `coconav-hm`. A sequence is feasible when its
/// pedestrian clearance stays >= `margin_m` + `margin_rate_mps` t and its obstacle clearance >=
/// `obstacle_margin_m` at every step. The first command of the feasible sequence that comes closest
/// to the goal (distance + `time_weight_mps` x t, minimised over the roll-out) is executed; when
/// none is feasible, the one with the largest pedestrian clearance, and the step is reported as N_k
/// = 1 (mode kContingency).

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/eval/planner_interface.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/predict/helbing_molnar.hpp"
#include "coconav/predict/social_force.hpp"

namespace coconav::eval {

/// Where SearchReferencePlanner takes the pedestrians' future positions from.
enum class SearchForecast {
  kOracle,                  ///< PlanningInput::future (the simulator stepped ahead)
  kTrueVelocity,            ///< constant velocity from the oracle's first step
  kConstantVelocityTracks,  ///< ConstantVelocityPredictor on the observed tracks (`coconav`)
  kSocialForceTracks,       ///< SocialForcePredictor on the observed tracks (`coconav-sf`)
  kHelbingMolnarTracks,     ///< HelbingMolnarPredictor on the observed tracks (`coconav-hm`)
};

struct SearchReferenceConfig {
  int horizon_steps = 20;           ///< search horizon, steps of dt (4 s at 0.2 s)
  double margin_m = 0.2;            ///< required surface clearance to pedestrians, metres
  double margin_rate_mps = 0.0;     ///< margin growth with look-ahead time, m/s
  double obstacle_margin_m = 0.05;  ///< required surface clearance to static obstacles, metres
  double time_weight_mps = 0.05;    ///< m/s: cost = min_t (||p_t - goal|| + time_weight t)
  SearchForecast forecast = SearchForecast::kOracle;  ///< source of the future positions
  int forecast_horizon = 12;                          ///< H of the tracked predictors, steps
  int history_length = 8;  ///< predictor history of the tracked kinds, steps
  double dt_s = 0.2;       ///< planning step the tracked predictors assume, s
  std::vector<double> speeds_mps{0.0, 0.5, 1.0};
  std::vector<double> yaw_rates_radps{-1.0, -0.5, 0.0, 0.5, 1.0};

  /// @throws ConfigError naming the first invalid field.
  void validate() const {
    using coconav::detail::require;
    require(horizon_steps >= 3 && horizon_steps <= 200, "SearchReferenceConfig::horizon_steps",
            "must be in [3, 200]");
    require(std::isfinite(margin_m), "SearchReferenceConfig::margin_m", "must be finite");
    require(std::isfinite(margin_rate_mps) && margin_rate_mps >= 0.0,
            "SearchReferenceConfig::margin_rate_mps", "must be finite and >= 0");
    require(std::isfinite(obstacle_margin_m), "SearchReferenceConfig::obstacle_margin_m",
            "must be finite");
    require(forecast_horizon >= 2 && forecast_horizon <= 64,
            "SearchReferenceConfig::forecast_horizon", "must be in [2, 64]");
    require(history_length >= 2 && history_length <= 64, "SearchReferenceConfig::history_length",
            "must be in [2, 64]");
    require(std::isfinite(dt_s) && dt_s > 0.0, "SearchReferenceConfig::dt_s",
            "must be finite and > 0");
    require(std::isfinite(time_weight_mps) && time_weight_mps >= 0.0,
            "SearchReferenceConfig::time_weight_mps", "must be finite and >= 0");
    require(!speeds_mps.empty() && speeds_mps.size() <= 16, "SearchReferenceConfig::speeds_mps",
            "must hold 1 to 16 values");
    require(!yaw_rates_radps.empty() && yaw_rates_radps.size() <= 16,
            "SearchReferenceConfig::yaw_rates_radps", "must hold 1 to 16 values");
    for (double v : speeds_mps)
      require(std::isfinite(v), "SearchReferenceConfig::speeds_mps", "must be finite");
    for (double w : yaw_rates_radps)
      require(std::isfinite(w), "SearchReferenceConfig::yaw_rates_radps", "must be finite");
  }
};

class SearchReferencePlanner final : public Planner {
 public:
  explicit SearchReferencePlanner(const SearchReferenceConfig& config = SearchReferenceConfig{},
                                  std::string name = "search-oracle")
      : config_(validated(config)),
        name_(std::move(name)),
        history_(TrackHistoryConfig{config.history_length, kMaxTracks}),
        forecast_(config.forecast_horizon, kMaxTracks),
        cv_(ConstantVelocityConfig{config.history_length, config.forecast_horizon}) {
    if (config_.forecast == SearchForecast::kSocialForceTracks) {
      coconav::SocialForceConfig c;
      c.history_length = config_.history_length;
      c.horizon = config_.forecast_horizon;
      c.dt_s = config_.dt_s;
      c.max_pedestrians = kMaxTracks;
      sf_ = std::make_unique<coconav::SocialForcePredictor>(c);
    }
  }

  std::string name() const override { return name_; }
  bool wants_future() const override {
    return config_.forecast == SearchForecast::kOracle ||
           config_.forecast == SearchForecast::kTrueVelocity;
  }
  void reset(const EpisodeContext& context) override {
    context_ = context;
    history_ = TrackHistory(TrackHistoryConfig{config_.history_length, kMaxTracks});
    // The Helbing-Molnar predictor depends on the episode (robot-aware crowd, its obstacles).
    if (config_.forecast == SearchForecast::kHelbingMolnarTracks) {
      coconav::HelbingMolnarConfig c;  // the crowd model's parameters, as coconav-hm
      c.horizon = config_.forecast_horizon;
      c.dt_s = config_.dt_s;
      c.max_pedestrians = kMaxTracks;
      c.robot_v0_m2ps2 = context.crowd_reacts_to_robot ? c.ped_v0_m2ps2 : 0.0;
      hm_ = std::make_unique<coconav::HelbingMolnarPredictor>(c);
      hm_->set_obstacles(context.crowd_obstacles);
    }
  }

  PlanningOutput plan(const PlanningInput& in) override {
    PlanningOutput out;
    out.mode = PlanMode::kNominal;
    const int h = config_.horizon_steps;
    const double dt = in.dt_s;
    load_pedestrians(in, h);

    const int nv = static_cast<int>(config_.speeds_mps.size());
    const int nw = static_cast<int>(config_.yaw_rates_radps.size());
    const int options = nv * nw;
    // Three segments: steps [0, h/4], (h/4, h/2 + 1], (h/2 + 1, h - 1].
    const int seg_end[3] = {h / 4, h / 2 + 1, h - 1};
    const double rsum = context_.robot_radius_m + context_.pedestrian_radius_m;
    const RobotLimits& lim = context_.limits;

    bool any_feasible = false;
    double best_cost = std::numeric_limits<double>::infinity();
    double best_clear = -std::numeric_limits<double>::infinity();
    int best_feasible = 0, best_fallback = 0;
    for (int a = 0; a < options; ++a) {
      for (int b = 0; b < options; ++b) {
        for (int c = 0; c < options; ++c) {
          const int ids[3] = {a, b, c};
          double x = in.robot.x, y = in.robot.y, th = in.robot.theta, v = in.robot.v,
                 w = in.robot.omega;
          double slack = std::numeric_limits<double>::infinity();  // clearance - margin
          double cost = std::numeric_limits<double>::infinity();
          bool obstacle_ok = true;
          int seg = 0;
          for (int t = 0; t < h; ++t) {
            while (t > seg_end[seg]) ++seg;
            const double vc = config_.speeds_mps[static_cast<std::size_t>(ids[seg] / nw)];
            const double wc = config_.yaw_rates_radps[static_cast<std::size_t>(ids[seg] % nw)];
            v += std::clamp(vc - v, -lim.a_max_mps2 * dt, lim.a_max_mps2 * dt);
            w += std::clamp(wc - w, -lim.alpha_max_radps2 * dt, lim.alpha_max_radps2 * dt);
            v = std::clamp(v, lim.v_min_mps, lim.v_max_mps);
            w = std::clamp(w, -lim.omega_max_radps, lim.omega_max_radps);
            th += w * dt;
            x += v * std::cos(th) * dt;
            y += v * std::sin(th) * dt;
            const Vec2 p(x, y);
            const double look = (t + 1) * dt;
            cost = std::min(cost, (p - in.goal).norm() + config_.time_weight_mps * look);
            const double need = config_.margin_m + config_.margin_rate_mps * look;
            for (int j = 0; j < num_peds_; ++j)
              slack = std::min(slack, (p - ped(j, t + 1)).norm() - rsum - need);
            if (obstacle_ok && in.obstacles != nullptr)
              obstacle_ok = obstacle_clearance(p, *in.obstacles) >= config_.obstacle_margin_m;
          }
          if (!obstacle_ok) slack = std::min(slack, -1e3);
          if (slack >= 0.0 && cost < best_cost) {
            any_feasible = true;
            best_cost = cost;
            best_feasible = a;
          }
          // Fallback ranking: clearance first, progress as a tie-break.
          const double rank = slack - 0.01 * cost;
          if (rank > best_clear) {
            best_clear = rank;
            best_fallback = a;
          }
        }
      }
    }
    const int chosen = any_feasible ? best_feasible : best_fallback;
    out.v_cmd = config_.speeds_mps[static_cast<std::size_t>(chosen / nw)];
    out.omega_cmd = config_.yaw_rates_radps[static_cast<std::size_t>(chosen % nw)];
    out.no_certified_action = !any_feasible;
    if (!any_feasible) out.mode = PlanMode::kContingency;
    return out;
  }

 private:
  /// Pedestrian positions at steps 1..h (index t) from a predictor on the observed tracks;
  /// the current positions, standing, when the predictor refuses.
  void load_tracked(const PlanningInput& in, int h) {
    num_peds_ = 0;
    peds_.clear();
    if (in.pedestrians == nullptr) return;
    history_.update(in.step, *in.pedestrians);
    forecast_.clear();
    const Vec2 robot(in.robot.x, in.robot.y);
    const Vec2 robot_velocity(in.robot.v * std::cos(in.robot.theta),
                              in.robot.v * std::sin(in.robot.theta));
    bool ok = false;
    switch (config_.forecast) {
      case SearchForecast::kSocialForceTracks:
        sf_->set_robot_state(robot, robot_velocity);
        sf_->set_obstacles(in.obstacles);
        ok = (*sf_)(history_, forecast_);
        break;
      case SearchForecast::kHelbingMolnarTracks:
        hm_->set_robot_state(robot, robot_velocity);
        ok = (*hm_)(history_, forecast_);
        break;
      default:
        ok = cv_(history_, forecast_);
        break;
    }
    const int n = ok ? forecast_.size() : static_cast<int>(in.pedestrians->size());
    num_peds_ = n;
    peds_.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(h + 1), Vec2::Zero());
    const int fh = forecast_.horizon();
    for (int j = 0; j < n; ++j) {
      if (!ok) {
        for (int t = 0; t <= h; ++t)
          ped(j, t) = (*in.pedestrians)[static_cast<std::size_t>(j)].position;
        continue;
      }
      const Vec2 last = forecast_.at(j, fh);
      const Vec2 step = fh >= 2 ? Vec2(last - forecast_.at(j, fh - 1)) : Vec2(Vec2::Zero());
      for (int t = 1; t <= h; ++t)
        ped(j, t) = t <= fh ? forecast_.at(j, t) : Vec2(last + static_cast<double>(t - fh) * step);
    }
  }

  /// Pedestrian positions at steps 1..h (index t), from PlanningInput::future.
  void load_pedestrians(const PlanningInput& in, int h) {
    num_peds_ = 0;
    peds_.clear();
    if (!wants_future()) {
      load_tracked(in, h);
      return;
    }
    if (in.future == nullptr || in.pedestrians == nullptr) return;
    const std::vector<PredictedTrack>& fut = *in.future;
    num_peds_ = static_cast<int>(fut.size());
    peds_.assign(static_cast<std::size_t>(num_peds_) * static_cast<std::size_t>(h + 1),
                 Vec2::Zero());
    for (int j = 0; j < num_peds_; ++j) {
      const std::vector<Vec2>& f = fut[static_cast<std::size_t>(j)].positions;
      const int n = static_cast<int>(f.size());
      Vec2 now = j < static_cast<int>(in.pedestrians->size())
                     ? (*in.pedestrians)[static_cast<std::size_t>(j)].position
                     : (n > 0 ? f[0] : Vec2::Zero());
      if (n == 0) {
        for (int t = 0; t <= h; ++t) ped(j, t) = now;
        continue;
      }
      const Vec2 step_last =
          n >= 2 ? Vec2(f[static_cast<std::size_t>(n - 1)] - f[static_cast<std::size_t>(n - 2)])
                 : Vec2(f[0] - now);
      ped(j, 0) = now;
      for (int t = 1; t <= h; ++t) {
        if (config_.forecast == SearchForecast::kTrueVelocity) {
          ped(j, t) = now + static_cast<double>(t) * (f[0] - now);
        } else if (t <= n) {
          ped(j, t) = f[static_cast<std::size_t>(t - 1)];
        } else {
          ped(j, t) = f[static_cast<std::size_t>(n - 1)] + static_cast<double>(t - n) * step_last;
        }
      }
    }
  }

  double obstacle_clearance(const Vec2& p, const StaticObstacles& obs) const {
    double d = std::numeric_limits<double>::infinity();
    for (const DiscObstacle& o : obs.discs)
      d = std::min(d, (p - o.center).norm() - context_.robot_radius_m - o.radius_m);
    for (const SegmentObstacle& s : obs.segments)
      d = std::min(d, distance_to_segment(p, s.a, s.b) - context_.robot_radius_m);
    return d;
  }

  Vec2& ped(int j, int t) {
    return peds_[static_cast<std::size_t>(j) * static_cast<std::size_t>(config_.horizon_steps + 1) +
                 static_cast<std::size_t>(t)];
  }

  static constexpr int kMaxTracks = 64;

  static const SearchReferenceConfig& validated(const SearchReferenceConfig& c) {
    c.validate();
    return c;
  }

  SearchReferenceConfig config_;
  std::string name_;
  EpisodeContext context_;
  TrackHistory history_;
  Forecast forecast_;
  ConstantVelocityPredictor cv_;
  std::unique_ptr<coconav::SocialForcePredictor> sf_;
  std::unique_ptr<coconav::HelbingMolnarPredictor> hm_;
  std::vector<Vec2> peds_;
  int num_peds_ = 0;
};

}  // namespace coconav::eval
