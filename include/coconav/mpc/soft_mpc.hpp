// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Soft MPC (paper Eqs. compact_mpc, compact_mpc_obj, compact_mpc_dyn, compact_soft_margin): the
/// nominal candidate of the relax-then-verify planner. Conformal no-go regions enter as smooth
/// penalties, never as hard constraints, so the problem is always solvable; the result is NEVER
/// trusted as safe (the certifier decides). See docs/mpc.md for the formulas and parameters.
///
/// This is, with mpc/dynamics_check.hpp, the only header of the library that includes Ceres.

#include <ceres/ceres.h>
#include <ceres/jet.h>
#include <ceres/tiny_solver.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/types.hpp"
#include "coconav/models/dynamics.hpp"
#include "coconav/models/rollout.hpp"

namespace coconav {

/// Which solver runs the soft MPC.
enum class MpcBackend {
  /// ceres::TinySolver (Levenberg-Marquardt, dense, fixed-size normal equations): no heap
  /// allocation per solve; bounds by a smooth reparametrization. Horizon <= 32.
  kTiny,
  /// A ceres::Problem built once and reused, solved by ceres::Solve with native bounds. Allocates
  /// inside Ceres on every solve; any horizon.
  kProblem,
};

/// Weights of the cost terms (each term is a sum of squared residuals, see docs/mpc.md). A
/// "quasi-hard" MPC is these with very large `pedestrian` and `obstacle`.
struct MpcWeights {
  double goal_tracking = 1.0;    ///< 1/m^2: sum_tau ||p_tau - r_tau||^2 (reference carrot r_tau)
  double terminal = 5.0;         ///< 1/m^2: ||p_H - r_H||^2
  double speed = 1.0;            ///< (s/m)^2: sum_tau (speed_tau - v_ref)^2
  double control_effort = 0.05;  ///< 1/[u]^2: sum_t ||u_t||^2
  double smoothness = 0.5;       ///< 1/[u]^2: sum_t ||u_t - u_{t-1}||^2, u_{-1} = last command
  double saturation = 10.0;      ///< 1/[u]^2: sum_t ||u_t - u_applied,t||^2 (if the model has it)
  double pedestrian = 2000.0;    ///< 1/m^2: sum_tau sum_j psi(d_{k,j}^tau)
  double obstacle = 2000.0;      ///< 1/m^2: same penalty on static discs and segments

  /// @throws ConfigError naming the first negative or non-finite weight.
  void validate() const {
    const auto ok = [](double w) { return std::isfinite(w) && w >= 0.0; };
    detail::require(ok(goal_tracking), "MpcWeights::goal_tracking", "must be finite and >= 0");
    detail::require(ok(terminal), "MpcWeights::terminal", "must be finite and >= 0");
    detail::require(ok(speed), "MpcWeights::speed", "must be finite and >= 0");
    detail::require(ok(control_effort), "MpcWeights::control_effort", "must be finite and >= 0");
    detail::require(ok(smoothness), "MpcWeights::smoothness", "must be finite and >= 0");
    detail::require(ok(saturation), "MpcWeights::saturation", "must be finite and >= 0");
    detail::require(ok(pedestrian), "MpcWeights::pedestrian", "must be finite and >= 0");
    detail::require(ok(obstacle), "MpcWeights::obstacle", "must be finite and >= 0");
  }
};

/// Configuration of the soft MPC. Parameter table in docs/mpc.md.
struct SoftMpcConfig {
  int horizon = 12;                ///< H, steps of the dynamics' dt (== forecast step)
  int max_pedestrians = 32;        ///< pedestrians penalised per solve (nearest to the robot first)
  int max_discs = 16;              ///< static discs penalised per solve (first ones in the list)
  int max_segments = 16;           ///< static segments penalised per solve (first ones in the list)
  double robot_radius_m = 0.35;    ///< R_r
  double d_safe_m = 0.1;           ///< d_safe of the certificate, metres
  double margin_buffer_m = 0.1;    ///< target d >= d_safe + buffer (covers epsilon), metres
  double obstacle_margin_m = 0.2;  ///< target clearance to static obstacles, metres
  double penalty_softness_m = 0.05;  ///< s of psi: width of the softplus knee, metres, > 0
  double q_cap_m = 5.0;              ///< q_eff above this (including +inf) is used as this, metres
  /// Radius growth cap, m/s: the penalty at step tau uses min(q_eff, q_cap_m, q_cap_rate_mps
  /// tau dt). Long-horizon calibrated sets of several metres then shape the plan like a
  /// plausible forecast error instead of forcing a detour around the whole crowd; the certificate
  /// still uses the full radii. +inf (default): no growth cap.
  double q_cap_rate_mps = std::numeric_limits<double>::infinity();
  /// Steps exempt from the growth cap, >= 0: steps tau <= this use min(q_eff, q_cap_m), and the
  /// growth cap of later steps starts from the radius used at step `q_cap_exempt_steps`:
  /// min(q_eff, q_cap_m, q_used(n) + q_cap_rate_mps (tau - n) dt) with n = q_cap_exempt_steps.
  /// Set it to the certificate's pedestrian horizon H_c, so that the plan keeps the clearance
  /// the certifier will ask of it there. 0 (default): the cap applies from tau = 1.
  int q_cap_exempt_steps = 0;
  /// Pedestrian penalty weight at step tau is weights.pedestrian x discount^(tau-1), in (0, 1]:
  /// below 1 the far, wide calibrated sets shape the plan less than the near ones (1: all equal,
  /// the paper's objective).
  double pedestrian_discount = 1.0;
  /// Radius-normalised pedestrian penalty, metres, > 0: the pedestrian residual of step tau is
  /// divided by (1 + q_used(tau) / radius_weight_scale_m), q_used the radius after the caps. A
  /// metre of intrusion into a wide, long-horizon set then weighs less than a metre into a
  /// narrow, near one, as the chance of a contact does. +inf (default): off, every step weighs
  /// the same (the paper's objective).
  double radius_weight_scale_m = std::numeric_limits<double>::infinity();
  /// Closing-speed margin, seconds, >= 0: a pedestrian whose forecast approaches the robot's
  /// current position at c m/s (first forecast step, c >= 0) is kept closing_margin_s x c metres
  /// farther away at every step, on top of margin_buffer_m. 0 (default): off.
  double closing_margin_s = 0.0;
  double goal_slowdown_radius_m = 1.0;  ///< v_ref = v_des min(1, ||goal - p_0|| / radius)
  /// Lattice of initial guesses, levels per control dimension, 0 (off) or in [2, 9]. Before
  /// each solve the objective is evaluated on the control sequences of a lattice: each control
  /// dimension takes `lattice_levels` values evenly spaced over its box [control_lower,
  /// control_upper], held for the first `lattice_split_steps` steps and then switched to a
  /// second lattice command (two-phase sequences; with lattice_split_steps = 0 or >= horizon, one
  /// command held over the whole horizon). When the sequence of lowest cost costs less than the
  /// warm start, Levenberg-Marquardt starts from it instead: a local solver started only from
  /// the warm start stays on one side of a pedestrian, in one gap of a flow and at one speed
  /// profile. Costs levels^nu (constant) or levels^(2 nu) (two-phase) objective evaluations per
  /// solve, no allocation. Dimensions without a finite box use 0. 0 (default): warm start only
  /// (the paper). With exact forecasts, 3 levels and 4 split steps cut the collisions of the
  /// composition by half or more (docs/results.md, "Lattice of initial guesses").
  int lattice_levels = 0;
  /// Steps of the first phase of the lattice sequences, >= 0 (0: constant sequences only).
  int lattice_split_steps = 0;
  MpcWeights weights;
  MpcBackend backend = MpcBackend::kTiny;
  int max_iterations = 20;  ///< Levenberg-Marquardt steps per solve
  /// Wall-time budget of one solve, seconds (+inf: none). The first Levenberg-Marquardt
  /// iteration always completes, whatever the budget; once the budget is spent the solve stops
  /// with MpcStatus::kTimeBudget and the best iterate (counted in FaultTally::solver_budget_hit
  /// of the planner). 10 ms suits planning periods of 50 ms and more in any build: an
  /// optimised build converges or reaches max_iterations in about 0.1-0.3 ms at 12
  /// pedestrians, an unoptimised one takes 2-7 ms (docs/mpc.md).
  double time_budget_s = 0.01;
  double function_tolerance = 1e-4;   ///< stop when |cost change| < this x cost (relative)
  double gradient_tolerance = 1e-6;   ///< max-norm of the (scaled) gradient
  double parameter_tolerance = 1e-6;  ///< relative step size

