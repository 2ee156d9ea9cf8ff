// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Finite library of dynamically admissible contingency roll-outs Z_k^lib and the braking
/// roll-out Z_k^br, with the selection rule of paper Eq. "compact_fallback_short".
///
/// Every candidate is generated from the current state x_k by the user's own `Dynamics::step()`
/// with commands clamped to the box U = [control_lower, control_upper], so it is admissible by
/// construction: whatever limits the model enforces inside step() hold along every candidate.
/// Which commands a candidate uses is decided by the customization point `ContingencyPolicy`.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "coconav/certify/certifier.hpp"
#include "coconav/core/error.hpp"
#include "coconav/core/types.hpp"
#include "coconav/models/dynamics.hpp"

namespace coconav {

/// The manoeuvres of the library (paper Sec. IV, "hold, slow, and straight/turning brake"),
/// and the evasive ones (ContingencyConfig::include_evasive) that move the robot out of a path.
enum class ContingencyKind {
  kHold,            ///< repeat the previous command u_{k-1}
  kSlow,            ///< previous command scaled by a factor in (0, 1)
  kStraightBrake,   ///< stop without turning
  kTurnLeftBrake,   ///< stop while turning left (positive yaw rate)
  kTurnRightBrake,  ///< stop while turning right
  kKeepTurnLeft,    ///< evasive: keep the previous speed, turn left
  kKeepTurnRight,   ///< evasive: keep the previous speed, turn right
  kSideStepLeft,    ///< evasive: at speed, turn left then back to the heading (lateral shift)
  kSideStepRight,   ///< evasive: the mirror image
  kBackOff,         ///< evasive: reverse at the lowest admissible speed (models with v_min < 0)
  kBrake,           ///< the braking roll-out Z_br (repeated `Dynamics::stop_control`)
  kNone             ///< not a library roll-out (the nominal one); used in filter reports
};

/// Human-readable name of a ContingencyKind.
inline const char* to_string(ContingencyKind k) noexcept {
  switch (k) {
    case ContingencyKind::kHold:
      return "hold";
    case ContingencyKind::kSlow:
      return "slow";
    case ContingencyKind::kStraightBrake:
      return "straight_brake";
    case ContingencyKind::kTurnLeftBrake:
      return "turn_left_brake";
    case ContingencyKind::kTurnRightBrake:
      return "turn_right_brake";
    case ContingencyKind::kKeepTurnLeft:
      return "keep_turn_left";
    case ContingencyKind::kKeepTurnRight:
      return "keep_turn_right";
    case ContingencyKind::kSideStepLeft:
      return "side_step_left";
    case ContingencyKind::kSideStepRight:
      return "side_step_right";
    case ContingencyKind::kBackOff:
      return "back_off";
    case ContingencyKind::kBrake:
      return "brake";
    case ContingencyKind::kNone:
      return "none";
  }
  return "unknown";
}

/// What a candidate asks of the policy.
struct ContingencyRequest {
  ContingencyKind kind = ContingencyKind::kHold;
  double scale = 1.0;            ///< kSlow: speed factor in (0, 1); 1 otherwise
  double turn_rate_radps = 0.0;  ///< turning brakes and evasive turns: signed yaw rate (+ left)
  double speed_mps = 0.0;        ///< side-steps: the least speed of the manoeuvre, m/s
  int turn_steps = 0;            ///< side-steps: steps of each of the two turning phases
};

namespace detail {

template <class D, class = void>
struct IsVelocityCommandModel : std::false_type {};

// A model declares control = (linear speed, yaw rate) by naming the indices kVCmd, kOmegaCmd.
template <class D>
struct IsVelocityCommandModel<D, std::void_t<decltype(D::kVCmd), decltype(D::kOmegaCmd)>>
    : std::bool_constant<std::is_convertible_v<decltype(D::kVCmd), int> &&
                         std::is_convertible_v<decltype(D::kOmegaCmd), int>> {};

}  // namespace detail

/// True when `D` names its control indices `kVCmd` and `kOmegaCmd` (velocity-command models
/// such as Unicycle): the default ContingencyPolicy then offers every manoeuvre.
template <class D>
inline constexpr bool is_velocity_command_model_v = detail::IsVelocityCommandModel<D>::value;

/// Customization point: the command of candidate `req` at step t of its roll-out.
///
/// `command()` is called for t = 0..H-1 with x = x_{k+t|k} of the candidate being built,
/// x0 = x_k, and u_prev = the previously executed command (nullptr when there is none). It
/// writes D::kControlSize values into `u` and returns true, or returns false when the model
/// cannot express the manoeuvre (the candidate is then absent from the library). The library
/// clamps `u` to [control_lower, control_upper] afterwards, so a policy cannot break
/// admissibility. Must not throw or allocate.
///
/// The primary template serves every model: kHold repeats u_prev (any model). For
/// velocity-command models (`is_velocity_command_model_v<D>`, e.g. Unicycle):
///   kSlow:          (s v_prev, s omega_prev): the same path curvature at a fraction s of the speed
///   kStraightBrake: stop_control(x) with omega_cmd = 0
///   kTurn*Brake:    stop_control(x) with omega_cmd = +-turn_rate
///   kKeepTurn*:     (v_prev, +-turn_rate)
///   kSideStep*:     (max(v_prev, speed), +-turn_rate) for turn_steps steps, then the opposite
///                   turn for turn_steps steps, then straight: a lateral shift at speed
///   kBackOff:       (control_lower(v), 0) when control_lower(v) < 0 (reversing), else absent
/// Other models get only kHold (and Z_br, which needs no policy). To offer more, specialize:
///
/// ```cpp
/// template <> struct coconav::ContingencyPolicy<MyDoubleIntegrator> {
///   static bool command(const MyDoubleIntegrator& d, const coconav::ContingencyRequest& req,
///                       const double* x0, const double* u_prev, const double* x, int t,
///                       double* u) noexcept {
///     // e.g. kSlow: accelerate towards s * v0 along the current velocity; kStraightBrake:
///     // d.stop_control(x, u); return false for manoeuvres the model cannot express.
///   }
/// };
/// ```
template <class D, class = void>
struct ContingencyPolicy {
  static bool command(const D& dyn, const ContingencyRequest& req, const double* /*x0*/,
                      const double* u_prev, const double* x, int t, double* u) noexcept {
    constexpr int nu = D::kControlSize;
    if (req.kind == ContingencyKind::kHold) {
      if (u_prev == nullptr) return false;
      for (int i = 0; i < nu; ++i) u[i] = u_prev[i];
      return true;
    }
    if constexpr (is_velocity_command_model_v<D>) {
      constexpr int iv = static_cast<int>(D::kVCmd);
      constexpr int iw = static_cast<int>(D::kOmegaCmd);
      switch (req.kind) {
        case ContingencyKind::kSlow:
          if (u_prev == nullptr) return false;
          for (int i = 0; i < nu; ++i) u[i] = u_prev[i];
          u[iv] = req.scale * u_prev[iv];
          u[iw] = req.scale * u_prev[iw];
          return true;
        case ContingencyKind::kStraightBrake:
        case ContingencyKind::kTurnLeftBrake:
        case ContingencyKind::kTurnRightBrake:
          dyn.stop_control(x, u);
          u[iw] = req.turn_rate_radps;
          return true;
        case ContingencyKind::kKeepTurnLeft:
        case ContingencyKind::kKeepTurnRight:
          if (u_prev == nullptr) return false;
          for (int i = 0; i < nu; ++i) u[i] = u_prev[i];
          u[iw] = req.turn_rate_radps;
          return true;
        case ContingencyKind::kSideStepLeft:
        case ContingencyKind::kSideStepRight: {
          const double v_prev = u_prev != nullptr ? u_prev[iv] : 0.0;
          for (int i = 0; i < nu; ++i) u[i] = u_prev != nullptr ? u_prev[i] : 0.0;
          u[iv] = v_prev > req.speed_mps ? v_prev : req.speed_mps;
          u[iw] = t < req.turn_steps       ? req.turn_rate_radps
                  : t < 2 * req.turn_steps ? -req.turn_rate_radps
                                           : 0.0;
          return true;
        }
        case ContingencyKind::kBackOff:
          if (!(dyn.control_lower(iv) < 0.0)) return false;
          for (int i = 0; i < nu; ++i) u[i] = u_prev != nullptr ? u_prev[i] : 0.0;
          u[iv] = dyn.control_lower(iv);
          u[iw] = 0.0;
          return true;
        default:
          return false;
      }
    } else {
      (void)dyn;
      (void)x;
      (void)t;
      return false;
    }
  }
};

/// Library composition and the secondary cost J_sec.
///
/// J_sec(Z) = -w_speed * vbar(Z) + w_smooth * S(Z) - w_progress * G(Z), where
///   vbar(Z) = (1 / (H dt)) sum_{t=1..H} ||p_t - p_{t-1}||        mean path speed, m/s
///   S(Z)    = (1 / H) sum_{t=0..H-1} sum_i ((u_{t,i} - u_{t-1,i}) / range_i)^2
///   G(Z)    = ||p_0 - g|| - ||p_H - g||      progress towards the target g (set_target), m
/// with u_{-1} = u_prev (the term is dropped when there is no previous command) and range_i =
/// control_upper(i) - control_lower(i) (1 when that is not finite and positive). J_sec is in
/// metres, like the margin it is traded against in argmax [m_k(Z) - J_sec(Z)].
struct ContingencyConfig {
  std::vector<double> slow_scales = {0.75, 0.5, 0.25};  ///< kSlow factors, each in (0, 1)
  double turn_rate_radps = 0.5;                         ///< |yaw rate| of the turning brakes
  double w_speed = 0.3;   ///< seconds: metres of margin worth one m/s of mean speed
  double w_smooth = 0.1;  ///< metres per unit of normalized squared command change
  /// Metres of margin worth one metre of progress towards the target (set_target; in the
  /// planner the relaxed planner's reference goal, i.e. the route guidance waypoint), >= 0.
  /// 0 (default here): the paper's J_sec. With it, a library member that keeps approaching the
  /// goal outranks one that runs along with a crowd (docs/results.md, "Goal progress in the
  /// contingency ranking"). 1 in PlannerConfig's defaults (the `coconav` composition).
  double w_progress = 0.0;
  bool include_hold = true;
  bool include_straight_brake = true;
  bool include_turning_brakes = true;
  /// Adds the evasive members (keep speed and turn, side-steps, back off), after the paper's
  /// members in the library order. Off by default here (the paper's library); on in
  /// PlannerConfig's defaults (the `coconav` composition, docs/guarantees.md).
  bool include_evasive = false;
  double evasive_turn_rate_radps = 0.8;  ///< |yaw rate| of the evasive turns, rad/s, >= 0
  double side_step_speed_mps = 0.5;      ///< least speed of a side-step, m/s, >= 0
  int side_step_turn_steps = 3;          ///< steps of each turning phase of a side-step, >= 1

