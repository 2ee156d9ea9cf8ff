// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// MPPI baseline (Williams et al. 2016, "Aggressive driving with model predictive path integral
/// control"), configured the way Nav2's MPPI controller runs it: one iteration per cycle over a
/// batch of noisy control sequences, a warm start from the shifted previous optimum, and a
/// weighted average of the sampled (feasible) controls with softmax weights
/// w_i = exp(-(S_i - min S) / lambda) / sum. The cost S_i of sample i is the sum of small cost
/// terms (goal, reference path, pedestrian clearance on point forecasts, static obstacles, control
/// smoothness) plus the information-theoretic control term gamma / sigma^2 * sum_t u_t . eps_t.
///
/// `MppiController` is usable on its own (compute(state, goal, forecast, obstacles)); `MppiPlanner`
/// wraps it behind the closed-loop evaluation interface with the shared constant-velocity
/// predictor. All storage is allocated in the constructor; `compute()` never allocates.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/eval/planner_interface.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/predict/constant_velocity.hpp"

namespace coconav::eval {
namespace detail {

/// xoshiro256+ pseudo-random generator (Blackman and Vigna), seeded through splitmix64.
/// Chosen over std::mt19937 because one MPPI cycle draws 2 x 2000 x 56 normals; the sequence is
/// fully determined by the seed on every platform.
class Xoshiro256Plus {
 public:
  explicit Xoshiro256Plus(std::uint64_t seed = 0) noexcept { seed_with(seed); }

  void seed_with(std::uint64_t seed) noexcept {
    std::uint64_t z = seed;
    for (std::uint64_t& word : s_) {
      z += 0x9E3779B97F4A7C15ULL;
      std::uint64_t m = z;
      m = (m ^ (m >> 30)) * 0xBF58476D1CE4E5B9ULL;
      m = (m ^ (m >> 27)) * 0x94D049BB133111EBULL;
      word = m ^ (m >> 31);
    }
  }

  std::uint64_t next() noexcept {
    const std::uint64_t result = s_[0] + s_[3];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = (s_[3] << 45) | (s_[3] >> 19);
    return result;
  }