  /// Target of the soft margin: psi is ~0 for d >= this (metres).
  double margin_target_m() const noexcept { return d_safe_m + margin_buffer_m; }

  /// @throws ConfigError naming the first invalid field.
  void validate() const {
    detail::require(horizon >= 1, "SoftMpcConfig::horizon", "must be >= 1");
    detail::require(backend != MpcBackend::kTiny || horizon <= 32, "SoftMpcConfig::horizon",
                    "must be <= 32 with MpcBackend::kTiny (use kProblem for longer horizons)");
    detail::require(max_pedestrians >= 0, "SoftMpcConfig::max_pedestrians", "must be >= 0");
    detail::require(max_discs >= 0, "SoftMpcConfig::max_discs", "must be >= 0");
    detail::require(max_segments >= 0, "SoftMpcConfig::max_segments", "must be >= 0");
    const auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
    detail::require(nonneg(robot_radius_m), "SoftMpcConfig::robot_radius_m",
                    "must be finite and >= 0");
    detail::require(nonneg(d_safe_m), "SoftMpcConfig::d_safe_m", "must be finite and >= 0");
    detail::require(nonneg(margin_buffer_m), "SoftMpcConfig::margin_buffer_m",
                    "must be finite and >= 0");
    detail::require(nonneg(obstacle_margin_m), "SoftMpcConfig::obstacle_margin_m",
                    "must be finite and >= 0");
    detail::require(std::isfinite(penalty_softness_m) && penalty_softness_m > 0.0,
                    "SoftMpcConfig::penalty_softness_m", "must be finite and > 0");
    detail::require(std::isfinite(q_cap_m) && q_cap_m > 0.0, "SoftMpcConfig::q_cap_m",
                    "must be finite and > 0");
    detail::require(q_cap_rate_mps > 0.0, "SoftMpcConfig::q_cap_rate_mps",
                    "must be > 0 (+inf: no growth cap)");
    detail::require(q_cap_exempt_steps >= 0, "SoftMpcConfig::q_cap_exempt_steps", "must be >= 0");
    detail::require(pedestrian_discount > 0.0 && pedestrian_discount <= 1.0,
                    "SoftMpcConfig::pedestrian_discount", "must be in (0, 1]");
    detail::require(radius_weight_scale_m > 0.0, "SoftMpcConfig::radius_weight_scale_m",
                    "must be > 0 (+inf: off)");
    detail::require(std::isfinite(closing_margin_s) && closing_margin_s >= 0.0,
                    "SoftMpcConfig::closing_margin_s", "must be finite and >= 0");
    detail::require(std::isfinite(goal_slowdown_radius_m) && goal_slowdown_radius_m > 0.0,
                    "SoftMpcConfig::goal_slowdown_radius_m", "must be finite and > 0");
    weights.validate();
    detail::require(backend == MpcBackend::kTiny || backend == MpcBackend::kProblem,
                    "SoftMpcConfig::backend", "unknown backend");
    detail::require(lattice_levels == 0 || (lattice_levels >= 2 && lattice_levels <= 9),
                    "SoftMpcConfig::lattice_levels", "must be 0 (off) or in [2, 9]");
    detail::require(lattice_split_steps >= 0, "SoftMpcConfig::lattice_split_steps", "must be >= 0");
    detail::require(max_iterations >= 1, "SoftMpcConfig::max_iterations", "must be >= 1");
    detail::require(time_budget_s > 0.0, "SoftMpcConfig::time_budget_s",
                    "must be > 0 (+inf for no budget)");
    detail::require(nonneg(function_tolerance), "SoftMpcConfig::function_tolerance",
                    "must be finite and >= 0");
    detail::require(nonneg(gradient_tolerance), "SoftMpcConfig::gradient_tolerance",
                    "must be finite and >= 0");
    detail::require(nonneg(parameter_tolerance), "SoftMpcConfig::parameter_tolerance",
                    "must be finite and >= 0");
  }
};

/// What the MPC tracks.
struct MpcReference {
  Vec2 goal = Vec2::Zero();        ///< metres, world frame
  double desired_speed_mps = 0.8;  ///< cruise speed, m/s, >= 0
};

enum class MpcStatus {
  kConverged,       ///< a tolerance was met
  kIterationLimit,  ///< max_iterations reached
  kTimeBudget,      ///< time_budget_s reached (result still usable if finite)
  kFailed,          ///< solver failure or non-finite result (or forced for testing)
  kNonFiniteInput,  ///< NaN/inf in x0, reference, forecast, q_eff (NaN or -inf) or obstacles
  kInvalidInput,    ///< sizes do not match (forecast horizon < H)
};

inline const char* to_string(MpcStatus s) noexcept {
  switch (s) {
    case MpcStatus::kConverged:
      return "converged";
    case MpcStatus::kIterationLimit:
      return "iteration_limit";
    case MpcStatus::kTimeBudget:
      return "time_budget";
    case MpcStatus::kFailed:
      return "failed";
    case MpcStatus::kNonFiniteInput:
      return "non_finite_input";
    case MpcStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

/// Outcome of one solve. `usable` only says the rollout is finite and came from a solver that did
/// not fail; it is never a safety statement.
struct MpcReport {
  MpcStatus status = MpcStatus::kFailed;
  bool usable = false;
  int iterations = 0;                       ///< Levenberg-Marquardt steps taken
  double solve_time_s = 0.0;                ///< wall time of solve(), seconds
  double initial_cost = 0.0;                ///< 1/2 sum r^2 at the warm start (Ceres convention)
  double final_cost = 0.0;                  ///< 1/2 sum r^2 at the result
  double worst_soft_violation_m = 0.0;      ///< max_{tau,j} (margin_target - d_{k,j}^tau)_+, metres
  double worst_obstacle_violation_m = 0.0;  ///< same for static obstacles (obstacle_margin_m)
  int pedestrians_considered = 0;           ///< tracks penalised (<= max_pedestrians)
  int pedestrians_ignored = 0;              ///< tracks beyond max_pedestrians (farthest first)
  int obstacles_ignored = 0;                ///< discs + segments beyond max_discs / max_segments
  bool warm_started = false;                ///< initial guess was the shifted previous solution
  /// The result came from the lattice guess (SoftMpcConfig::lattice_levels), not the warm start.
  bool lattice_selected = false;
};

/// The cost terms, in row order of the stacked residual vector.
enum class MpcTerm {
  kGoalTracking,
  kTerminal,
  kSpeed,
  kControlEffort,
  kSmoothness,
  kSaturation,
  kPedestrians,
  kDiscs,
  kSegments,
};
inline constexpr int kNumMpcTerms = 9;

namespace detail {

/// Numerically stable log(1 + e^z).
inline double softplus(double z) noexcept {
  return z > 0.0 ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z));
}
/// 1 / (1 + e^-z), the derivative of softplus.
inline double sigmoid(double z) noexcept {
  if (z >= 0.0) return 1.0 / (1.0 + std::exp(-z));
  const double e = std::exp(z);
  return e / (1.0 + e);
}

/// Smoothing of Euclidean norms so that their gradient stays finite at 0 (metres).
inline constexpr double kNormEpsilonM = 1e-6;

/// Index `stride * row + col` of a row-major array, computed in std::size_t.
inline std::size_t flat_index(int stride, int row, int col) noexcept {
  return static_cast<std::size_t>(stride) * static_cast<std::size_t>(row) +
         static_cast<std::size_t>(col);
}

}  // namespace detail

/// The soft MPC objective as a stacked least-squares residual over the control sequence
/// U = (u_0, ..., u_{H-1}) (nu H parameters, control t at index nu t): 1/2 ||r(U)||^2 with the
/// dynamics eliminated by roll-out (single shooting). Jacobians are exact: per-step dynamics
/// Jacobians by ceres::Jet, chained through the roll-out and the closed-form derivatives of each
/// term. Both backends of SoftMpc evaluate this class; it is public so that the derivatives of
/// every term can be tested against numerical differentiation.
template <class Dynamics>
class SoftMpcObjective {
 public:
  static constexpr int kNx = Dynamics::kStateSize;
  static constexpr int kNu = Dynamics::kControlSize;

