// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// A posteriori certification of a robot roll-out against calibrated pedestrian forecasts and
/// static obstacles (paper Eqs. "compact_certificate", "compact_cert_residual",
/// "compact_robust_margin", "compact_cert_indicator").
///
/// The certifier is the only judge of safety in the relax-then-verify loop: the soft MPC
/// proposes, the certifier accepts or rejects. It is stateless per call, allocates nothing and
/// never throws on the per-cycle path; malformed input is rejected (not certified) and
/// reported as `Binding::kInvalidInput`.

#include <algorithm>
#include <cmath>
#include <limits>

#include "coconav/core/error.hpp"
#include "coconav/core/types.hpp"

namespace coconav {

/// Geometry of the certificate. All lengths in metres.
struct CertifierConfig {
  double robot_radius_m = 0.35;     ///< R_r (paper Sec. V: 0.35 m)
  double d_safe_m = 0.10;           ///< required clearance d_safe >= 0 (Eq. compact_violation)
  double epsilon_m = 0.02;          ///< verification reserve epsilon >= 0 (Eq. compact_certificate)
  double obstacle_margin_m = 0.05;  ///< extra clearance to static obstacles (not in the paper)
  /// H_c, steps: pedestrian residuals are checked for tau = 1..min(H_c, H) only; obstacles are
  /// always checked over the whole roll-out. 0 (default) checks every tau, as the paper's
  /// Eq. compact_certificate does. Theorem 1 needs only tau = 1 (the executed control); a
  /// short H_c is meant to be paired with the braking continuation of the safety filter
  /// (docs/guarantees.md), so that a certified step never leads into a state from which the
  /// robot cannot stop against the calibrated sets.
  int pedestrian_horizon = 0;
  /// Static obstacles the robot is already inside the margin of (residual r_0 < 0 at the
  /// roll-out's first position): false (default) keeps the plain residual, so that no roll-out
  /// can be certified until something else moves the robot out, and a robot pushed into the
  /// margin stays braking for good. true replaces such an obstacle's residual by r_tau - r_0:
  /// the roll-out may not get any closer to it than it is now (so a robot in contact may back
  /// away). Obstacles whose margin is not entered (r_0 >= 0) are unchanged, and
  /// so are all pedestrian residuals (Theorem 1 is about pedestrians). A segment (a wall) is
  /// two-sided: moving through it also increases the distance to it, so a step of the roll-out
  /// whose leg p_{tau-1} -> p_tau touches or crosses the segment keeps the plain residual
  /// (recovery lets the robot back away from a wall, never pass through it).
  bool obstacle_recovery = false;