  /// @throws ConfigError naming the field.
  void validate() const {
    for (const double s : slow_scales) {
      detail::require(std::isfinite(s) && s > 0.0 && s < 1.0, "ContingencyConfig::slow_scales",
                      "every scale must be in (0, 1)");
    }
    detail::require(std::isfinite(turn_rate_radps) && turn_rate_radps >= 0.0,
                    "ContingencyConfig::turn_rate_radps", "must be finite and >= 0");
    detail::require(std::isfinite(w_speed) && w_speed >= 0.0, "ContingencyConfig::w_speed",
                    "must be finite and >= 0");
    detail::require(std::isfinite(w_smooth) && w_smooth >= 0.0, "ContingencyConfig::w_smooth",
                    "must be finite and >= 0");
    detail::require(std::isfinite(w_progress) && w_progress >= 0.0, "ContingencyConfig::w_progress",
                    "must be finite and >= 0");
    detail::require(std::isfinite(evasive_turn_rate_radps) && evasive_turn_rate_radps >= 0.0,
                    "ContingencyConfig::evasive_turn_rate_radps", "must be finite and >= 0");
    detail::require(std::isfinite(side_step_speed_mps) && side_step_speed_mps >= 0.0,
                    "ContingencyConfig::side_step_speed_mps", "must be finite and >= 0");
    detail::require(side_step_turn_steps >= 1, "ContingencyConfig::side_step_turn_steps",
                    "must be >= 1");
  }
};

/// The library Z_k^lib and Z_k^br for one planning step, regenerated from each new state.
///
/// Storage for every candidate is allocated in the constructor; `generate()` never allocates.
/// Candidates are stored in a fixed order (hold, slow in config order, straight brake, left
/// brake, right brake), skipping those the policy cannot express; that order is the tie-break
/// of the selection rule.
template <class Dynamics>
class ContingencyLibrary {
  static_assert(is_dynamics_v<Dynamics>, "Dynamics must satisfy models/dynamics.hpp");