  /// Allocates all storage (configuration time). @throws ConfigError if `config` is invalid.
  SoftMpcObjective(const Dynamics& dyn, const SoftMpcConfig& config)
      : dyn_(dyn), config_(config), horizon_(config.horizon), n_(kNu * config.horizon) {
    config_.validate();
    static_assert(is_dynamics_v<Dynamics>, "Dynamics must satisfy models/dynamics.hpp");
    int rows = 0;
    const int h = horizon_;
    const int counts[kNumMpcTerms] = {2 * h, 2, h, n_, n_, has_applied_control_v<Dynamics> ? n_ : 0,
                                      h,     h, h};
    for (int i = 0; i < kNumMpcTerms; ++i) {
      offset_[static_cast<std::size_t>(i)] = rows;
      rows_[static_cast<std::size_t>(i)] = counts[i];
      rows += counts[i];
    }
    num_residuals_ = rows;
    states_.setZero(kNx, h + 1);
    positions_.assign(static_cast<std::size_t>(h) + 1, Vec2::Zero());
    sens_.setZero(kNx, n_);
    sens_next_.setZero(kNx, n_);
    pos_sens_.setZero(2 * (Eigen::Index{h} + 1), n_);
    jacobian_.setZero(num_residuals_, n_);
    reference_.assign(static_cast<std::size_t>(h) + 1, Vec2::Zero());
    q_pen_.assign(static_cast<std::size_t>(h), 0.0);
    ped_extra_.assign(static_cast<std::size_t>(config.max_pedestrians), 0.0);
    ped_index_.assign(static_cast<std::size_t>(config.max_pedestrians), 0);
    ped_dist_.assign(static_cast<std::size_t>(config.max_pedestrians), 0.0);
    ped_radius_.assign(static_cast<std::size_t>(config.max_pedestrians), 0.0);
    ped_scale_.assign(static_cast<std::size_t>(config.max_pedestrians), 1.0);
    ped_pos_.assign(static_cast<std::size_t>(config.max_pedestrians) * static_cast<std::size_t>(h),
                    Vec2::Zero());
    discs_.assign(static_cast<std::size_t>(config.max_discs), DiscObstacle{});
    segments_.assign(static_cast<std::size_t>(config.max_segments), SegmentObstacle{});
    x0_.fill(0.0);
    u_prev_.fill(0.0);
    set_weights(config.weights);
  }

  int num_parameters() const noexcept { return n_; }
  int num_residuals() const noexcept { return num_residuals_; }
  int horizon() const noexcept { return horizon_; }
  /// First row and number of rows of `term` in the residual vector.
  int term_offset(MpcTerm term) const noexcept { return offset_[index(term)]; }
  int term_rows(MpcTerm term) const noexcept { return rows_[index(term)]; }
  const SoftMpcConfig& config() const noexcept { return config_; }
  const Dynamics& dynamics() const noexcept { return dyn_; }
  /// The radius the pedestrian penalty of the last loaded problem uses at step tau (1..H), after
  /// q_cap_m and the growth cap; metres. NaN outside 1..H.
  double penalty_radius(int tau) const noexcept {
    if (tau < 1 || tau > horizon_) return std::numeric_limits<double>::quiet_NaN();
    return q_pen_[static_cast<std::size_t>(tau - 1)];
  }
  const MpcWeights& weights() const noexcept { return config_.weights; }

  /// Replaces the weights (e.g. for the quasi-hard ablation). @throws ConfigError if invalid.
  void set_weights(const MpcWeights& w) {
    w.validate();
    config_.weights = w;
    sw_goal_ = std::sqrt(w.goal_tracking);
    sw_terminal_ = std::sqrt(w.terminal);
    sw_speed_ = std::sqrt(w.speed);
    sw_effort_ = std::sqrt(w.control_effort);
    sw_smooth_ = std::sqrt(w.smoothness);
    sw_sat_ = std::sqrt(w.saturation);
    sw_ped_ = std::sqrt(w.pedestrian);
    sw_obs_ = std::sqrt(w.obstacle);
    sw_ped_tau_.assign(static_cast<std::size_t>(horizon_), sw_ped_);
    double f = 1.0;
    for (int tau = 1; tau <= horizon_; ++tau) {
      sw_ped_tau_[static_cast<std::size_t>(tau - 1)] = sw_ped_ * std::sqrt(f);
      f *= config_.pedestrian_discount;
    }
  }

  /// Loads the data of one solve (no allocation). Returns kConverged when the data are accepted,
  /// else kNonFiniteInput / kInvalidInput with nothing usable loaded. `u_prev` (nu values) may be
  /// nullptr: then the smoothness row of u_0 is inactive.
  MpcStatus set_problem(const double* x0, const MpcReference& ref, const Forecast& forecast,
                        const double* q_eff, const StaticObstacles& obstacles,
                        const double* u_prev) noexcept {
    const int h = horizon_;
    loaded_ = false;
    for (int i = 0; i < kNx; ++i)
      if (!std::isfinite(x0[i])) return MpcStatus::kNonFiniteInput;
    if (!ref.goal.allFinite() || !std::isfinite(ref.desired_speed_mps) ||
        ref.desired_speed_mps < 0.0)
      return MpcStatus::kNonFiniteInput;
    if (u_prev != nullptr) {
      for (int i = 0; i < kNu; ++i)
        if (!std::isfinite(u_prev[i])) return MpcStatus::kNonFiniteInput;
    }
    if (!forecast.empty() && forecast.horizon() < h) return MpcStatus::kInvalidInput;
    const int exempt = std::min(config_.q_cap_exempt_steps, h);
    double q_base = 0.0;  // radius used at step `exempt` (0 before step 1)
    for (int tau = 1; tau <= h; ++tau) {
      const double q = q_eff[tau - 1];
      if (std::isnan(q) || q == -std::numeric_limits<double>::infinity())
        return MpcStatus::kNonFiniteInput;
      double used = std::min(q, config_.q_cap_m);
      if (tau > exempt) {
        used = std::min(used, q_base + config_.q_cap_rate_mps * dyn_.dt() * (tau - exempt));
      } else {
        q_base = used;
      }
      q_pen_[static_cast<std::size_t>(tau - 1)] = used;
    }
    for (int j = 0; j < forecast.size(); ++j) {
      if (!std::isfinite(forecast.radius(j))) return MpcStatus::kNonFiniteInput;
      if (!(std::isfinite(forecast.scale(j)) && forecast.scale(j) > 0.0))
        return MpcStatus::kNonFiniteInput;
      for (int tau = 1; tau <= h; ++tau)
        if (!forecast.at(j, tau).allFinite()) return MpcStatus::kNonFiniteInput;
    }
    for (const DiscObstacle& d : obstacles.discs)
      if (!d.center.allFinite() || !std::isfinite(d.radius_m)) return MpcStatus::kNonFiniteInput;
    for (const SegmentObstacle& s : obstacles.segments)
      if (!s.a.allFinite() || !s.b.allFinite()) return MpcStatus::kNonFiniteInput;

    for (int i = 0; i < kNx; ++i) x0_[static_cast<std::size_t>(i)] = x0[i];
    has_u_prev_ = u_prev != nullptr;
    for (int i = 0; i < kNu; ++i)
      u_prev_[static_cast<std::size_t>(i)] = has_u_prev_ ? u_prev[i] : 0.0;

    // Reference carrot r_tau: along the straight line to the goal at the desired speed, stopping
    // at the goal; speed reference slowed inside goal_slowdown_radius_m.
    const Vec2 p0 = dyn_.template position<double>(x0);
    const Vec2 to_goal = ref.goal - p0;
    const double dist = to_goal.norm();
    const Vec2 dir = dist > 1e-9 ? Vec2(to_goal / dist) : Vec2::Zero();
    for (int tau = 0; tau <= h; ++tau) {
      reference_[static_cast<std::size_t>(tau)] =
          p0 + std::min(dist, ref.desired_speed_mps * dyn_.dt() * tau) * dir;
    }
    v_ref_ = ref.desired_speed_mps * std::min(1.0, dist / config_.goal_slowdown_radius_m);

    // Pedestrians: keep the max_pedestrians nearest to p0 at tau = 1 (replace-the-farthest).
    num_peds_ = 0;
    ignored_peds_ = 0;
    const int cap = config_.max_pedestrians;
    for (int j = 0; j < forecast.size(); ++j) {
      const double dj = (forecast.at(j, 1) - p0).norm();
      if (num_peds_ < cap) {
        ped_index_[static_cast<std::size_t>(num_peds_)] = j;
        ped_dist_[static_cast<std::size_t>(num_peds_)] = dj;
        ++num_peds_;
        continue;
      }
      ++ignored_peds_;
      if (cap == 0) continue;
      int far = 0;
      for (int i = 1; i < num_peds_; ++i) {
        if (ped_dist_[static_cast<std::size_t>(i)] > ped_dist_[static_cast<std::size_t>(far)])
          far = i;
      }
      if (dj < ped_dist_[static_cast<std::size_t>(far)]) {
        ped_index_[static_cast<std::size_t>(far)] = j;
        ped_dist_[static_cast<std::size_t>(far)] = dj;
      }
    }
    for (int i = 0; i < num_peds_; ++i) {
      const int j = ped_index_[static_cast<std::size_t>(i)];
      ped_radius_[static_cast<std::size_t>(i)] = forecast.radius(j);
      ped_scale_[static_cast<std::size_t>(i)] = forecast.scale(j);
      for (int tau = 1; tau <= h; ++tau) ped(i, tau) = forecast.at(j, tau);
      double extra = 0.0;
      if (config_.closing_margin_s > 0.0 && h >= 2) {
        const Vec2 v = (forecast.at(j, 2) - forecast.at(j, 1)) / dyn_.dt();
        const Vec2 to_robot = p0 - forecast.at(j, 1);
        const double n = to_robot.norm();
        if (n > 1e-9) extra = config_.closing_margin_s * std::max(0.0, v.dot(to_robot) / n);
      }
      ped_extra_[static_cast<std::size_t>(i)] = extra;
    }
    num_discs_ = std::min(static_cast<int>(obstacles.discs.size()), config_.max_discs);
    num_segments_ = std::min(static_cast<int>(obstacles.segments.size()), config_.max_segments);
    for (int i = 0; i < num_discs_; ++i)
      discs_[static_cast<std::size_t>(i)] = obstacles.discs[static_cast<std::size_t>(i)];
    for (int i = 0; i < num_segments_; ++i)
      segments_[static_cast<std::size_t>(i)] = obstacles.segments[static_cast<std::size_t>(i)];
    ignored_obstacles_ = static_cast<int>(obstacles.discs.size()) - num_discs_ +
                         static_cast<int>(obstacles.segments.size()) - num_segments_;
    loaded_ = true;
    return MpcStatus::kConverged;
  }

