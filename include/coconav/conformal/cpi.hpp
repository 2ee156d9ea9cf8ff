// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Conformal PI control (CPI): the quantile tracker with a tan-saturated logarithmic
/// integrator, paper Section IV-B, Eqs. "compact_error" to "compact_effective_q".

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "coconav/conformal/defaults.hpp"
#include "coconav/conformal/detail/score_window.hpp"
#include "coconav/conformal/status.hpp"
#include "coconav/core/error.hpp"

namespace coconav {

/// Parameters of one CPI state. Scores and thresholds are metres.
struct CpiConfig {
  /// Target miscoverage delta, in (0, 1).
  double alpha = calibration_defaults::kAlpha;
  /// Base learning rate, >= 0. With `proportional_lr` it is unitless (multiplies the recent score
  /// range, metres); without it, it is the P step itself in metres.
  double learning_rate = calibration_defaults::kLearningRate;
  /// eta_k = learning_rate x (max - min of the last `lr_window` consumed scores, the current one
  /// excluded); eta = learning_rate at the first update (no past score yet).
  bool proportional_lr = calibration_defaults::kProportionalLr;
  /// Window W of the proportional rate, in consumed scores, >= 1.
  int lr_window = calibration_defaults::kLrWindow;
  /// Saturation constant C_sat of Eq. "compact_integrator", > 0.
  double c_sat = calibration_defaults::kCSat;
  /// Integrator gain K_I, metres, >= 0 (0 turns CPI into the plain quantile tracker; Proposition
  /// 1 needs K_I > 0). With `proportional_k_i` it is unitless.
  double k_i = calibration_defaults::kKI;
  /// Scale-relative integrator: the gain of update k is K_I,k = k_i x max(range_k,
  /// k_i_floor_m), range_k the max - min of the last `lr_window` consumed scores (the same
  /// window as the proportional learning rate; k_i_floor_m at the first update). A fixed gain in
  /// metres adds decimetres to metres to a radius whose scores are centimetres (docs/results.md,
  /// "How good must the forecasts be"); a relative one scales with the scores, as the
  /// proportional rate does. K_I,k > 0 at every update, so a saturated integrator still issues
  /// +inf and Proposition 1 holds unchanged (docs/guarantees.md). false (default): the fixed
  /// gain of the paper and the reference code.
  bool proportional_k_i = false;
  /// Least score range of the scale-relative gain, metres, > 0 (keeps K_I,k > 0 when the
  /// recent scores are all equal).
  double k_i_floor_m = 0.01;
  /// q^raw issued before the first score matures (= P_0), metres, finite.
  double initial_threshold = calibration_defaults::kInitialThreshold;