 private:
  std::uint64_t s_[4] = {0, 0, 0, 0};
};

/// Fills `out` (even size) with standard normal samples by the Box-Muller transform, vectorized
/// in single precision (Eigen vectorizes float log/sin/cos). `u1`, `u2` are scratch of size
/// out.size() / 2. Each 64-bit draw yields the two 24-bit uniforms of one pair.
inline void fill_standard_normal(Eigen::Ref<Eigen::ArrayXf> out, Eigen::ArrayXf& u1,
                                 Eigen::ArrayXf& u2, Xoshiro256Plus& rng) noexcept {
  const Eigen::Index m = out.size() / 2;
  constexpr float kScale = 1.0f / 16777216.0f;  // 2^-24
  for (Eigen::Index i = 0; i < m; ++i) {
    const std::uint64_t bits = rng.next();
    u1[i] = static_cast<float>((bits >> 40) + 1) * kScale;          // (0, 1]: log is finite
    u2[i] = static_cast<float>((bits >> 16) & 0xFFFFFFu) * kScale;  // [0, 1)
  }
  constexpr float kTwoPi = 6.283185307179586f;
  u1.head(m) = (-2.0f * u1.head(m).log()).sqrt();
  u2.head(m) *= kTwoPi;
  out.head(m) = u1.head(m) * u2.head(m).cos();
  out.segment(m, m) = u1.head(m) * u2.head(m).sin();
}

inline double clamp(double v, double lo, double hi) noexcept {
  return v < lo ? lo : (v > hi ? hi : v);
}

}  // namespace detail

/// Goal term: weight * mean_{t=1..T} ||p_t - goal|| (metres). Rewards getting closer early, as
/// Nav2's goal and path-follow critics do together.
struct MppiGoalCost {
  double weight = 20.0;  ///< per metre of mean distance
  void validate() const {
    coconav::detail::require(std::isfinite(weight) && weight >= 0.0, "MppiGoalCost::weight",
                             "must be finite and >= 0");
  }
};

/// Reference-path term: weight * mean_t dist(p_t, segment [path_start, goal]) (metres). Active only
/// after `MppiController::set_reference_path()`; the evaluation sets the straight start-to-goal
/// line, the stand-in for a global plan.
struct MppiPathCost {
  double weight = 2.0;  ///< per metre of mean lateral deviation
  void validate() const {
    coconav::detail::require(std::isfinite(weight) && weight >= 0.0, "MppiPathCost::weight",
                             "must be finite and >= 0");
  }
};

/// Pedestrian clearance on the point forecasts (interpolated to the MPPI step): with
/// c = ||p_t - y_j(t)|| - (R_r + R_j), cost weight * mean_t sum_j max(0, influence - c)^2, plus
/// `collision_cost` once for a sample with c < 0 at any step (Nav2's obstacle critic shape).
struct MppiPedestrianCost {
  double weight = 50.0;           ///< per m^2 of mean squared intrusion
  double influence_m = 0.6;       ///< clearance below which the repulsion acts, metres
  double collision_cost = 1.0e3;  ///< added once per colliding sample
  void validate() const {
    coconav::detail::require(std::isfinite(weight) && weight >= 0.0, "MppiPedestrianCost::weight",
                             "must be finite and >= 0");
    coconav::detail::require(std::isfinite(influence_m) && influence_m >= 0.0,
                             "MppiPedestrianCost::influence_m", "must be finite and >= 0");
    coconav::detail::require(std::isfinite(collision_cost) && collision_cost >= 0.0,
                             "MppiPedestrianCost::collision_cost", "must be finite and >= 0");
  }
};

/// Static obstacles (discs and segments), same shape as the pedestrian term with c the clearance
/// of the robot disc to the obstacle.
struct MppiObstacleCost {
  double weight = 50.0;           ///< per m^2 of mean squared intrusion
  double influence_m = 0.3;       ///< metres
  double collision_cost = 1.0e3;  ///< added once per colliding sample
  void validate() const {
    coconav::detail::require(std::isfinite(weight) && weight >= 0.0, "MppiObstacleCost::weight",
                             "must be finite and >= 0");
    coconav::detail::require(std::isfinite(influence_m) && influence_m >= 0.0,
                             "MppiObstacleCost::influence_m", "must be finite and >= 0");
    coconav::detail::require(std::isfinite(collision_cost) && collision_cost >= 0.0,
                             "MppiObstacleCost::collision_cost", "must be finite and >= 0");
  }
};

/// Control smoothness: weight * mean_t ((v_t - v_{t-1})^2 + (omega_t - omega_{t-1})^2) over the
/// executed (limit-clamped) sampled velocities, with v_{-1}, omega_{-1} the current state.
struct MppiSmoothnessCost {
  double weight = 1.0;  ///< per (m/s)^2 (and (rad/s)^2) of mean squared change per step
  void validate() const {
    coconav::detail::require(std::isfinite(weight) && weight >= 0.0, "MppiSmoothnessCost::weight",
                             "must be finite and >= 0");
  }
};

/// MPPI parameters. Defaults follow Nav2's MPPI controller (batch 2000, 56 steps of 0.05 s,
/// temperature 0.3, gamma 0.015, noise std 0.2 m/s and 0.4 rad/s).
struct MppiConfig {
  int batch_size = 2000;          ///< K, sampled control sequences per cycle
  int time_steps = 56;            ///< T, MPPI steps per sequence
  double model_dt_s = 0.05;       ///< MPPI step, seconds (T * model_dt_s = 2.8 s)
  double temperature = 0.3;       ///< lambda of the softmax weights
  double gamma = 0.015;           ///< weight of the control term gamma/sigma^2 sum u.eps
  double v_std_mps = 0.2;         ///< sampling std of the linear-velocity command
  double omega_std_radps = 0.4;   ///< sampling std of the yaw-rate command
  double control_period_s = 0.2;  ///< time a command is held; the warm start shifts by this much
  double forecast_dt_s = 0.2;     ///< step of the forecasts handed to compute(), seconds
  double robot_radius_m = 0.35;   ///< R_r, metres
  int max_pedestrians = 64;       ///< forecast tracks used per cycle; extra tracks are counted
  std::uint64_t seed = 0x4D505049ULL;  ///< noise seed ("MPPI"); reset(seed) overrides it
  /// Velocity and acceleration limits of the rolled-out Unicycle; its dt_s is ignored (the
  /// internal model runs at model_dt_s).
  UnicycleConfig robot;
  MppiGoalCost goal;
  MppiPathCost path;
  MppiPedestrianCost pedestrians;
  MppiObstacleCost obstacles;
  MppiSmoothnessCost smoothness;