  int pedestrians_considered() const noexcept { return num_peds_; }
  int pedestrians_ignored() const noexcept { return ignored_peds_; }
  int obstacles_ignored() const noexcept { return ignored_obstacles_; }
  const double* x0() const noexcept { return x0_.data(); }

  /// Residuals r(U) (num_residuals()) and, when `jacobian` is not null, dr/dU stored column-major
  /// with leading dimension num_residuals(). Returns false when a residual is non-finite or no
  /// problem is loaded. No allocation.
  bool evaluate(const double* u, double* residuals, double* jacobian) const noexcept {
    if (!loaded_) return false;
    const bool want_j = jacobian != nullptr;
    roll_out(u, want_j);
    const int h = horizon_;
    const int nr = num_residuals_;
    Eigen::Map<Eigen::VectorXd> r(residuals, nr);
    Eigen::Map<Eigen::MatrixXd> jac(want_j ? jacobian : jacobian_.data(), nr, n_);
    if (want_j) jac.setZero();

    // Goal tracking along the horizon: sqrt(w) (p_tau - r_tau), tau = 1..H.
    int row = term_offset(MpcTerm::kGoalTracking);
    for (int tau = 1; tau <= h; ++tau, row += 2) {
      r.segment<2>(row) = sw_goal_ * (pos(tau) - reference_[static_cast<std::size_t>(tau)]);
      if (want_j) jac.middleRows(row, 2) = sw_goal_ * pos_sens_.middleRows(pos_row(tau), 2);
    }
    // Terminal: sqrt(w_T) (p_H - r_H).
    row = term_offset(MpcTerm::kTerminal);
    r.segment<2>(row) = sw_terminal_ * (pos(h) - reference_[static_cast<std::size_t>(h)]);
    if (want_j) jac.middleRows(row, 2) = sw_terminal_ * pos_sens_.middleRows(pos_row(h), 2);
    // Speed: sqrt(w_v) (||p_tau - p_{tau-1}||_eps / dt - v_ref).
    row = term_offset(MpcTerm::kSpeed);
    const double inv_dt = 1.0 / dyn_.dt();
    for (int tau = 1; tau <= h; ++tau, ++row) {
      const Vec2 e = pos(tau) - pos(tau - 1);
      const double n = std::sqrt(e.squaredNorm() + detail::kNormEpsilonM * detail::kNormEpsilonM);
      r[row] = sw_speed_ * (n * inv_dt - v_ref_);
      if (want_j) {
        const Vec2 g = sw_speed_ * inv_dt * e / n;
        jac.row(row) = g.transpose() * (pos_sens_.middleRows(pos_row(tau), 2) -
                                        pos_sens_.middleRows(pos_row(tau - 1), 2));
      }
    }
    // Control effort: sqrt(w_u) u_t.
    row = term_offset(MpcTerm::kControlEffort);
    for (int c = 0; c < n_; ++c) {
      r[row + c] = sw_effort_ * u[c];
      if (want_j) jac(row + c, c) = sw_effort_;
    }
    // Smoothness: sqrt(w_s) (u_t - u_{t-1}), u_{-1} = previous command (inactive if unknown).
    row = term_offset(MpcTerm::kSmoothness);
    for (int c = 0; c < n_; ++c) {
      if (c < kNu) {
        r[row + c] = has_u_prev_ ? sw_smooth_ * (u[c] - u_prev_[static_cast<std::size_t>(c)]) : 0.0;
        if (want_j && has_u_prev_) jac(row + c, c) = sw_smooth_;
      } else {
        r[row + c] = sw_smooth_ * (u[c] - u[c - kNu]);
        if (want_j) {
          jac(row + c, c) = sw_smooth_;
          jac(row + c, c - kNu) = -sw_smooth_;
        }
      }
    }
    // Saturation (models with applied_control): filled by roll_out() into sat_ / jacobian rows.
    if constexpr (has_applied_control_v<Dynamics>) {
      row = term_offset(MpcTerm::kSaturation);
      for (int c = 0; c < n_; ++c) r[row + c] = sw_sat_ * sat_residual(c);
      if (want_j) jac.middleRows(row, n_) = sw_sat_ * sat_jacobian();
    }
    // Pedestrians, discs, segments: one row per (term, tau), r = sqrt(sum_j rho_j^2) with
    // rho = sqrt(w) s softplus((m - d)/s); r^2 = sum_j psi(d_j) exactly.
    const double m_ped = config_.margin_target_m();
    const double m_obs = config_.obstacle_margin_m;
    const double rr = config_.robot_radius_m;
    for (int tau = 1; tau <= h; ++tau) {
      const Vec2 p = pos(tau);
      const double q = q_pen_[static_cast<std::size_t>(tau - 1)];
      PenaltySum ped_sum, disc_sum, seg_sum;
      const double sw_ped = sw_ped_tau_[static_cast<std::size_t>(tau - 1)] /
                            (1.0 + std::max(q, 0.0) / config_.radius_weight_scale_m);
      for (int i = 0; i < num_peds_; ++i) {
        const Vec2 e = p - ped(i, tau);
        add_penalty(ped_sum, e, rr + ped_radius_[static_cast<std::size_t>(i)] + ped_q(q, i),
                    m_ped + ped_extra_[static_cast<std::size_t>(i)], sw_ped);
      }
      for (int i = 0; i < num_discs_; ++i) {
        const DiscObstacle& d = discs_[static_cast<std::size_t>(i)];
        add_penalty(disc_sum, p - d.center, rr + d.radius_m, m_obs, sw_obs_);
      }
      for (int i = 0; i < num_segments_; ++i) {
        const SegmentObstacle& s = segments_[static_cast<std::size_t>(i)];
        add_penalty(seg_sum, p - closest_on_segment(p, s.a, s.b), rr, m_obs, sw_obs_);
      }
      write_penalty(ped_sum, term_offset(MpcTerm::kPedestrians) + tau - 1, tau, r, jac, want_j);
      write_penalty(disc_sum, term_offset(MpcTerm::kDiscs) + tau - 1, tau, r, jac, want_j);
      write_penalty(seg_sum, term_offset(MpcTerm::kSegments) + tau - 1, tau, r, jac, want_j);
    }
    return r.allFinite() && (!want_j || jac.allFinite());
  }

  /// Worst soft violations of the last evaluate()d controls: max (margin_target - d)_+ over
  /// pedestrians and max (obstacle_margin - clearance)_+ over static obstacles, metres.
  void worst_violations(double* pedestrians_m, double* obstacles_m) const noexcept {
    double wp = 0.0, wo = 0.0;
    const double rr = config_.robot_radius_m;
    for (int tau = 1; tau <= horizon_; ++tau) {
      const Vec2 p = pos(tau);
      const double q = q_pen_[static_cast<std::size_t>(tau - 1)];
      for (int i = 0; i < num_peds_; ++i) {
        const double d = (p - ped(i, tau)).norm() -
                         (rr + ped_radius_[static_cast<std::size_t>(i)]) - ped_q(q, i);
        wp = std::max(wp, config_.margin_target_m() + ped_extra_[static_cast<std::size_t>(i)] - d);
      }
      for (int i = 0; i < num_discs_; ++i) {
        const DiscObstacle& dc = discs_[static_cast<std::size_t>(i)];
        wo = std::max(wo, config_.obstacle_margin_m - ((p - dc.center).norm() - rr - dc.radius_m));
      }
      for (int i = 0; i < num_segments_; ++i) {
        const SegmentObstacle& s = segments_[static_cast<std::size_t>(i)];
        wo = std::max(wo, config_.obstacle_margin_m - (distance_to_segment(p, s.a, s.b) - rr));
      }
    }
    *pedestrians_m = wp;
    *obstacles_m = wo;
  }