  /// @throws ConfigError naming the first offending field.
  void validate() const {
    detail::require(alpha > 0.0 && alpha < 1.0, "CpiConfig::alpha", "must be in (0, 1)");
    detail::require(std::isfinite(learning_rate) && learning_rate >= 0.0,
                    "CpiConfig::learning_rate", "must be finite and >= 0");
    detail::require(lr_window >= 1, "CpiConfig::lr_window", "must be at least 1");
    detail::require(std::isfinite(c_sat) && c_sat > 0.0, "CpiConfig::c_sat",
                    "must be finite and > 0");
    detail::require(std::isfinite(k_i) && k_i >= 0.0, "CpiConfig::k_i", "must be finite and >= 0");
    detail::require(std::isfinite(k_i_floor_m) && k_i_floor_m > 0.0, "CpiConfig::k_i_floor_m",
                    "must be finite and > 0");
    detail::require(std::isfinite(initial_threshold), "CpiConfig::initial_threshold",
                    "must be finite");
  }
};

namespace detail {

/// pi/2 as the double nearest to it (1.5707963267948966), the saturation point of tan~.
inline constexpr double kHalfPi = 1.5707963267948966;

/// tan~(z) of Eq. "compact_integrator": tan(z) on (-pi/2, pi/2), +inf for z >= pi/2, -inf for
/// z <= -pi/2. NaN input (never produced by the callers) maps to 0.
inline double saturating_tan(double z) noexcept {
  if (z >= kHalfPi) return std::numeric_limits<double>::infinity();
  if (z <= -kHalfPi) return -std::numeric_limits<double>::infinity();
  if (!(z == z)) return 0.0;
  return std::tan(z);
}

/// Clamps an overflowed value to the largest finite double of the same sign (keeps P finite so
/// that P + r is never inf - inf).
inline double clamp_finite(double v) noexcept {
  constexpr double kMax = std::numeric_limits<double>::max();
  if (v > kMax) return kMax;
  if (v < -kMax) return -kMax;
  return v;
}

}  // namespace detail

/// r_k(x) = K_I tan~( x log(k+1) / (C_sat (k+1)) ), paper Eq. "compact_integrator", evaluated in
/// the reference order ((x log(k+1)) / (C_sat (k+1))); exactly 0 when K_I == 0 (so 0 x inf never
/// yields NaN). k >= 0 is the 0-based index of the score being consumed; x is G_{k-1}.
inline double cpi_integrator(double x, std::int64_t k, double c_sat, double k_i) noexcept {
  if (k_i == 0.0) return 0.0;
  const double k1 = static_cast<double>(k + 1);
  return k_i * detail::saturating_tan((x * std::log(k1)) / (c_sat * k1));
}

/// One conformal PI state (one horizon): paper Eqs. "compact_error" (e, g, G),
/// "compact_p_update" (P), "compact_q_update" (q^raw), "compact_integrator" (r_k) and
/// "compact_effective_q" (q^eff = max(0, q^raw)).
///
/// Index convention: the state counts its own consumed scores, k = 0, 1, 2, ...; update number k
/// consumes s_k with e_k = 1{s_k > issued}, then sets
///   P_{k+1} = P_k - eta_k grad_k,  grad_k = alpha - e_k (i.e. P_k + eta_k g_k, g_k = e_k - alpha),
///   I_{k+1} = r_k(G_{k-1}),        G_{k-1} = (#misses among s_0..s_{k-1}) - k alpha,
///   q_{k+1} = P_{k+1} + I_{k+1},
/// with P_0 = q_0 = initial_threshold and I_0 = 0. This is the arithmetic of the reference
/// Conformal PID code (ahead = 1) operation for operation, so it reproduces its traces bit-exactly.
/// The integrator uses the misses strictly before k (the one-round delay of Proposition 1).
///
/// Allocation happens only in the constructor (the ring of `lr_window` scores); update() is
/// O(lr_window) for the proportional rate and never allocates, throws or produces NaN.
class ConformalPI {
 public:
  /// @throws ConfigError if `config` is invalid.
  explicit ConformalPI(const CpiConfig& config = CpiConfig{})
      : config_((config.validate(), config)),
        window_(config.proportional_lr || config.proportional_k_i
                    ? static_cast<std::size_t>(config.lr_window)
                    : 0U) {
    reset();
  }

  const CpiConfig& config() const noexcept { return config_; }

  /// The threshold currently issued, q^raw (metres, may be negative or +-inf, never NaN).
  double q_raw() const noexcept { return q_raw_; }
  /// q^eff = max(0, q^raw), paper Eq. "compact_effective_q" (the physical budget, metres).
  double q_eff() const noexcept { return q_raw_ > 0.0 ? q_raw_ : 0.0; }
  /// P_k, the proportional (quantile tracking) part of q^raw.
  double proportional_part() const noexcept { return p_; }
  /// I_k = r_{k-1}(G_{k-2}), the integrator part of q^raw.
  double integrator_part() const noexcept { return i_; }
  /// Number of scores consumed (k).
  std::int64_t steps() const noexcept { return steps_; }
  /// Number of misses among the consumed scores.
  std::int64_t misses() const noexcept { return misses_; }
  /// G_{k-1} = misses() - steps() alpha (the integrator argument of the next update).
  double excess_misses() const noexcept {
    return static_cast<double>(misses_) - static_cast<double>(steps_) * config_.alpha;
  }