  /// Steps the warm start is shifted by: round(control_period_s / model_dt_s), at most T.
  int shift_steps() const noexcept {
    const double r = std::round(control_period_s / model_dt_s);
    return static_cast<int>(std::min(static_cast<double>(time_steps), std::max(0.0, r)));
  }

  /// The internal model configuration: `robot` with dt_s = model_dt_s.
  UnicycleConfig model_config() const {
    UnicycleConfig c = robot;
    c.dt_s = model_dt_s;
    return c;
  }

  void validate() const {
    using coconav::detail::require;
    require(batch_size >= 1, "MppiConfig::batch_size", "must be at least 1");
    require(time_steps >= 1, "MppiConfig::time_steps", "must be at least 1");
    require(std::isfinite(model_dt_s) && model_dt_s > 0.0, "MppiConfig::model_dt_s",
            "must be finite and > 0");
    require(std::isfinite(temperature) && temperature > 0.0, "MppiConfig::temperature",
            "must be finite and > 0");
    require(std::isfinite(gamma) && gamma >= 0.0, "MppiConfig::gamma", "must be finite and >= 0");
    require(std::isfinite(v_std_mps) && v_std_mps > 0.0, "MppiConfig::v_std_mps",
            "must be finite and > 0");
    require(std::isfinite(omega_std_radps) && omega_std_radps > 0.0, "MppiConfig::omega_std_radps",
            "must be finite and > 0");
    require(std::isfinite(control_period_s) && control_period_s >= 0.0,
            "MppiConfig::control_period_s", "must be finite and >= 0");
    require(std::isfinite(forecast_dt_s) && forecast_dt_s > 0.0, "MppiConfig::forecast_dt_s",
            "must be finite and > 0");
    require(std::isfinite(robot_radius_m) && robot_radius_m >= 0.0, "MppiConfig::robot_radius_m",
            "must be finite and >= 0");
    require(max_pedestrians >= 0, "MppiConfig::max_pedestrians", "must be >= 0");
    model_config().validate();
    goal.validate();
    path.validate();
    pedestrians.validate();
    obstacles.validate();
    smoothness.validate();
  }
};

/// Outcome of one MPPI cycle.
enum class MppiStatus {
  kOk,              ///< command computed
  kNonFiniteInput,  ///< state or goal not finite: stop command, warm start kept
};

/// Result of `MppiController::compute()`.
struct MppiResult {
  MppiStatus status = MppiStatus::kOk;
  double v_cmd = 0.0;              ///< m/s, first control of the updated sequence
  double omega_cmd = 0.0;          ///< rad/s
  double min_cost = 0.0;           ///< lowest sample cost this cycle
  double effective_samples = 0;    ///< 1 / sum w_i^2, in [1, batch_size]
  int collision_free_samples = 0;  ///< samples with no pedestrian or obstacle contact
  int pedestrians_used = 0;        ///< forecast tracks entering the cost
  int pedestrians_rejected = 0;    ///< tracks skipped: non-finite points or over capacity
};

/// One-iteration-per-cycle MPPI on the Unicycle model (rolled out at model_dt_s).
class MppiController {
 public:
  using ControlSequence = Eigen::Matrix<double, Eigen::Dynamic, 2>;