 private:
  struct PenaltySum {
    double sum_sq = 0.0;       // sum_j rho_j^2
    Vec2 grad = Vec2::Zero();  // sum_j rho_j d rho_j / dp
  };

  static std::size_t index(MpcTerm t) noexcept { return static_cast<std::size_t>(t); }

  /// rho = sqrt(w) s softplus((m - d)/s), d = ||e||_eps - offset; accumulates rho^2, rho rho'.
  /// Terms with z = (m - d)/s < kPenaltyCutoff are skipped: there softplus(z) < e^z < 2e-9, so
  /// rho^2 < 4e-18 w s^2, far below any other term, and the exp/log1p are saved for the many
  /// far-away pedestrians of a crowd.
  void add_penalty(PenaltySum& acc, const Vec2& e, double offset, double margin,
                   double sqrt_w) const noexcept {
    constexpr double kPenaltyCutoff = -20.0;
    const double s = config_.penalty_softness_m;
    const double n = std::sqrt(e.squaredNorm() + detail::kNormEpsilonM * detail::kNormEpsilonM);
    const double z = (margin - (n - offset)) / s;
    if (z < kPenaltyCutoff) return;
    // softplus and sigmoid from one exponential of -|z|.
    const double ez = std::exp(-std::abs(z));
    const double softplus = (z > 0.0 ? z : 0.0) + std::log1p(ez);
    const double sigmoid = z > 0.0 ? 1.0 / (1.0 + ez) : ez / (1.0 + ez);
    const double rho = sqrt_w * s * softplus;
    acc.sum_sq += rho * rho;
    acc.grad += rho * (-sqrt_w * sigmoid) * (e / n);
  }

  void write_penalty(const PenaltySum& acc, int row, int tau, Eigen::Map<Eigen::VectorXd>& r,
                     Eigen::Map<Eigen::MatrixXd>& jac, bool want_j) const noexcept {
    const double value = std::sqrt(acc.sum_sq);
    r[row] = value;
    if (want_j && value > 1e-150)
      jac.row(row) = (acc.grad / value).transpose() * pos_sens_.middleRows(pos_row(tau), 2);
  }

  static Vec2 closest_on_segment(const Vec2& p, const Vec2& a, const Vec2& b) noexcept {
    const Vec2 ab = b - a;
    const double len2 = ab.squaredNorm();
    double t = len2 > 0.0 ? (p - a).dot(ab) / len2 : 0.0;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    return a + t * ab;
  }

  Vec2 pos(int tau) const noexcept { return positions_[static_cast<std::size_t>(tau)]; }
  /// First row of dp_tau/dU in pos_sens_.
  static Eigen::Index pos_row(int tau) noexcept { return Eigen::Index{2} * tau; }
  Vec2& ped(int i, int tau) noexcept {
    return ped_pos_[static_cast<std::size_t>(i) * static_cast<std::size_t>(horizon_) +
                    static_cast<std::size_t>(tau - 1)];
  }
  const Vec2& ped(int i, int tau) const noexcept {
    return ped_pos_[static_cast<std::size_t>(i) * static_cast<std::size_t>(horizon_) +
                    static_cast<std::size_t>(tau - 1)];
  }
  double sat_residual(int c) const noexcept { return sat_(c); }
  const Eigen::MatrixXd& sat_jacobian() const noexcept { return sat_jac_; }

  /// Single-shooting roll-out of U from x0; with `want_j`, the sensitivities
  /// S_t = dx_t/dU (S_{t+1} = A_t S_t + B_t E_t) and dp_t/dU = (dP/dx) S_t.
  void roll_out(const double* u, bool want_j) const noexcept {
    using JetStep = ceres::Jet<double, kNx + kNu>;
    using JetPos = ceres::Jet<double, kNx>;
    const int h = horizon_;
    for (int i = 0; i < kNx; ++i) states_(i, 0) = x0_[static_cast<std::size_t>(i)];
    positions_[0] = dyn_.template position<double>(states_.col(0).data());
    if (want_j) {
      sens_.setZero();
      pos_sens_.setZero();
    }
    for (int t = 0; t < h; ++t) {
      const double* xt = states_.col(t).data();
      const double* ut = u + static_cast<std::ptrdiff_t>(kNu) * t;
      if (!want_j) {
        dyn_.template step<double>(xt, ut, states_.col(t + 1).data());
        if constexpr (has_applied_control_v<Dynamics>) {
          double ua[kNu];
          dyn_.template applied_control<double>(xt, ut, ua);
          for (int i = 0; i < kNu; ++i) sat_(kNu * t + i) = ut[i] - ua[i];
        }
      } else {
        JetStep xj[kNx], uj[kNu], xn[kNx];
        for (int i = 0; i < kNx; ++i) xj[i] = JetStep(xt[i], i);
        for (int i = 0; i < kNu; ++i) uj[i] = JetStep(ut[i], kNx + i);
        dyn_.template step<JetStep>(xj, uj, xn);
        const int cols = kNu * t;  // columns of S_t that can be non-zero
        if constexpr (has_applied_control_v<Dynamics>) {
          JetStep ua[kNu];
          dyn_.template applied_control<JetStep>(xj, uj, ua);
          for (int i = 0; i < kNu; ++i) {
            const int rrow = kNu * t + i;
            sat_(rrow) = ut[i] - ua[i].a;
            sat_jac_.row(rrow).setZero();
            for (int c = 0; c < cols; ++c) {
              double acc = 0.0;
              for (int k = 0; k < kNx; ++k) acc += ua[i].v[k] * sens_(k, c);
              sat_jac_(rrow, c) = -acc;
            }
            for (int k = 0; k < kNu; ++k) sat_jac_(rrow, cols + k) = -ua[i].v[kNx + k];
            sat_jac_(rrow, cols + i) += 1.0;
          }
        }
        for (int i = 0; i < kNx; ++i) {
          states_(i, t + 1) = xn[i].a;
          for (int c = 0; c < cols; ++c) {
            double acc = 0.0;
            for (int k = 0; k < kNx; ++k) acc += xn[i].v[k] * sens_(k, c);
            sens_next_(i, c) = acc;
          }
          for (int k = 0; k < kNu; ++k) sens_next_(i, cols + k) = xn[i].v[kNx + k];
        }
        sens_.swap(sens_next_);
        JetPos xp[kNx];
        for (int i = 0; i < kNx; ++i) xp[i] = JetPos(xn[i].a, i);
        const Eigen::Matrix<JetPos, 2, 1> pj = dyn_.template position<JetPos>(xp);
        for (int a = 0; a < 2; ++a) {
          for (int c = 0; c < cols + kNu; ++c) {
            double acc = 0.0;
            for (int k = 0; k < kNx; ++k) acc += pj[a].v[k] * sens_(k, c);
            pos_sens_(2 * (t + 1) + a, c) = acc;
          }
        }
      }
      positions_[static_cast<std::size_t>(t) + 1] =
          dyn_.template position<double>(states_.col(t + 1).data());
    }
  }

  Dynamics dyn_;
  SoftMpcConfig config_;
  int horizon_;
  int n_;
  int num_residuals_ = 0;
  std::array<int, kNumMpcTerms> offset_{};
  std::array<int, kNumMpcTerms> rows_{};
  double sw_goal_ = 0, sw_terminal_ = 0, sw_speed_ = 0, sw_effort_ = 0, sw_smooth_ = 0, sw_sat_ = 0,
         sw_ped_ = 0, sw_obs_ = 0;
  std::vector<double> sw_ped_tau_;  // sqrt of the pedestrian weight at each tau (discounted)