  /// Consumes the matured score s_k judged against the threshold stored with its forecast
  /// (`issued_q_raw`, +-inf allowed). A non-finite score or a NaN threshold is rejected and
  /// leaves the state untouched.
  CalibrationUpdate update(double score, double issued_q_raw) noexcept {
    CalibrationUpdate out;
    out.q_raw = q_raw_;
    if (!std::isfinite(score)) {
      out.status = CalibrationStatus::kRejectedNonFinite;
      return out;
    }
    if (issued_q_raw != issued_q_raw) {
      out.status = CalibrationStatus::kRejectedBadThreshold;
      return out;
    }
    const bool miss = score > issued_q_raw;  // a tie counts as covered
    const double alpha = config_.alpha;

    // Score range of the window (0 before the first score), for the proportional rate and
    // gain. It is clamped before any product: scores of +-max overflow it to +inf, and a factor
    // of 0 would then give 0 x inf = NaN.
    const double range =
        (config_.proportional_lr || config_.proportional_k_i) && steps_ > 0
            ? detail::clamp_finite(window_.range(static_cast<std::size_t>(config_.lr_window)))
            : 0.0;
    double eta = config_.learning_rate;
    if (config_.proportional_lr && steps_ > 0) {
      eta = detail::clamp_finite(config_.learning_rate * range);
    }
    const double grad = miss ? -(1.0 - alpha) : alpha;
    const double p_next = detail::clamp_finite(p_ - eta * grad);
    const double integrator_arg =
        static_cast<double>(misses_) - static_cast<double>(steps_) * alpha;
    const double k_i =
        config_.proportional_k_i
            ? detail::clamp_finite(config_.k_i * std::max(range, config_.k_i_floor_m))
            : config_.k_i;
    const double i_next = cpi_integrator(integrator_arg, steps_, config_.c_sat, k_i);

    p_ = p_next;
    i_ = i_next;
    q_raw_ = p_ + i_;  // P finite, so never inf - inf
    if (miss) ++misses_;
    ++steps_;
    window_.push(score);

    out.miss = miss;
    out.q_raw = q_raw_;
    return out;
  }

  /// The tau = 1 form: s_k judged against the threshold currently issued, q_raw().
  CalibrationUpdate update(double score) noexcept { return update(score, q_raw_); }

  /// The complete state (allocates the window copy; not for the per-cycle path).
  CalibratorStateSnapshot snapshot() const {
    CalibratorStateSnapshot s;
    s.steps = steps_;
    s.misses = misses_;
    s.p = p_;
    s.i = i_;
    s.window.resize(window_.size());
    window_.copy_newest(window_.size(), s.window.data());
    return s;
  }

  /// Continues from a saved state: q^raw = P + I. A window longer than lr_window keeps its
  /// newest values. @throws ConfigError ("CalibratorStateSnapshot") when the state cannot be
  /// one of this recursion: negative counts, more misses than steps, a non-finite P or score,
  /// a NaN I.
  void restore(const CalibratorStateSnapshot& s) {
    detail::require(s.steps >= 0 && s.misses >= 0 && s.misses <= s.steps, "CalibratorStateSnapshot",
                    "needs 0 <= misses <= steps");
    detail::require(std::isfinite(s.p), "CalibratorStateSnapshot", "P must be finite");
    detail::require(!std::isnan(s.i), "CalibratorStateSnapshot", "I must not be NaN");
    for (const double v : s.window)
      detail::require(std::isfinite(v), "CalibratorStateSnapshot", "scores must be finite");
    p_ = s.p;
    i_ = s.i;
    q_raw_ = p_ + i_;
    steps_ = s.steps;
    misses_ = s.misses;
    window_.clear();
    const std::size_t n = s.window.size();
    const std::size_t keep = std::min(n, window_.capacity());
    for (std::size_t k = n - keep; k < n; ++k) window_.push(s.window[k]);
  }

  /// Back to the state after construction (keeps the storage).
  void reset() noexcept {
    p_ = config_.initial_threshold;
    i_ = 0.0;
    q_raw_ = p_ + i_;
    steps_ = 0;
    misses_ = 0;
    window_.clear();
  }

 private:
  CpiConfig config_;
  detail::ScoreWindow window_;
  double p_ = 0.0;
  double i_ = 0.0;
  double q_raw_ = 0.0;
  std::int64_t steps_ = 0;
  std::int64_t misses_ = 0;
};

}  // namespace coconav