 public:
  static constexpr int kNx = Dynamics::kStateSize;
  static constexpr int kNu = Dynamics::kControlSize;

  /// @throws ConfigError on an invalid config or `horizon < 1` ("ContingencyLibrary::horizon").
  ContingencyLibrary(const Dynamics& dyn, const ContingencyConfig& config, int horizon)
      : dyn_(dyn), config_(config), horizon_(horizon) {
    config_.validate();
    detail::require(horizon >= 1, "ContingencyLibrary::horizon", "must be at least 1");
    if (config_.include_hold) requests_.push_back({ContingencyKind::kHold, 1.0, 0.0});
    for (const double s : config_.slow_scales)
      requests_.push_back({ContingencyKind::kSlow, s, 0.0});
    if (config_.include_straight_brake)
      requests_.push_back({ContingencyKind::kStraightBrake, 1.0, 0.0});
    if (config_.include_turning_brakes) {
      requests_.push_back({ContingencyKind::kTurnLeftBrake, 1.0, config_.turn_rate_radps});
      requests_.push_back({ContingencyKind::kTurnRightBrake, 1.0, -config_.turn_rate_radps});
    }
    {
      const double w = config_.evasive_turn_rate_radps;
      const double v = config_.side_step_speed_mps;
      const int n = config_.side_step_turn_steps;
      evasive_tails_[0] = {ContingencyKind::kKeepTurnLeft, 1.0, w};
      evasive_tails_[1] = {ContingencyKind::kKeepTurnRight, 1.0, -w};
      evasive_tails_[2] = {ContingencyKind::kSideStepLeft, 1.0, w, v, n};
      evasive_tails_[3] = {ContingencyKind::kSideStepRight, 1.0, -w, v, n};
    }
    if (config_.include_evasive) {
      for (const ContingencyRequest& r : evasive_tails_) requests_.push_back(r);
      requests_.push_back({ContingencyKind::kBackOff, 1.0, 0.0});
    }
    candidates_.resize(requests_.size());
    for (Rollout& r : candidates_) r.resize(horizon, kNx, kNu);
    slot_request_.assign(requests_.size(), 0);
    secondary_.assign(requests_.size(), 0.0);
    braking_.resize(horizon, kNx, kNu);
    braking_secondary_ = 0.0;
  }