  /// @throws ConfigError from `config.validate()`.
  explicit MppiController(const MppiConfig& config = MppiConfig{})
      : config_(validated(config)),
        model_(config_.model_config()),
        rng_(config_.seed),
        shift_(config_.shift_steps()) {
    const Eigen::Index k = config_.batch_size;
    const Eigen::Index t = config_.time_steps;
    noise_.setZero(2 * k * t);
    u1_.setZero(k * t);
    u2_.setZero(k * t);
    cv_.setZero(k, t);
    cw_.setZero(k, t);
    state_.setZero(Unicycle::kStateSize, k);
    px_.setZero(k);
    py_.setZero(k);
    scratch_.setZero(k);
    scratch2_.setZero(k);
    costs_.setZero(k);
    goal_acc_.setZero(k);
    path_acc_.setZero(k);
    ped_acc_.setZero(k);
    obs_acc_.setZero(k);
    smooth_acc_.setZero(k);
    min_ped_clear_.setZero(k);
    min_obs_clear_.setZero(k);
    weights_.setZero(k);
    u_.setZero(t, 2);
    const int p = config_.max_pedestrians;
    ped_x_.setZero(t, std::max(p, 1));
    ped_y_.setZero(t, std::max(p, 1));
    ped_r_.setZero(std::max(p, 1));
    optimal_.assign(static_cast<std::size_t>(t) + 1, Vec2::Zero());
  }

  const MppiConfig& config() const noexcept { return config_; }

  /// Enables the reference-path term with the segment [start, goal of each compute() call].
  void set_reference_path(const Vec2& start) noexcept {
    path_start_ = start;
    has_path_ = start.allFinite();
  }
  void clear_reference_path() noexcept { has_path_ = false; }

  /// Forgets the warm start and restarts the noise stream from `seed`.
  void reset(std::uint64_t seed) noexcept {
    rng_.seed_with(seed);
    u_.setZero();
    for (Vec2& p : optimal_) p.setZero();
  }
  void reset() noexcept { reset(config_.seed); }

  /// One MPPI iteration from state `x0` (Unicycle state x, y, theta, v, omega).
  ///
  /// `forecast` holds point forecasts at tau * forecast_dt_s (tau = 1..H); they are linearly
  /// interpolated to the MPPI steps, anchored at tau = 0 on the matching entry of `current` (by
  /// id) or, without one, on the back-extrapolation 2 y_1 - y_2 (exact for constant velocity),
  /// and extrapolated beyond tau = H along the last forecast segment.
  /// Never throws, never allocates.
  const MppiResult& compute(const double* x0, const Vec2& goal, const Forecast& forecast,
                            const StaticObstacles& obstacles,
                            const std::vector<PedestrianObservation>* current = nullptr) noexcept {
    result_ = MppiResult{};
    bool finite = goal.allFinite();
    for (int i = 0; i < Unicycle::kStateSize; ++i) finite = finite && std::isfinite(x0[i]);
    if (!finite) {
      result_.status = MppiStatus::kNonFiniteInput;
      return result_;
    }
    prepare_pedestrians(forecast, current);
    sample_noise();
    rollout_and_score(x0, goal, obstacles);
    update_controls();
    rollout_optimal(x0);
    // The command is held for one control period; the Unicycle that executes it applies the same
    // acceleration limits, so the velocity the sequence reaches at the end of the period is the
    // command that reproduces its first shift_steps() steps (Nav2 runs at the model rate and
    // sends u_0, which here would throttle the acceleration by a factor shift_steps()).
    const int c = std::max(0, std::min(shift_, config_.time_steps) - 1);
    result_.v_cmd = u_(c, 0);
    result_.omega_cmd = u_(c, 1);
    shift_controls();
    return result_;
  }

  const MppiResult& result() const noexcept { return result_; }

  /// Positions p_0..p_T of the updated control sequence rolled out from the last x0 (metres).
  const std::vector<Vec2>& optimal_positions() const noexcept { return optimal_; }

  /// The warm start for the next cycle (T x 2: v, omega), already shifted.
  const ControlSequence& control_sequence() const noexcept { return u_; }

 private:
  static const MppiConfig& validated(const MppiConfig& c) {
    c.validate();
    return c;
  }

  // Pedestrian j's forecast at tau in [0, H], with tau = 0 the anchor described in compute().
  static Vec2 forecast_point(const Forecast& f, int j, int tau, const Vec2& anchor) noexcept {
    return tau == 0 ? anchor : f.at(j, tau);
  }