  /// @throws ConfigError naming the field when a length is negative or not finite.
  void validate() const {
    detail::require(std::isfinite(robot_radius_m) && robot_radius_m >= 0.0,
                    "CertifierConfig::robot_radius_m", "must be finite and >= 0");
    detail::require(std::isfinite(d_safe_m) && d_safe_m >= 0.0, "CertifierConfig::d_safe_m",
                    "must be finite and >= 0");
    detail::require(std::isfinite(epsilon_m) && epsilon_m >= 0.0, "CertifierConfig::epsilon_m",
                    "must be finite and >= 0");
    detail::require(std::isfinite(obstacle_margin_m) && obstacle_margin_m >= 0.0,
                    "CertifierConfig::obstacle_margin_m", "must be finite and >= 0");
    detail::require(pedestrian_horizon >= 0, "CertifierConfig::pedestrian_horizon",
                    "must be >= 0 (0: every tau)");
  }
};

/// Which constraint attains the worst margin m_k(Z).
enum class Binding {
  kNone,         ///< nothing to check (no tracked pedestrian, no obstacle): m = +inf
  kPedestrian,   ///< pedestrian `index` (track `track_id`) at horizon `tau`
  kDisc,         ///< disc obstacle `index` at horizon `tau`
  kSegment,      ///< segment obstacle `index` at horizon `tau`
  kInvalidInput  ///< input rejected before any margin was computed: m = -inf
};

/// Human-readable name of a Binding (for logs and reports).
inline const char* to_string(Binding b) noexcept {
  switch (b) {
    case Binding::kNone:
      return "none";
    case Binding::kPedestrian:
      return "pedestrian";
    case Binding::kDisc:
      return "disc";
    case Binding::kSegment:
      return "segment";
    case Binding::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

/// Result of certifying one roll-out, with the argmin of the margin as diagnostics.
struct Certificate {
  bool certified = false;                                    ///< Gamma_k(Z) = 1{m >= 0}
  double margin = -std::numeric_limits<double>::infinity();  ///< m_k(Z), metres
  Binding binding = Binding::kInvalidInput;                  ///< what attains m
  int tau = 0;           ///< horizon of the binding constraint, 1..H; 0 if none/invalid
  int index = -1;        ///< forecast track index or obstacle index; -1 if none/invalid
  TrackId track_id = 0;  ///< id of the binding pedestrian (only for kPedestrian)
};

/// Certifier of Eqs. compact_cert_residual - compact_cert_indicator, extended to static
/// obstacles.
///
/// Residuals (metres, >= 0 means satisfied), for tau = 1..H:
///   pedestrian j:  mu_{k,j}^tau = c_j(p_{k+tau|k}, yhat_{k,j}^tau) - q_eff^tau - d_safe - eps
///   disc o:        ||p_{k+tau|k} - c_o|| - r_o - R_r - obstacle_margin
///   segment s:     dist(p_{k+tau|k}, [a_s, b_s]) - R_r - obstacle_margin
/// m_k(Z) is the minimum over all of them (+inf over an empty set), Gamma = 1{m >= 0}.
/// The calibrated threshold q_eff enters only the pedestrian residuals; obstacles are known.
///
/// Argmin ties are broken by the loop order: smallest tau first, then pedestrians before discs
/// before segments, then the lowest index.
///
/// Input is invalid (not certified, m = -inf, Binding::kInvalidInput) when: the roll-out has
/// H < 1 or positions.size() != H + 1; forecast.horizon() != H; q_eff is null or any q_eff^tau
/// is NaN or negative (q_eff = max(0, q_raw) >= 0 by Eq. compact_effective_q); any roll-out
/// position, state or control is non-finite (a certified roll-out's first control is executed,
/// so it must be a number); any forecast point or pedestrian radius is non-finite (radius also <
/// 0); any obstacle is non-finite or has a negative radius; any coordinate or radius exceeds
/// 1e150 m (squared distances would overflow). q_eff^tau = +inf is valid: every
/// pedestrian residual at that tau is -inf, so m = -inf and the roll-out is not certified (no NaN).
class Certifier {
 public:
  Certifier() : Certifier(CertifierConfig{}) {}

  /// @throws ConfigError when `config` is invalid.
  explicit Certifier(const CertifierConfig& config) : config_(config) { config_.validate(); }

  const CertifierConfig& config() const noexcept { return config_; }

  /// Exact worst margin m_k(Z), Gamma_k(Z) and the binding constraint.
  ///
  /// @param z         roll-out from x_k; positions[tau] = p_{k+tau|k}
  /// @param forecast  Yhat_k^{1:H}, one entry per tracked pedestrian j in J_k
  /// @param q_eff     H values, q_eff[tau-1] = q_{k+1}^{tau,eff} (metres)
  /// @param obstacles static obstacles S_o
  ///
  /// The loop skips the square root of a pair whose squared distance proves its residual
  /// exceeds the running minimum (with a rounding slack); the skipped residual could not have
  /// become the argmin, so m, the argmin and Gamma are bit-identical to the plain loop.
  Certificate certify(const Rollout& z, const Forecast& forecast, const double* q_eff,
                      const StaticObstacles& obstacles) const noexcept {
    return certify(z, forecast, q_eff, obstacles, config_.pedestrian_horizon);
  }

  /// As above, with the pedestrian residuals checked for tau = 1..min(pedestrian_horizon, H)
  /// only (0: every tau) instead of CertifierConfig::pedestrian_horizon. Obstacles are checked
  /// over the whole roll-out. Used for the braking continuation, whose pedestrian check ends at
  /// standstill.
  Certificate certify(const Rollout& z, const Forecast& forecast, const double* q_eff,
                      const StaticObstacles& obstacles, int pedestrian_horizon) const noexcept {
    Certificate out;
    if (!valid_input(z, forecast, q_eff, obstacles)) return out;  // defaults: invalid, -inf
    const int horizon = z.horizon();
    double best = std::numeric_limits<double>::infinity();
    Binding binding = Binding::kNone;
    int best_tau = 0;
    int best_index = -1;
    const auto consider = [&](double mu, Binding b, int tau, int index) {
      // A residual that is not a number (inf - inf once a distance overflows, e.g. with
      // q_eff = +inf, or inf / inf inside distance_to_segment) cannot show clearance: it
      // counts as -inf, exactly as the `!(mu >= 0)` tests of is_certified() treat it.
      if (std::isnan(mu)) mu = -std::numeric_limits<double>::infinity();
      if (mu < best) {
        best = mu;
        binding = b;
        best_tau = tau;
        best_index = index;
      }
    };
    const int ped_h = pedestrian_steps(pedestrian_horizon, horizon);
    for (int tau = 1; tau <= horizon; ++tau) {
      const Vec2& p = z.positions[static_cast<std::size_t>(tau)];
      const double q = q_eff[tau - 1];
      const int peds = tau <= ped_h ? forecast.size() : 0;
      for (int j = 0; j < peds; ++j) {
        const Vec2& y = forecast.at(j, tau);
        const double qj = q * forecast.scale(j);
        const double offset = pedestrian_offset(forecast.radius(j), qj);
        if (cannot_beat(p, y, offset, best)) continue;
        consider(pedestrian_residual(p, y, forecast.radius(j), qj), Binding::kPedestrian, tau, j);
      }
      for (std::size_t o = 0; o < obstacles.discs.size(); ++o) {
        const DiscObstacle& d = obstacles.discs[o];
        const double offset = d.radius_m + config_.robot_radius_m + config_.obstacle_margin_m;
        // Recovery only raises a residual, so the shortcut on the plain one stays exact.
        if (cannot_beat(p, d.center, offset, best)) continue;
        consider(recovered(disc_residual(p, d), disc_residual(z.positions[0], d)), Binding::kDisc,
                 tau, static_cast<int>(o));
      }
      const Vec2& prev = z.positions[static_cast<std::size_t>(tau - 1)];
      for (std::size_t s = 0; s < obstacles.segments.size(); ++s) {
        const SegmentObstacle& seg = obstacles.segments[s];
        consider(recovered_segment(prev, p, seg, z.positions[0]), Binding::kSegment, tau,
                 static_cast<int>(s));
      }
    }
    out.margin = best;
    out.certified = best >= 0.0;
    out.binding = binding;
    out.tau = best_tau;
    out.index = best_index;
    out.track_id = binding == Binding::kPedestrian ? forecast.id(best_index) : 0;
    return out;
  }

  /// Gamma_k(Z) with early exit at the first violated constraint. Always equal to
  /// `certify(...).certified` (same validity rules, same residual arithmetic).
  ///
  /// Pairs are decided from squared distances when the decision is clear by a relative slack
  /// of 1e-10 (far above rounding error); only pairs inside that band take the square root and
  /// evaluate the exact residual. Speed never weakens the certificate.
  bool is_certified(const Rollout& z, const Forecast& forecast, const double* q_eff,
                    const StaticObstacles& obstacles) const noexcept {
    return is_certified(z, forecast, q_eff, obstacles, config_.pedestrian_horizon);
  }

  /// Gamma_k(Z) with the pedestrian check limited as in the five-argument certify().
  bool is_certified(const Rollout& z, const Forecast& forecast, const double* q_eff,
                    const StaticObstacles& obstacles, int pedestrian_horizon) const noexcept {
    if (!valid_input(z, forecast, q_eff, obstacles)) return false;
    const int horizon = z.horizon();
    const int ped_h = pedestrian_steps(pedestrian_horizon, horizon);
    for (int tau = 1; tau <= horizon; ++tau) {
      const Vec2& p = z.positions[static_cast<std::size_t>(tau)];
      const double q = q_eff[tau - 1];
      const int peds = tau <= ped_h ? forecast.size() : 0;
      for (int j = 0; j < peds; ++j) {
        const Vec2& y = forecast.at(j, tau);
        const double qj = q * forecast.scale(j);
        const int clear = clear_decision(p, y, pedestrian_offset(forecast.radius(j), qj));
        if (clear > 0) continue;
        if (clear < 0) return false;
        if (!(pedestrian_residual(p, y, forecast.radius(j), qj) >= 0.0)) return false;
      }
      for (const DiscObstacle& d : obstacles.discs) {
        const double offset = d.radius_m + config_.robot_radius_m + config_.obstacle_margin_m;
        const int clear = clear_decision(p, d.center, offset);
        if (clear > 0) continue;
        if (clear < 0 && !config_.obstacle_recovery) return false;
        if (!(recovered(disc_residual(p, d), disc_residual(z.positions[0], d)) >= 0.0))
          return false;
      }
      const Vec2& prev = z.positions[static_cast<std::size_t>(tau - 1)];
      for (const SegmentObstacle& s : obstacles.segments) {
        if (!(recovered_segment(prev, p, s, z.positions[0]) >= 0.0)) return false;
      }
    }
    return true;
  }

  /// mu_{k,j}^tau(Z) of Eq. compact_cert_residual, metres. Preconditions: 0 <= j <
  /// forecast.size(), 1 <= tau <= min(z.horizon(), forecast.horizon()), q_eff has tau entries.
  /// Returns NaN when a precondition is violated (never reads out of bounds).
  double residual(const Rollout& z, const Forecast& forecast, const double* q_eff, int j,
                  int tau) const noexcept {
    if (q_eff == nullptr || j < 0 || j >= forecast.size() || tau < 1 || tau > forecast.horizon() ||
        tau >= static_cast<int>(z.positions.size()))
      return std::numeric_limits<double>::quiet_NaN();
    return pedestrian_residual(z.positions[static_cast<std::size_t>(tau)], forecast.at(j, tau),
                               forecast.radius(j), q_eff[tau - 1] * forecast.scale(j));
  }

  /// c_j(p, y) - q - d_safe - eps: the pedestrian residual at one point, metres.
  double pedestrian_residual(const Vec2& p, const Vec2& y, double ped_radius_m,
                             double q_eff) const noexcept {
    return clearance(p, y, config_.robot_radius_m, ped_radius_m) - q_eff - config_.d_safe_m -
           config_.epsilon_m;
  }

  /// ||p - c|| - r - R_r - obstacle_margin, metres.
  double disc_residual(const Vec2& p, const DiscObstacle& d) const noexcept {
    return (p - d.center).norm() - d.radius_m - config_.robot_radius_m - config_.obstacle_margin_m;
  }

  /// dist(p, segment) - R_r - obstacle_margin, metres.
  double segment_residual(const Vec2& p, const SegmentObstacle& s) const noexcept {
    return distance_to_segment(p, s.a, s.b) - config_.robot_radius_m - config_.obstacle_margin_m;
  }

  /// The smallest static-obstacle residual of z over tau = 1..H (discs and segments, with
  /// CertifierConfig::obstacle_recovery applied as in certify()), metres: >= 0 means that z
  /// keeps its clearance to every known obstacle, whatever the pedestrians do. +inf without
  /// obstacles; -inf when z is not a well-formed, finite roll-out or an obstacle is not finite.
  double obstacle_margin(const Rollout& z, const StaticObstacles& obstacles) const noexcept {
    if (!valid_geometry(z, obstacles)) return -std::numeric_limits<double>::infinity();
    const int horizon = z.horizon();
    double best = std::numeric_limits<double>::infinity();
    const Vec2& p0 = z.positions[0];
    for (int tau = 1; tau <= horizon; ++tau) {
      const Vec2& p = z.positions[static_cast<std::size_t>(tau)];
      const Vec2& prev = z.positions[static_cast<std::size_t>(tau - 1)];
      for (const DiscObstacle& d : obstacles.discs) {
        best = std::min(best, recovered(disc_residual(p, d), disc_residual(p0, d)));
      }
      for (const SegmentObstacle& s : obstacles.segments) {
        best = std::min(best, recovered_segment(prev, p, s, p0));
      }
    }
    return best;
  }

  /// The residual of segment s at the roll-out step whose leg is prev -> p, with
  /// CertifierConfig::obstacle_recovery applied (p0: the roll-out's first position): r - r_0
  /// when the roll-out starts inside the margin and the leg does not touch the segment, the
  /// plain residual r otherwise. Metres.
  double recovered_segment(const Vec2& prev, const Vec2& p, const SegmentObstacle& s,
                           const Vec2& p0) const noexcept {
    const double r = segment_residual(p, s);
    if (!config_.obstacle_recovery) return r;
    const double r0 = segment_residual(p0, s);
    if (!(r0 < 0.0) || segments_intersect(prev, p, s.a, s.b)) return r;
    return r - r0;
  }

 private:
  // CertifierConfig::obstacle_recovery: the residual r of an obstacle whose margin the roll-out
  // starts in (r0 < 0) becomes r - r0 (no closer than now); otherwise r.
  double recovered(double r, double r0) const noexcept {
    if (!config_.obstacle_recovery || !(r0 < 0.0)) return r;
    return r - r0;
  }

  // Number of leading steps whose pedestrian residuals are checked (0 or > H: all H).
  static int pedestrian_steps(int pedestrian_horizon, int horizon) noexcept {
    return pedestrian_horizon <= 0 || pedestrian_horizon > horizon ? horizon : pedestrian_horizon;
  }

  // Relative slack of the squared-distance shortcuts; rounding of the residual chain is below
  // 1e-15 relative, so 1e-10 leaves five orders of magnitude of headroom.
  static constexpr double kSlack = 1e-10;
  // Below this total offset (metres) the shortcuts are not used (guards against underflow).
  static constexpr double kMinShortcutOffset = 1e-6;

  // R_r + R_j + q + d_safe + eps: the distance at which mu = 0 (up to rounding).
  double pedestrian_offset(double ped_radius_m, double q) const noexcept {
    return config_.robot_radius_m + ped_radius_m + q + config_.d_safe_m + config_.epsilon_m;
  }

  // +1: ||p - y|| - offset is surely >= 0 (strictly, with margin); -1: surely < 0;
  // 0: undecided, evaluate exactly. `offset` may be +inf (then -1).
  static int clear_decision(const Vec2& p, const Vec2& y, double offset) noexcept {
    if (!(offset >= kMinShortcutOffset)) return 0;
    if (offset == std::numeric_limits<double>::infinity()) return -1;
    const double d2 = (p - y).squaredNorm();
    const double hi = offset * (1.0 + kSlack);
    const double lo = offset * (1.0 - kSlack);
    if (d2 > hi * hi) return 1;
    if (d2 < lo * lo) return -1;
    return 0;
  }

  // True when the residual ||p - y|| - offset is provably (beyond rounding) greater than
  // `best`, so it cannot become the strict argmin. Conservative: false whenever unsure.
  static bool cannot_beat(const Vec2& p, const Vec2& y, double offset, double best) noexcept {
    if (!std::isfinite(best) || !std::isfinite(offset)) return false;
    const double slack = kSlack * (1.0 + offset + std::abs(best));
    const double threshold = offset + best + slack;  // distance beyond which mu > best
    if (!(threshold > kMinShortcutOffset)) return false;
    const double t_hi = threshold * (1.0 + kSlack);
    return (p - y).squaredNorm() > t_hi * t_hi;
  }

  // Coordinates and radii beyond 1e150 m are rejected as invalid input: squared distances of
  // such values overflow, and inf - inf or a rounded-away offset would decide the certificate.
  // (No map is that large; NaN fails the test too.)
  static constexpr double kMaxCoordinateM = 1e150;
  static bool bounded(const Vec2& p) noexcept {
    return std::abs(p.x()) <= kMaxCoordinateM && std::abs(p.y()) <= kMaxCoordinateM;
  }

  // The roll-out is well formed with bounded positions, and every obstacle is bounded.
  static bool valid_geometry(const Rollout& z, const StaticObstacles& obstacles) noexcept {
    const int horizon = z.horizon();
    if (horizon < 1 || z.positions.size() != static_cast<std::size_t>(horizon) + 1) return false;
    for (const Vec2& p : z.positions)
      if (!bounded(p)) return false;
    for (const DiscObstacle& d : obstacles.discs)
      if (!bounded(d.center) || !(d.radius_m >= 0.0 && d.radius_m <= kMaxCoordinateM)) return false;
    for (const SegmentObstacle& s : obstacles.segments)
      if (!bounded(s.a) || !bounded(s.b)) return false;
    return true;
  }

  bool valid_input(const Rollout& z, const Forecast& forecast, const double* q_eff,
                   const StaticObstacles& obstacles) const noexcept {
    if (!valid_geometry(z, obstacles)) return false;
    const int horizon = z.horizon();
    if (forecast.horizon() != horizon || q_eff == nullptr) return false;
    if (!z.all_finite()) return false;  // a NaN control would be executed if certified
    for (int tau = 1; tau <= horizon; ++tau) {
      const double q = q_eff[tau - 1];
      if (std::isnan(q) || q < 0.0) return false;
    }
    for (int j = 0; j < forecast.size(); ++j) {
      const double r = forecast.radius(j);
      if (!(r >= 0.0 && r <= kMaxCoordinateM)) return false;
      const double sigma = forecast.scale(j);
      if (!(sigma > 0.0 && sigma <= kMaxCoordinateM)) return false;
      for (int tau = 1; tau <= horizon; ++tau)
        if (!bounded(forecast.at(j, tau))) return false;
    }
    return true;
  }

  CertifierConfig config_;
};

}  // namespace coconav