  /// Rebuilds every candidate and Z_br from state `x0` (kNx values). `u_prev` (kNu values) is
  /// the previously executed command, or nullptr at start-up (hold and slow are then absent).
  /// Non-finite input yields non-finite roll-outs, which the certifier rejects; `finite()`
  /// reports it.
  void generate(const double* x0, const double* u_prev) noexcept {
    size_ = 0;
    for (int r = 0; r < static_cast<int>(requests_.size()); ++r) {
      Rollout& z = candidates_[static_cast<std::size_t>(size_)];
      if (!build(requests_[static_cast<std::size_t>(r)], x0, u_prev, z)) continue;
      slot_request_[static_cast<std::size_t>(size_)] = r;
      secondary_[static_cast<std::size_t>(size_)] = secondary_cost(z, u_prev);
      ++size_;
    }
    ContingencyRequest brake{ContingencyKind::kBrake, 1.0, 0.0};
    build(brake, x0, u_prev, braking_);
    braking_secondary_ = secondary_cost(braking_, u_prev);
    finite_ = braking_.all_finite();
    for (int i = 0; i < size_; ++i)
      finite_ = finite_ && candidates_[static_cast<std::size_t>(i)].all_finite();
  }

  /// Target of the progress term of J_sec (ContingencyConfig::w_progress) for the next
  /// generate(); a non-finite target switches the term off.
  void set_target(const Vec2& t) noexcept {
    target_ = t;
    has_target_ = t.allFinite();
  }