  void prepare_pedestrians(const Forecast& forecast,
                           const std::vector<PedestrianObservation>* now) {
    const int h = forecast.horizon();
    const double ratio = config_.model_dt_s / config_.forecast_dt_s;
    num_peds_ = 0;
    for (int j = 0; j < forecast.size(); ++j) {
      bool ok = std::isfinite(forecast.radius(j));
      for (int tau = 1; tau <= h && ok; ++tau) ok = forecast.at(j, tau).allFinite();
      Vec2 anchor = h >= 2 ? Vec2(2.0 * forecast.at(j, 1) - forecast.at(j, 2)) : forecast.at(j, 1);
      if (ok && now != nullptr) {
        for (const PedestrianObservation& o : *now) {
          if (o.id == forecast.id(j) && o.position.allFinite()) {
            anchor = o.position;
            break;
          }
        }
      }
      if (!ok || num_peds_ >= config_.max_pedestrians) {
        ++result_.pedestrians_rejected;
        continue;
      }
      const int p = num_peds_++;
      ped_r_[p] = forecast.radius(j);
      const Vec2 last = forecast_point(forecast, j, h, anchor);
      const Vec2 last_step = last - forecast_point(forecast, j, h - 1, anchor);
      for (int t = 0; t < config_.time_steps; ++t) {
        const double s = static_cast<double>(t + 1) * ratio;  // forecast steps after now
        Vec2 y;
        if (s >= static_cast<double>(h)) {
          y = last + (s - static_cast<double>(h)) * last_step;
        } else {
          const int k = static_cast<int>(std::floor(s));
          const double frac = s - static_cast<double>(k);
          const Vec2 a = forecast_point(forecast, j, k, anchor);
          const Vec2 b = forecast_point(forecast, j, k + 1, anchor);
          y = a + frac * (b - a);
        }
        ped_x_(t, p) = y.x();
        ped_y_(t, p) = y.y();
      }
    }
    result_.pedestrians_used = num_peds_;
  }

  void sample_noise() noexcept { detail::fill_standard_normal(noise_, u1_, u2_, rng_); }