  // Problem data (set_problem).
  bool loaded_ = false;
  std::array<double, kNx> x0_{};
  std::array<double, kNu> u_prev_{};
  bool has_u_prev_ = false;
  std::vector<Vec2> reference_;
  double v_ref_ = 0.0;
  std::vector<double> q_pen_;
  std::vector<double> ped_extra_;  // closing-speed margin of each penalised pedestrian, metres
  int num_peds_ = 0, ignored_peds_ = 0, num_discs_ = 0, num_segments_ = 0, ignored_obstacles_ = 0;
  std::vector<int> ped_index_;
  std::vector<double> ped_dist_;
  std::vector<double> ped_radius_;
  std::vector<double> ped_scale_;  // Forecast::scale of each penalised pedestrian
  // Radius of penalised pedestrian i at a step whose capped threshold is q: q * sigma_i, capped
  // at q_cap_m again (a scale > 1 must not lift it above the cap); exactly q when sigma_i = 1.
  double ped_q(double q, int i) const noexcept {
    const double sigma = ped_scale_[static_cast<std::size_t>(i)];
    return sigma == 1.0 ? q : std::min(q * sigma, config_.q_cap_m);
  }
  std::vector<Vec2> ped_pos_;
  std::vector<DiscObstacle> discs_;
  std::vector<SegmentObstacle> segments_;

  // Evaluation workspace (mutable: evaluate() is logically const).
  mutable Eigen::MatrixXd states_;
  mutable std::vector<Vec2> positions_;
  mutable Eigen::MatrixXd sens_, sens_next_, pos_sens_;
  mutable Eigen::MatrixXd jacobian_;  // scratch target when no Jacobian is requested
  mutable Eigen::VectorXd sat_ = Eigen::VectorXd::Zero(n_);
  mutable Eigen::MatrixXd sat_jac_ = Eigen::MatrixXd::Zero(n_, n_);
};

namespace detail {

/// Bounded reparametrisation of kTiny: u = c + h sin(z) for coordinates with a finite box
/// [c - h, c + h], identity otherwise.
struct BoxMap {
  std::vector<double> center, half;
  std::vector<bool> bounded;
};

/// Result of one backend run.
struct BackendResult {
  MpcStatus status = MpcStatus::kFailed;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
};

template <class Objective>
class TinyBackendBase {
 public:
  virtual ~TinyBackendBase() = default;
  /// Optimises `u` (num_parameters, in/out) in place.
  virtual BackendResult run(const Objective& objective, const BoxMap& box, double* u,
                            const SoftMpcConfig& cfg,
                            std::chrono::steady_clock::time_point start) noexcept = 0;
};

/// TinySolver function over the reparametrised controls z, padded to P parameters (P >= nu H)
/// so that TinySolver's normal equations are fixed-size and never allocate.
///
/// Wall-time budget: TinySolver evaluates exactly one trial point per iteration (jacobian ==
/// nullptr). Once the deadline has passed, the trial evaluation returns a copy of the residuals
/// at the current iterate; TinySolver then sees a cost change of exactly zero, rejects the step
/// and stops with COST_CHANGE_TOO_SMALL, keeping the last accepted iterate. This checks the clock
/// once per iteration without restarting the solver (a restart would discard the
/// Levenberg-Marquardt damping).
template <class Objective, int P>
struct TinyFunction {
  using Scalar = double;
  // The names below are ceres::TinySolver's interface.
  // NOLINTBEGIN(readability-identifier-naming)
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = P };
  int NumResiduals() const { return objective->num_residuals(); }
  int NumParameters() const { return P; }
  // NOLINTEND(readability-identifier-naming)
  bool operator()(const double* z, double* residuals, double* jacobian) const {
    const int n = objective->num_parameters();
    const int nr = objective->num_residuals();
    // The first trial step of a solve is always evaluated, whatever the budget: a budget
    // shorter than one iteration then costs one iteration per cycle instead of freezing the
    // warm start (with a warm start, the iterations of successive cycles add up).
    if (jacobian == nullptr && *trials > 0 && deadline_passed()) {
      std::copy(last_residuals, last_residuals + nr, residuals);
      *budget_hit = true;
      return true;
    }
    if (jacobian == nullptr) ++*trials;
    for (int i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      u[i] = box->bounded[k] ? box->center[k] + box->half[k] * std::sin(z[i]) : z[i];
    }
    const bool ok = objective->evaluate(u, residuals, jacobian);
    if (jacobian != nullptr) {
      std::copy(residuals, residuals + nr, last_residuals);
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, P>> jac(jacobian, nr, P);
      for (int i = 0; i < n; ++i) {
        const std::size_t k = static_cast<std::size_t>(i);
        if (box->bounded[k]) jac.col(i) *= box->half[k] * std::cos(z[i]);
      }
      for (int i = n; i < P; ++i) jac.col(i).setZero();
    }
    return ok;
  }
  bool deadline_passed() const {
    if (!std::isfinite(budget_s)) return false;
    const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - start;
    return dt.count() >= budget_s;
  }
  const Objective* objective = nullptr;
  const BoxMap* box = nullptr;
  double* u = nullptr;               // scratch, num_parameters values
  double* last_residuals = nullptr;  // residuals at the current iterate, num_residuals values
  bool* budget_hit = nullptr;
  int* trials = nullptr;  // trial (residual-only) evaluations of this solve
  std::chrono::steady_clock::time_point start;
  double budget_s = std::numeric_limits<double>::infinity();
};

template <class Objective, int P>
class TinyBackend final : public TinyBackendBase<Objective> {
 public:
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  TinyBackend(int n, int num_residuals)
      : n_(n),
        scratch_(static_cast<std::size_t>(n), 0.0),
        last_residuals_(static_cast<std::size_t>(num_residuals), 0.0) {
    z_.setZero();
  }

  BackendResult run(const Objective& objective, const BoxMap& box, double* u,
                    const SoftMpcConfig& cfg,
                    std::chrono::steady_clock::time_point start) noexcept override {
    using Solver = ceres::TinySolver<TinyFunction<Objective, P>>;
    bool budget_hit = false;
    int trials = 0;
    TinyFunction<Objective, P> fn;
    fn.trials = &trials;
    fn.objective = &objective;
    fn.box = &box;
    fn.u = scratch_.data();
    fn.last_residuals = last_residuals_.data();
    fn.budget_hit = &budget_hit;
    fn.start = start;
    fn.budget_s = cfg.time_budget_s;
    // Start strictly inside the box: at sin(z) = +-1 the derivative vanishes.
    constexpr double kInside = 0.999;
    z_.setZero();
    for (int i = 0; i < n_; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      z_[i] = box.bounded[k]
                  ? std::asin(std::clamp((u[i] - box.center[k]) / box.half[k], -kInside, kInside))
                  : u[i];
    }
    solver_.options.gradient_tolerance = cfg.gradient_tolerance;
    solver_.options.parameter_tolerance = cfg.parameter_tolerance;
    // TinySolver's function tolerance is absolute: scale the relative one by the cost at the
    // initial guess; > 0 so that the deadline mechanism (cost change exactly 0) terminates.
    objective.evaluate(u, last_residuals_.data(), nullptr);
    double cost0 = 0.0;
    for (const double r : last_residuals_) cost0 += 0.5 * r * r;
    solver_.options.function_tolerance =
        std::isfinite(cost0) ? std::max(cfg.function_tolerance * cost0, 1e-300) : 1e-300;
    solver_.options.cost_threshold = 0.0;
    solver_.options.max_num_iterations = cfg.max_iterations + 1;  // TinySolver takes max - 1
    const typename Solver::Summary& s = solver_.Solve(fn, &z_);
    BackendResult result;
    result.initial_cost = s.initial_cost;
    result.final_cost = s.final_cost;
    const bool hit_max = s.status == Solver::HIT_MAX_ITERATIONS;
    result.iterations = hit_max ? cfg.max_iterations : std::max(0, s.iterations);
    if (!std::isfinite(s.final_cost)) {
      result.status = MpcStatus::kFailed;
    } else if (budget_hit) {
      result.status = MpcStatus::kTimeBudget;
    } else {
      result.status = hit_max ? MpcStatus::kIterationLimit : MpcStatus::kConverged;
    }
    for (int i = 0; i < n_; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      u[i] = box.bounded[k] ? box.center[k] + box.half[k] * std::sin(z_[i]) : z_[i];
    }
    return result;
  }