  /// Number of candidates generated by the last `generate()` (Z_br not included).
  int size() const noexcept { return size_; }
  /// Number of candidate slots (the most `size()` can be).
  int capacity() const noexcept { return static_cast<int>(requests_.size()); }
  int horizon() const noexcept { return horizon_; }

  /// Candidate i in [0, size()).
  const Rollout& candidate(int i) const noexcept {
    return candidates_[static_cast<std::size_t>(i)];
  }
  ContingencyKind kind(int i) const noexcept { return request(i).kind; }
  /// The request that produced candidate i (kind, slow scale, turn rate).
  const ContingencyRequest& request(int i) const noexcept {
    return requests_[static_cast<std::size_t>(slot_request_[static_cast<std::size_t>(i)])];
  }
  /// J_sec of candidate i (see ContingencyConfig), metres.
  double secondary_cost(int i) const noexcept { return secondary_[static_cast<std::size_t>(i)]; }

  /// The braking roll-out Z_br: `stop_control` applied at every state.
  const Rollout& braking() const noexcept { return braking_; }
  double braking_secondary_cost() const noexcept { return braking_secondary_; }

  /// False when the last `generate()` produced a non-finite roll-out (non-finite x0 or u_prev).
  bool finite() const noexcept { return finite_; }

  /// The braking continuation of `z`: its first control u_0 (clamped to U) from z's initial
  /// state, then `stop_control` at every later state, over the library's horizon, written to
  /// `out`, which must be sized like the library's roll-outs (`Rollout::resize(horizon(), nx,
  /// nu)` at configuration time). Returns the standstill step: the first tau >= 2 at which the
  /// position moved less than kStandstillStepM during the step (the robot has stopped), or H
  /// when it never stops within the horizon. The pedestrian certificate of a continuation ends
  /// there (SafetyFilterConfig::braking_continuation). Non-finite input, or a `z` or `out` of
  /// another size, gives a non-finite `out` (which no certificate accepts). Never allocates.
  int braking_continuation(const Rollout& z, Rollout& out) const noexcept {
    return continuation(z, ContingencyRequest{ContingencyKind::kBrake, 1.0, 0.0}, out);
  }