  // Rolls all samples out step by step (time outer, samples inner) and accumulates each cost
  // term vectorized over samples.
  void rollout_and_score(const double* x0, const Vec2& goal, const StaticObstacles& obstacles) {
    const Eigen::Index k = config_.batch_size;
    const int steps = config_.time_steps;
    const double v_lo = model_.control_lower(Unicycle::kVCmd);
    const double v_hi = model_.control_upper(Unicycle::kVCmd);
    const double w_lo = model_.control_lower(Unicycle::kOmegaCmd);
    const double w_hi = model_.control_upper(Unicycle::kOmegaCmd);
    const float sv = static_cast<float>(config_.v_std_mps);
    const float sw = static_cast<float>(config_.omega_std_radps);
    const float* eps_v = noise_.data();
    const float* eps_w = noise_.data() + k * steps;
    const double rr = config_.robot_radius_m;
    const double ped_infl = config_.pedestrians.influence_m;
    const double obs_infl = config_.obstacles.influence_m;
    const double gv = config_.gamma / (config_.v_std_mps * config_.v_std_mps);
    const double gw = config_.gamma / (config_.omega_std_radps * config_.omega_std_radps);
    const bool use_path = has_path_ && config_.path.weight > 0.0;
    const Vec2 seg_a = path_start_;
    const Vec2 seg_ab = goal - path_start_;
    const double seg_len2 = seg_ab.squaredNorm();

    for (Eigen::Index i = 0; i < k; ++i)
      state_.col(i) = Eigen::Map<const Eigen::Matrix<double, 5, 1>>(x0);
    costs_.setZero();
    goal_acc_.setZero();
    path_acc_.setZero();
    ped_acc_.setZero();
    obs_acc_.setZero();
    smooth_acc_.setZero();
    min_ped_clear_.setConstant(std::numeric_limits<double>::infinity());
    min_obs_clear_.setConstant(std::numeric_limits<double>::infinity());

    for (int t = 0; t < steps; ++t) {
      const double uv = u_(t, 0);
      const double uw = u_(t, 1);
      const Eigen::Index off = static_cast<Eigen::Index>(t) * k;
      for (Eigen::Index i = 0; i < k; ++i) {
        const double u[2] = {
            detail::clamp(uv + static_cast<double>(sv * eps_v[off + i]), v_lo, v_hi),
            detail::clamp(uw + static_cast<double>(sw * eps_w[off + i]), w_lo, w_hi)};
        double xn[Unicycle::kStateSize];
        model_.step(state_.col(i).data(), u, xn);
        for (int s = 0; s < Unicycle::kStateSize; ++s) state_(s, i) = xn[s];
        cv_(i, t) = xn[Unicycle::kV];
        cw_(i, t) = xn[Unicycle::kOmega];
        px_[i] = xn[Unicycle::kX];
        py_[i] = xn[Unicycle::kY];
      }
      // Control term of Williams et al. (Nav2 form): gamma/sigma^2 * u_t * (v_sampled - u_t).
      costs_ += gv * uv * (cv_.col(t) - uv) + gw * uw * (cw_.col(t) - uw);
      // Smoothness against the previous step (the current state at t = 0).
      if (t == 0) {
        smooth_acc_ +=
            (cv_.col(0) - x0[Unicycle::kV]).square() + (cw_.col(0) - x0[Unicycle::kOmega]).square();
      } else {
        smooth_acc_ +=
            (cv_.col(t) - cv_.col(t - 1)).square() + (cw_.col(t) - cw_.col(t - 1)).square();
      }
      goal_acc_ += ((px_ - goal.x()).square() + (py_ - goal.y()).square()).sqrt();
      if (use_path) {
        if (seg_len2 > 0.0) {
          scratch_ = (((px_ - seg_a.x()) * seg_ab.x() + (py_ - seg_a.y()) * seg_ab.y()) / seg_len2)
                         .max(0.0)
                         .min(1.0);
          path_acc_ += ((px_ - seg_a.x() - scratch_ * seg_ab.x()).square() +
                        (py_ - seg_a.y() - scratch_ * seg_ab.y()).square())
                           .sqrt();
        } else {
          path_acc_ += ((px_ - seg_a.x()).square() + (py_ - seg_a.y()).square()).sqrt();
        }
      }
      // Bounding box of the samples at this step: pedestrians and discs farther than the
      // influence distance from it cannot contribute and are skipped.
      const double bx0 = px_.minCoeff(), bx1 = px_.maxCoeff();
      const double by0 = py_.minCoeff(), by1 = py_.maxCoeff();
      for (int j = 0; j < num_peds_; ++j) {
        const double yx = ped_x_(t, j), yy = ped_y_(t, j);
        const double reach = rr + ped_r_[j] + ped_infl;
        if (yx < bx0 - reach || yx > bx1 + reach || yy < by0 - reach || yy > by1 + reach) continue;
        scratch_ = ((px_ - yx).square() + (py_ - yy).square()).sqrt() - (rr + ped_r_[j]);
        min_ped_clear_ = min_ped_clear_.min(scratch_);
        ped_acc_ += (ped_infl - scratch_).max(0.0).square();
      }
      for (const DiscObstacle& d : obstacles.discs) {
        const double reach = rr + d.radius_m + obs_infl;
        if (d.center.x() < bx0 - reach || d.center.x() > bx1 + reach ||
            d.center.y() < by0 - reach || d.center.y() > by1 + reach)
          continue;
        scratch_ = ((px_ - d.center.x()).square() + (py_ - d.center.y()).square()).sqrt() -
                   (rr + d.radius_m);
        min_obs_clear_ = min_obs_clear_.min(scratch_);
        obs_acc_ += (obs_infl - scratch_).max(0.0).square();
      }
      for (const SegmentObstacle& sg : obstacles.segments) {
        const Vec2 ab = sg.b - sg.a;
        const double len2 = ab.squaredNorm();
        if (len2 > 0.0) {
          scratch2_ =
              (((px_ - sg.a.x()) * ab.x() + (py_ - sg.a.y()) * ab.y()) / len2).max(0.0).min(1.0);
        } else {
          scratch2_.setZero();
        }
        scratch_ = ((px_ - sg.a.x() - scratch2_ * ab.x()).square() +
                    (py_ - sg.a.y() - scratch2_ * ab.y()).square())
                       .sqrt() -
                   rr;
        min_obs_clear_ = min_obs_clear_.min(scratch_);
        obs_acc_ += (obs_infl - scratch_).max(0.0).square();
      }
    }
    const double inv_t = 1.0 / static_cast<double>(steps);
    costs_ += inv_t * (config_.goal.weight * goal_acc_ + config_.path.weight * path_acc_ +
                       config_.pedestrians.weight * ped_acc_ + config_.obstacles.weight * obs_acc_ +
                       config_.smoothness.weight * smooth_acc_);
    costs_ += (min_ped_clear_ < 0.0).cast<double>() * config_.pedestrians.collision_cost +
              (min_obs_clear_ < 0.0).cast<double>() * config_.obstacles.collision_cost;
    result_.collision_free_samples =
        static_cast<int>(((min_ped_clear_ >= 0.0) && (min_obs_clear_ >= 0.0)).count());
  }