 private:
  int n_;
  std::vector<double> scratch_;
  std::vector<double> last_residuals_;
  Eigen::Matrix<double, P, 1> z_;
  ceres::TinySolver<TinyFunction<Objective, P>> solver_;
};

template <class Objective, int kNu>
std::unique_ptr<TinyBackendBase<Objective>> make_tiny_backend(int horizon, int num_residuals) {
  const int n = kNu * horizon, m = num_residuals;
  if (horizon <= 4) return std::make_unique<TinyBackend<Objective, kNu * 4>>(n, m);
  if (horizon <= 8) return std::make_unique<TinyBackend<Objective, kNu * 8>>(n, m);
  if (horizon <= 12) return std::make_unique<TinyBackend<Objective, kNu * 12>>(n, m);
  if (horizon <= 16) return std::make_unique<TinyBackend<Objective, kNu * 16>>(n, m);
  if (horizon <= 24) return std::make_unique<TinyBackend<Objective, kNu * 24>>(n, m);
  return std::make_unique<TinyBackend<Objective, kNu * 32>>(n, m);
}

/// The whole objective as one Ceres residual block over one parameter block U (nu H values).
template <class Objective>
class ObjectiveCostFunction final : public ceres::CostFunction {
 public:
  explicit ObjectiveCostFunction(const Objective* objective)
      : objective_(objective),
        jac_(static_cast<std::size_t>(objective->num_residuals()) *
                 static_cast<std::size_t>(objective->num_parameters()),
             0.0) {
    set_num_residuals(objective->num_residuals());
    mutable_parameter_block_sizes()->push_back(objective->num_parameters());
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (jacobians == nullptr || jacobians[0] == nullptr)
      return objective_->evaluate(parameters[0], residuals, nullptr);
    const bool ok = objective_->evaluate(parameters[0], residuals, jac_.data());
    const int nr = objective_->num_residuals(), np = objective_->num_parameters();
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        jacobians[0], nr, np) = Eigen::Map<const Eigen::MatrixXd>(jac_.data(), nr, np);
    return ok;
  }

 private:
  const Objective* objective_;
  mutable std::vector<double> jac_;
};

/// kProblem: a ceres::Problem built once (one residual block, native bounds) and reused.
template <class Objective>
class ProblemBackend {
 public:
  ProblemBackend(const Objective* objective, const double* lower, const double* upper)
      : params_(static_cast<std::size_t>(objective->num_parameters()), 0.0) {
    problem_.AddResidualBlock(new ObjectiveCostFunction<Objective>(objective), nullptr,
                              params_.data());
    for (int i = 0; i < objective->num_parameters(); ++i) {
      if (std::isfinite(lower[i])) problem_.SetParameterLowerBound(params_.data(), i, lower[i]);
      if (std::isfinite(upper[i])) problem_.SetParameterUpperBound(params_.data(), i, upper[i]);
    }
    options_.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    options_.logging_type = ceres::SILENT;
    options_.minimizer_progress_to_stdout = false;
    options_.num_threads = 1;
  }

  BackendResult run(double* u, const SoftMpcConfig& cfg,
                    std::chrono::steady_clock::time_point start) noexcept {
    BackendResult result;
    std::copy(u, u + params_.size(), params_.begin());
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    options_.max_num_iterations = cfg.max_iterations;
    options_.max_solver_time_in_seconds = std::isfinite(cfg.time_budget_s)
                                              ? std::max(1e-9, cfg.time_budget_s - elapsed.count())
                                              : 1e9;
    options_.function_tolerance = cfg.function_tolerance;
    options_.gradient_tolerance = cfg.gradient_tolerance;
    options_.parameter_tolerance = cfg.parameter_tolerance;
    try {
      ceres::Solve(options_, &problem_, &summary_);
    } catch (...) {  // allocation failure inside Ceres: report, never propagate
      result.status = MpcStatus::kFailed;
      return result;
    }
    result.iterations = summary_.num_successful_steps + summary_.num_unsuccessful_steps;
    result.initial_cost = summary_.initial_cost;
    result.final_cost = summary_.final_cost;
    switch (summary_.termination_type) {
      case ceres::CONVERGENCE:
      case ceres::USER_SUCCESS:
        result.status = MpcStatus::kConverged;
        break;
      case ceres::NO_CONVERGENCE:
        result.status = result.iterations >= cfg.max_iterations ? MpcStatus::kIterationLimit
                                                                : MpcStatus::kTimeBudget;
        break;
      default:
        result.status = MpcStatus::kFailed;
        break;
    }
    if (result.status != MpcStatus::kFailed) std::copy(params_.begin(), params_.end(), u);
    return result;
  }

 private:
  std::vector<double> params_;
  ceres::Problem problem_;
  ceres::Solver::Options options_;
  ceres::Solver::Summary summary_;
};

}  // namespace detail

/// Soft MPC over a user dynamics model (see models/dynamics.hpp). Construct once; call solve()
/// every cycle. With MpcBackend::kTiny a solve performs no heap allocation.
template <class Dynamics>
class SoftMpc {
 public:
  static constexpr int kNx = Dynamics::kStateSize;
  static constexpr int kNu = Dynamics::kControlSize;
  using Objective = SoftMpcObjective<Dynamics>;

  /// Allocates everything (configuration time). @throws ConfigError if `config` is invalid.
  SoftMpc(const Dynamics& dyn, const SoftMpcConfig& config)
      : objective_(dyn, config), horizon_(config.horizon), n_(kNu * config.horizon) {
    lower_.assign(static_cast<std::size_t>(n_), 0.0);
    upper_.assign(static_cast<std::size_t>(n_), 0.0);
    box_.center.assign(static_cast<std::size_t>(n_), 0.0);
    box_.half.assign(static_cast<std::size_t>(n_), 0.0);
    box_.bounded.assign(static_cast<std::size_t>(n_), false);
    for (int c = 0; c < n_; ++c) {
      const std::size_t k = static_cast<std::size_t>(c);
      lower_[k] = dyn.control_lower(c % kNu);
      upper_[k] = dyn.control_upper(c % kNu);
      detail::require(!(lower_[k] > upper_[k]), "SoftMpc::dynamics",
                      "control_lower(i) must be <= control_upper(i)");
      box_.bounded[k] =
          std::isfinite(lower_[k]) && std::isfinite(upper_[k]) && upper_[k] > lower_[k];
      box_.center[k] = box_.bounded[k] ? 0.5 * (lower_[k] + upper_[k]) : 0.0;
      box_.half[k] = box_.bounded[k] ? 0.5 * (upper_[k] - lower_[k]) : 0.0;
    }
    u_.assign(static_cast<std::size_t>(n_), 0.0);
    warm_.assign(static_cast<std::size_t>(n_), 0.0);
    if (config.lattice_levels > 0) {
      lattice_two_phase_ = config.lattice_split_steps > 0 && config.lattice_split_steps < horizon_;
      lattice_count_ = 1;
      for (int i = 0; i < (lattice_two_phase_ ? 2 : 1) * kNu; ++i) {
        lattice_count_ *= config.lattice_levels;
        detail::require(lattice_count_ <= kMaxLatticeGuesses, "SoftMpcConfig::lattice_levels",
                        "gives more than 4096 lattice guesses (levels^(nu x phases))");
      }
      lattice_u_.assign(static_cast<std::size_t>(n_), 0.0);
      lattice_best_.assign(static_cast<std::size_t>(n_), 0.0);
    }
    rollout_.resize(horizon_, kNx, kNu);
    if (config.backend == MpcBackend::kTiny) {
      tiny_ = detail::make_tiny_backend<Objective, kNu>(horizon_, objective_.num_residuals());
    } else {
      problem_ = std::make_unique<detail::ProblemBackend<Objective>>(&objective_, lower_.data(),
                                                                     upper_.data());
    }
  }

  SoftMpc(const SoftMpc&) = delete;  // the Ceres problem points into this object
  SoftMpc& operator=(const SoftMpc&) = delete;

  /// Solves with u_{-1} = the first control of the last usable solution (none after reset()).
  const MpcReport& solve(const double* x0, const MpcReference& ref, const Forecast& forecast,
                         const double* q_eff, const StaticObstacles& obstacles) noexcept {
    return solve(x0, ref, forecast, q_eff, obstacles, has_last_ ? last_.data() : nullptr);
  }

  /// One solve of the soft MPC (Algorithm 1 line 5) from state `x0` (nx values) with forecast
  /// Y_hat (horizon >= H), thresholds q_eff (H values, q_eff[tau-1] = q_{k+1}^{tau,eff}, metres;
  /// +inf allowed), static obstacles and the previously applied command `u_prev` (nu values, or
  /// nullptr). Afterwards rollout() is Rollout(x0, U*) when report().usable. Never throws.
  const MpcReport& solve(const double* x0, const MpcReference& ref, const Forecast& forecast,
                         const double* q_eff, const StaticObstacles& obstacles,
                         const double* u_prev) noexcept {
    return solve_impl(x0, ref, forecast, q_eff, obstacles, u_prev, nullptr);
  }