  /// A continuation of `z` with any manoeuvre as its tail: z's first control u_0 (clamped to
  /// U), then from x_1 the commands of `tail` as the library would build that candidate from
  /// x_1 with u_prev = u_0 (ContingencyPolicy, its step index counted from x_1; kBrake:
  /// `stop_control`), over the library's horizon. Sizes, return value and non-finite handling
  /// as braking_continuation(); a tail the policy cannot express gives a non-finite `out` and
  /// returns H. Used for the evasive continuations (SafetyFilterConfig::evasive_continuations).
  /// Never allocates.
  int continuation(const Rollout& z, const ContingencyRequest& tail, Rollout& out) const noexcept {
    const bool out_ok = out.horizon() == horizon_ && out.states.rows() == kNx &&
                        out.states.cols() == horizon_ + 1 && out.controls.rows() == kNu &&
                        out.positions.size() == static_cast<std::size_t>(horizon_) + 1;
    const auto poison = [&]() noexcept {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      out.states.setConstant(nan);
      out.controls.setConstant(nan);
      for (Vec2& p : out.positions) p.setConstant(nan);
      return horizon_;
    };
    if (!out_ok || z.horizon() < 1 || z.states.rows() != kNx || z.controls.rows() != kNu ||
        z.states.cols() < 1) {
      return poison();
    }
    out.states.col(0) = z.states.col(0);
    for (int t = 0; t < horizon_; ++t) {
      const double* x = out.states.col(t).data();
      double* u = out.controls.col(t).data();
      if (t == 0) {
        for (int i = 0; i < kNu; ++i) u[i] = z.controls(i, 0);
      } else if (tail.kind == ContingencyKind::kBrake) {
        dyn_.stop_control(x, u);
      } else if (!ContingencyPolicy<Dynamics>::command(dyn_, tail, out.states.col(1).data(),
                                                       out.controls.col(0).data(), x, t - 1, u)) {
        return poison();
      }
      for (int i = 0; i < kNu; ++i) {
        u[i] = detail::clamp(u[i], dyn_.control_lower(i), dyn_.control_upper(i));
      }
      dyn_.template step<double>(x, u, out.states.col(t + 1).data());
    }
    int standstill = horizon_;
    for (int t = 0; t <= horizon_; ++t) {
      out.positions[static_cast<std::size_t>(t)] =
          dyn_.template position<double>(out.states.col(t).data());
      if (t >= 2 && standstill == horizon_ &&
          (out.positions[static_cast<std::size_t>(t)] -
           out.positions[static_cast<std::size_t>(t - 1)])
                  .norm() < kStandstillStepM) {
        standstill = t;
      }
    }
    return standstill;
  }

  /// The tails of the evasive continuations (SafetyFilterConfig::evasive_continuations), built
  /// from this library's evasive parameters whether or not it includes the evasive members:
  /// keep speed and turn left / right, side-step left / right.
  static constexpr int kEvasiveTails = 4;
  const ContingencyRequest& evasive_tail(int i) const noexcept {
    return evasive_tails_[static_cast<std::size_t>(i)];
  }

  /// Displacement per step below which a braking continuation counts as stopped, metres.
  static constexpr double kStandstillStepM = 1e-4;

  const Dynamics& dynamics() const noexcept { return dyn_; }
  const ContingencyConfig& config() const noexcept { return config_; }

 private:
  // Closed-loop roll-out of one request with the commands clamped to U.
  bool build(const ContingencyRequest& req, const double* x0, const double* u_prev,
             Rollout& z) const noexcept {
    for (int i = 0; i < kNx; ++i) z.states(i, 0) = x0[i];
    for (int t = 0; t < horizon_; ++t) {
      const double* x = z.states.col(t).data();
      double* u = z.controls.col(t).data();
      if (req.kind == ContingencyKind::kBrake) {
        dyn_.stop_control(x, u);
      } else if (!ContingencyPolicy<Dynamics>::command(dyn_, req, x0, u_prev, x, t, u)) {
        return false;
      }
      for (int i = 0; i < kNu; ++i) {
        u[i] = detail::clamp(u[i], dyn_.control_lower(i), dyn_.control_upper(i));
      }
      dyn_.template step<double>(x, u, z.states.col(t + 1).data());
    }
    for (int t = 0; t <= horizon_; ++t) {
      z.positions[static_cast<std::size_t>(t)] =
          dyn_.template position<double>(z.states.col(t).data());
    }
    return true;
  }

  // J_sec (see ContingencyConfig).
  double secondary_cost(const Rollout& z, const double* u_prev) const noexcept {
    double path = 0.0;
    for (int t = 1; t <= horizon_; ++t) {
      path +=
          (z.positions[static_cast<std::size_t>(t)] - z.positions[static_cast<std::size_t>(t - 1)])
              .norm();
    }
    const double mean_speed = path / (static_cast<double>(horizon_) * dyn_.dt());
    double change = 0.0;
    for (int t = 0; t < horizon_; ++t) {
      for (int i = 0; i < kNu; ++i) {
        if (t == 0 && u_prev == nullptr) continue;
        const double before = t == 0 ? u_prev[i] : z.controls(i, t - 1);
        const double range = dyn_.control_upper(i) - dyn_.control_lower(i);
        const double scale = std::isfinite(range) && range > 0.0 ? range : 1.0;
        const double d = (z.controls(i, t) - before) / scale;
        change += d * d;
      }
    }
    double progress = 0.0;
    if (config_.w_progress > 0.0 && has_target_) {
      progress = (z.positions[0] - target_).norm() -
                 (z.positions[static_cast<std::size_t>(horizon_)] - target_).norm();
      if (!std::isfinite(progress)) progress = 0.0;
    }
    return -config_.w_speed * mean_speed +
           config_.w_smooth * change / static_cast<double>(horizon_) -
           config_.w_progress * progress;
  }