  // Softmax weights and the weighted average of the sampled feasible controls (Nav2 form).
  void update_controls() noexcept {
    const double min_cost = costs_.minCoeff();
    result_.min_cost = min_cost;
    weights_ = (-(costs_ - min_cost) / config_.temperature).exp();
    weights_ /= weights_.sum();  // >= 1: the best sample has weight exp(0)
    result_.effective_samples = 1.0 / weights_.square().sum();
    u_.col(0).noalias() = cv_.matrix().transpose() * weights_.matrix();
    u_.col(1).noalias() = cw_.matrix().transpose() * weights_.matrix();
    const double v_lo = model_.control_lower(Unicycle::kVCmd);
    const double v_hi = model_.control_upper(Unicycle::kVCmd);
    const double w_lo = model_.control_lower(Unicycle::kOmegaCmd);
    const double w_hi = model_.control_upper(Unicycle::kOmegaCmd);
    u_.col(0) = u_.col(0).cwiseMax(v_lo).cwiseMin(v_hi);
    u_.col(1) = u_.col(1).cwiseMax(w_lo).cwiseMin(w_hi);
  }

  void rollout_optimal(const double* x0) noexcept {
    double x[Unicycle::kStateSize];
    double xn[Unicycle::kStateSize];
    std::copy(x0, x0 + Unicycle::kStateSize, x);
    optimal_[0] = Vec2(x[Unicycle::kX], x[Unicycle::kY]);
    for (int t = 0; t < config_.time_steps; ++t) {
      const double u[2] = {u_(t, 0), u_(t, 1)};
      model_.step(x, u, xn);
      std::copy(xn, xn + Unicycle::kStateSize, x);
      optimal_[static_cast<std::size_t>(t) + 1] = Vec2(x[Unicycle::kX], x[Unicycle::kY]);
    }
  }

  // Warm start: drop the controls executed during one control period, repeat the last one.
  void shift_controls() noexcept {
    const int steps = config_.time_steps;
    if (shift_ <= 0) return;
    for (int t = 0; t < steps; ++t) {
      const int src = std::min(t + shift_, steps - 1);
      u_.row(t) = u_.row(src);
    }
  }

  MppiConfig config_;
  Unicycle model_;
  detail::Xoshiro256Plus rng_;
  int shift_ = 0;
  Eigen::ArrayXf noise_;  // [eps_v (K x T, column-major) | eps_w (K x T)], standard normal
  Eigen::ArrayXf u1_, u2_;
  Eigen::ArrayXXd cv_, cw_;  // K x T executed (limit-clamped) sampled velocities
  Eigen::Matrix<double, Unicycle::kStateSize, Eigen::Dynamic> state_;
  Eigen::ArrayXd px_, py_, scratch_, scratch2_;
  Eigen::ArrayXd costs_, goal_acc_, path_acc_, ped_acc_, obs_acc_, smooth_acc_;
  Eigen::ArrayXd min_ped_clear_, min_obs_clear_, weights_;
  ControlSequence u_;
  Eigen::ArrayXXd ped_x_, ped_y_;  // T x P interpolated forecasts
  Eigen::ArrayXd ped_r_;
  int num_peds_ = 0;
  Vec2 path_start_ = Vec2::Zero();
  bool has_path_ = false;
  std::vector<Vec2> optimal_;
  MppiResult result_;
};

/// `MppiPlanner` options: the controller plus the shared track history / predictor sizes.
/// Per episode, reset() overrides the controller's robot limits, radius, forecast step and control
/// period with the EpisodeContext values, so the planner rolls out exactly the simulated robot.
struct MppiPlannerConfig {
  MppiConfig mppi;
  int history_length = 8;              ///< constant-velocity predictor window, steps
  int max_tracks = 64;                 ///< tracked pedestrians
  bool follow_start_goal_line = true;  ///< enable the path term on the start-goal segment
  void validate() const {
    mppi.validate();
    coconav::detail::require(history_length >= 1, "MppiPlannerConfig::history_length",
                             "must be at least 1");
    coconav::detail::require(max_tracks >= 1, "MppiPlannerConfig::max_tracks",
                             "must be at least 1");
  }
};

/// MPPI behind the evaluation interface: TrackHistory -> ConstantVelocityPredictor -> MPPI.
class MppiPlanner final : public Planner {
 public:
  explicit MppiPlanner(const MppiPlannerConfig& config = MppiPlannerConfig{})
      : config_(validated(config)),
        tracks_(TrackHistoryConfig{config_.history_length, config_.max_tracks}),
        controller_(config_.mppi) {}