  /// As solve(), from the initial guess `u_init` (nu H controls, control t at index nu t,
  /// clamped into the box) instead of the warm start: a restart from another homotopy, e.g. a
  /// contingency roll-out that passes a pedestrian on the other side. The solution becomes the
  /// warm start of the next solve, as with solve().
  const MpcReport& solve_from(const double* x0, const MpcReference& ref, const Forecast& forecast,
                              const double* q_eff, const StaticObstacles& obstacles,
                              const double* u_prev, const double* u_init) noexcept {
    return solve_impl(x0, ref, forecast, q_eff, obstacles, u_prev, u_init);
  }

 private:
  const MpcReport& solve_impl(const double* x0, const MpcReference& ref, const Forecast& forecast,
                              const double* q_eff, const StaticObstacles& obstacles,
                              const double* u_prev, const double* u_init) noexcept {
    const auto start = std::chrono::steady_clock::now();
    report_ = MpcReport{};
    const MpcStatus input = objective_.set_problem(x0, ref, forecast, q_eff, obstacles, u_prev);
    report_.pedestrians_considered = objective_.pedestrians_considered();
    report_.pedestrians_ignored = objective_.pedestrians_ignored();
    report_.obstacles_ignored = objective_.obstacles_ignored();
    if (input != MpcStatus::kConverged) {
      report_.status = input;
      report_.usable = false;
      report_.solve_time_s = seconds_since(start);
      return report_;
    }
    // Initial guess: previous solution shifted by one step (last control repeated), else u_prev
    // repeated, else the centre of the box; always clamped into the box.
    report_.warm_started = has_warm_ && u_init == nullptr;
    for (int t = 0; t < horizon_; ++t) {
      for (int i = 0; i < kNu; ++i) {
        const std::size_t k = detail::flat_index(kNu, t, i);
        double v;
        if (u_init != nullptr && std::isfinite(u_init[k])) {
          v = u_init[k];
        } else if (has_warm_) {
          v = warm_[detail::flat_index(kNu, std::min(t + 1, horizon_ - 1), i)];
        } else if (u_prev != nullptr) {
          v = u_prev[i];
        } else {
          v = box_.bounded[k] ? box_.center[k] : 0.0;
        }
        u_[k] = std::clamp(v, std::isfinite(lower_[k]) ? lower_[k] : -1e300,
                           std::isfinite(upper_[k]) ? upper_[k] : 1e300);
      }
    }
    if (forced_failure_) {
      report_.status = MpcStatus::kFailed;
      report_.usable = false;
      has_warm_ = false;
      report_.solve_time_s = seconds_since(start);
      return report_;
    }
    // Lattice: start from the lattice sequence of lowest cost when it is below the cost of the
    // warm start (one Levenberg-Marquardt run either way).
    if (lattice_count_ > 0 && u_init == nullptr) {
      if (best_lattice_guess() < cost_at(u_.data())) {
        std::copy(lattice_best_.begin(), lattice_best_.end(), u_.begin());
        report_.lattice_selected = true;
        report_.warm_started = false;
      }
    }
    const detail::BackendResult res =
        tiny_ ? tiny_->run(objective_, box_, u_.data(), objective_.config(), start)
              : problem_->run(u_.data(), objective_.config(), start);
    report_.status = res.status;
    report_.iterations = res.iterations;
    report_.initial_cost = res.initial_cost;
    report_.final_cost = res.final_cost;
    bool finite = res.status != MpcStatus::kFailed;
    for (int c = 0; c < n_ && finite; ++c) finite = std::isfinite(u_[static_cast<std::size_t>(c)]);
    if (finite) {
      finite = coconav::rollout(objective_.dynamics(), objective_.x0(), u_.data(), rollout_) &&
               rollout_.all_finite();
    }
    if (finite) {
      // Re-evaluate at U* for the violations (positions identical to rollout_).
      objective_.evaluate(u_.data(), residual_scratch(), nullptr);
      objective_.worst_violations(&report_.worst_soft_violation_m,
                                  &report_.worst_obstacle_violation_m);
      std::copy(u_.begin(), u_.end(), warm_.begin());
      std::copy(u_.begin(), u_.begin() + kNu, last_.begin());
      has_warm_ = has_last_ = true;
    } else {
      if (report_.status != MpcStatus::kFailed) report_.status = MpcStatus::kFailed;
      has_warm_ = false;
    }
    report_.usable = finite;
    report_.solve_time_s = seconds_since(start);
    return report_;
  }

 public:
  /// Z_nom = Rollout(x0, U*) of the last solve; meaningful only when report().usable.
  const Rollout& rollout() const noexcept { return rollout_; }
  const MpcReport& report() const noexcept { return report_; }
  const SoftMpcConfig& config() const noexcept { return objective_.config(); }
  /// Radius of the pedestrian penalty at step tau in the last solve (see the objective's).
  double penalty_radius(int tau) const noexcept { return objective_.penalty_radius(tau); }
  const Objective& objective() const noexcept { return objective_; }

  /// Forgets the warm start and the stored previous command (new episode).
  void reset() noexcept {
    has_warm_ = false;
    has_last_ = false;
  }

  /// Replaces the cost weights between solves (e.g. the quasi-hard ablation).
  /// @throws ConfigError if a weight is negative or non-finite.
  void set_weights(const MpcWeights& weights) { objective_.set_weights(weights); }
  const MpcWeights& weights() const noexcept { return objective_.weights(); }

  /// Test hook: while enabled, every solve() that passes the input checks returns
  /// status kFailed, usable = false, without running the solver, and discards the warm start,
  /// exactly as a real solver failure would. Lets a composition test its failure path.
  void force_failure_for_testing(bool enabled) noexcept { forced_failure_ = enabled; }

 private:
  static constexpr long kMaxLatticeGuesses = 4096;

  /// 1/2 ||r(u)||^2 of the loaded problem, +inf when a residual is not finite.
  double cost_at(const double* u) noexcept {
    double* r = residual_scratch();
    if (!objective_.evaluate(u, r, nullptr)) return std::numeric_limits<double>::infinity();
    double cost = 0.0;
    for (int i = 0; i < objective_.num_residuals(); ++i) cost += 0.5 * r[i] * r[i];
    return cost;
  }

  /// Evaluates the objective on every lattice sequence, leaves the one of lowest cost in
  /// lattice_best_ and returns its cost (+inf when none is finite).
  double best_lattice_guess() noexcept {
    const int levels = objective_.config().lattice_levels;
    const int split = objective_.config().lattice_split_steps;
    double best = std::numeric_limits<double>::infinity();
    for (long g = 0; g < lattice_count_; ++g) {
      long code = g;
      std::array<double, static_cast<std::size_t>(2) * kNu> cmd{};
      for (int d = 0; d < (lattice_two_phase_ ? 2 : 1) * kNu; ++d) {
        const int level = static_cast<int>(code % levels);
        code /= levels;
        const std::size_t k = static_cast<std::size_t>(d % kNu);
        cmd[static_cast<std::size_t>(d)] =
            box_.bounded[k]
                ? lower_[k] + (upper_[k] - lower_[k]) * level / static_cast<double>(levels - 1)
                : 0.0;
      }
      for (int t = 0; t < horizon_; ++t) {
        const int phase = lattice_two_phase_ && t >= split ? 1 : 0;
        for (int i = 0; i < kNu; ++i) {
          lattice_u_[detail::flat_index(kNu, t, i)] = cmd[detail::flat_index(kNu, phase, i)];
        }
      }
      const double cost = cost_at(lattice_u_.data());
      if (cost < best) {
        best = cost;
        std::copy(lattice_u_.begin(), lattice_u_.end(), lattice_best_.begin());
      }
    }
    return best;
  }

  static double seconds_since(std::chrono::steady_clock::time_point t0) noexcept {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  double* residual_scratch() noexcept {
    residuals_.resize(static_cast<std::size_t>(objective_.num_residuals()));  // no-op after 1st
    return residuals_.data();
  }

  Objective objective_;
  int horizon_;
  int n_;
  std::vector<double> lower_, upper_;
  detail::BoxMap box_;
  std::vector<double> u_, warm_;
  long lattice_count_ = 0;                        // lattice guesses per solve (0: off)
  bool lattice_two_phase_ = false;                // lattice sequences switch command once
  std::vector<double> lattice_u_, lattice_best_;  // candidate and best lattice sequence
  std::vector<double> residuals_ =
      std::vector<double>(static_cast<std::size_t>(objective_.num_residuals()));
  std::array<double, kNu> last_{};
  bool has_warm_ = false;
  bool has_last_ = false;
  bool forced_failure_ = false;
  Rollout rollout_;
  MpcReport report_;
  std::unique_ptr<detail::TinyBackendBase<Objective>> tiny_;
  std::unique_ptr<detail::ProblemBackend<Objective>> problem_;
};

}  // namespace coconav