  Dynamics dyn_;
  ContingencyConfig config_;
  int horizon_;
  std::vector<ContingencyRequest> requests_;
  std::array<ContingencyRequest, kEvasiveTails> evasive_tails_{};
  std::vector<Rollout> candidates_;
  std::vector<int> slot_request_;
  std::vector<double> secondary_;
  Rollout braking_;
  double braking_secondary_ = 0.0;
  Vec2 target_ = Vec2::Zero();  ///< of the progress term (set_target)
  bool has_target_ = false;
  int size_ = 0;
  bool finite_ = false;
};

/// Outcome of the fallback rule of Eq. compact_fallback_short.
struct FallbackSelection {
  int candidate = -1;  ///< library index in [0, size()), or -1 for Z_br
  ContingencyKind kind = ContingencyKind::kBrake;
  Certificate certificate;          ///< of the selected roll-out
  int candidates_certified = 0;     ///< |C_k^lib|
  bool no_certified_action = true;  ///< N_k = 1{Gamma_k(Z_sel) = 0}
};

/// Eq. compact_fallback_short: among certified candidates C_k^lib, argmax [m_k(Z) - J_sec(Z)]
/// (ties: lowest index; when both scores are +inf because m = +inf, the smaller J_sec wins);
/// if C_k^lib is empty, Z_br, which is then certified only if Gamma_k(Z_br) = 1.
/// `select_fallback_by` applies the same rule with any certificate `certify(const Rollout&)`
/// (the safety filter's adds the braking continuation); `least`, when given, receives the
/// uncertified library candidate of largest margin (candidate -1 when there is none).
template <class Dynamics, class CertifyFn>
FallbackSelection select_fallback_by(const ContingencyLibrary<Dynamics>& library,
                                     CertifyFn&& certify,
                                     FallbackSelection* least = nullptr) noexcept {
  FallbackSelection out;
  if (least != nullptr) *least = FallbackSelection{};
  double best_score = -std::numeric_limits<double>::infinity();
  double best_jsec = std::numeric_limits<double>::infinity();
  for (int i = 0; i < library.size(); ++i) {
    const Certificate c = certify(library.candidate(i));
    if (!c.certified) {
      if (least != nullptr && c.margin > least->certificate.margin) {
        least->candidate = i;
        least->kind = library.kind(i);
        least->certificate = c;
      }
      continue;
    }
    ++out.candidates_certified;
    const double jsec = library.secondary_cost(i);
    const double score = c.margin - jsec;
    const bool better = out.candidate < 0 || score > best_score ||
                        (score == best_score && std::isinf(score) && jsec < best_jsec);
    if (better) {
      out.candidate = i;
      out.kind = library.kind(i);
      out.certificate = c;
      best_score = score;
      best_jsec = jsec;
    }
  }
  if (out.candidate < 0) {
    out.kind = ContingencyKind::kBrake;
    out.certificate = certify(library.braking());
  }
  out.no_certified_action = !out.certificate.certified;
  return out;
}

template <class Dynamics>
FallbackSelection select_fallback(const ContingencyLibrary<Dynamics>& library,
                                  const Certifier& certifier, const Forecast& forecast,
                                  const double* q_eff, const StaticObstacles& obstacles) noexcept {
  return select_fallback_by(library, [&](const Rollout& z) noexcept {
    return certifier.certify(z, forecast, q_eff, obstacles);
  });
}

}  // namespace coconav