  std::string name() const override { return "mppi"; }

  void reset(const EpisodeContext& context) override {
    MppiConfig c = config_.mppi;
    c.robot.v_min_mps = context.limits.v_min_mps;
    c.robot.v_max_mps = context.limits.v_max_mps;
    c.robot.omega_max_radps = context.limits.omega_max_radps;
    c.robot.a_max_mps2 = context.limits.a_max_mps2;
    c.robot.alpha_max_radps2 = context.limits.alpha_max_radps2;
    c.robot_radius_m = context.robot_radius_m;
    c.forecast_dt_s = context.dt_s;
    c.control_period_s = context.dt_s;
    c.seed = config_.mppi.seed ^ (context.seed * 0x9E3779B97F4A7C15ULL);
    controller_ = MppiController(c);
    if (config_.follow_start_goal_line) {
      controller_.set_reference_path(Vec2(context.start.x, context.start.y));
    }
    tracks_.reset();
    forecast_ = Forecast(std::max(1, context.horizon), config_.max_tracks);
    predictor_ = ConstantVelocityPredictor(
        ConstantVelocityConfig{config_.history_length, std::max(1, context.horizon)});
  }

  PlanningOutput plan(const PlanningInput& input) override {
    PlanningOutput out;
    out.mode = PlanMode::kNominal;
    static const std::vector<PedestrianObservation> kNone;
    static const StaticObstacles kNoObstacles;
    const std::vector<PedestrianObservation>& peds =
        input.pedestrians != nullptr ? *input.pedestrians : kNone;
    const TrackUpdateStatus st = tracks_.update(input.step, peds);
    out.perception_exception = st.time_rejected || st.rejected_non_finite > 0;
    forecast_.clear();
    if (!predictor_(tracks_, forecast_)) out.perception_exception = true;
    const double x0[Unicycle::kStateSize] = {input.robot.x, input.robot.y, input.robot.theta,
                                             input.robot.v, input.robot.omega};
    const MppiResult& r =
        controller_.compute(x0, input.goal, forecast_,
                            input.obstacles != nullptr ? *input.obstacles : kNoObstacles, &peds);
    if (r.status != MppiStatus::kOk) {
      out.mode = PlanMode::kBraking;
      out.v_cmd = 0.0;
      out.omega_cmd = 0.0;
      return out;
    }
    out.v_cmd = r.v_cmd;
    out.omega_cmd = r.omega_cmd;
    // Planned path at the planning step (every shift_steps() MPPI steps), for figures.
    const int stride = std::max(1, controller_.config().shift_steps());
    const std::vector<Vec2>& opt = controller_.optimal_positions();
    for (std::size_t t = 0; t < opt.size(); t += static_cast<std::size_t>(stride))
      out.planned_path.push_back(opt[t]);
    return out;
  }

  const MppiController& controller() const noexcept { return controller_; }

 private:
  static const MppiPlannerConfig& validated(const MppiPlannerConfig& c) {
    c.validate();
    return c;
  }

  MppiPlannerConfig config_;
  TrackHistory tracks_;
  ConstantVelocityPredictor predictor_{ConstantVelocityConfig{}};
  Forecast forecast_{12, 64};
  MppiController controller_;
};

}  // namespace coconav::eval
