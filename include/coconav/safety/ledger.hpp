// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Running ledger of the quantities in Theorem 1 (paper Eq. "compact_main_bound"):
///   (1/T) sum_{k=0}^{T-1} V_{k+1} <= delta + r_T + (1/T) sum_{k=0}^{T-1} (B_{k+1} + N_k),
/// and of the pathwise inequality V_{k+1} <= e_{k+1}^{1,raw} + B_{k+1} + N_k from its proof.

#include <cmath>
#include <cstdint>
#include <limits>

#include "coconav/conformal/bounds.hpp"
#include "coconav/core/error.hpp"
#include "coconav/safety/safety_filter.hpp"
#include "coconav/safety/violation.hpp"

namespace coconav {

/// Parameters of the bound.
struct LedgerConfig {
  double delta = 0.1;  ///< target miscoverage rate delta in (0, 1) (the CPI's alpha at tau = 1)
  /// C_sat of the tau = 1 calibrator (Proposition 1). <= 0 or +inf: no finite-sample remainder
  /// is available, r_T = +inf and the bound is vacuous (+inf).
  double c_sat = std::numeric_limits<double>::infinity();

  /// @throws ConfigError naming the field.
  void validate() const {
    detail::require(std::isfinite(delta) && delta > 0.0 && delta < 1.0, "LedgerConfig::delta",
                    "must be in (0, 1)");
    detail::require(!std::isnan(c_sat), "LedgerConfig::c_sat", "must not be NaN");
  }
};

/// One closed-loop step k, recorded once the outcome at k+1 is known.
struct LedgerEntry {
  bool violation = false;             ///< V_{k+1} (Eq. compact_violation, at the next step)
  bool miss_one_step = false;         ///< e_{k+1}^{1,raw} = 1{s_{k+1}^1 > q_{k+1}^{1,raw}}
  bool perception_exception = false;  ///< B_{k+1} (missing safety-relevant tracks)
  bool no_certified_action = false;   ///< N_k (FilterDecision::no_certified_action at step k)
  Mode mode = Mode::kNominal;         ///< what the filter selected at step k
};

/// Summary after T recorded steps. Rates are 0 when T = 0.
struct LedgerReport {
  std::int64_t steps = 0;                                  ///< T
  double violation_rate = 0.0;                             ///< (1/T) sum V_{k+1}
  double miss_rate = 0.0;                                  ///< (1/T) sum e_{k+1}^{1,raw}
  double exception_rate = 0.0;                             ///< (1/T) sum (B_{k+1} + N_k)
  double r_T = std::numeric_limits<double>::infinity();    ///< cpi_remainder(T, c_sat)
  double bound = std::numeric_limits<double>::infinity();  ///< delta + r_T + exception_rate
  /// miss_rate + exception_rate: the bound before Proposition 1 replaces the empirical miss rate
  /// by delta + r_T. violation_rate <= pathwise_bound whenever pathwise_failures == 0.
  double pathwise_bound = 0.0;
  std::int64_t nominal = 0;                ///< steps in Mode::kNominal
  std::int64_t contingency = 0;            ///< steps in Mode::kContingency
  std::int64_t braking = 0;                ///< steps in Mode::kBraking
  std::int64_t no_certified = 0;           ///< sum N_k
  std::int64_t perception_exceptions = 0;  ///< sum B_{k+1}
  std::int64_t violations = 0;             ///< sum V_{k+1}
  std::int64_t misses = 0;                 ///< sum e_{k+1}^{1,raw}
  /// Steps with V_{k+1} > e_{k+1}^{1,raw} + B_{k+1} + N_k, which Theorem 1's proof says never
  /// happen under its assumptions (score dominance, causal logging, J_k = I_k on B = 0 steps).
  std::int64_t pathwise_failures = 0;
};

/// Counts only; no allocation, O(1) per step.
class SafetyLedger {
 public:
  SafetyLedger() : SafetyLedger(LedgerConfig{}) {}

  /// @throws ConfigError when `config` is invalid.
  explicit SafetyLedger(const LedgerConfig& config) : config_(config) { config_.validate(); }

  const LedgerConfig& config() const noexcept { return config_; }

  void record(const LedgerEntry& e) noexcept {
    ++steps_;
    violations_ += e.violation ? 1 : 0;
    misses_ += e.miss_one_step ? 1 : 0;
    exceptions_ += e.perception_exception ? 1 : 0;
    no_certified_ += e.no_certified_action ? 1 : 0;
    switch (e.mode) {
      case Mode::kNominal:
        ++nominal_;
        break;
      case Mode::kContingency:
        ++contingency_;
        break;
      case Mode::kBraking:
        ++braking_;
        break;
    }
    const int rhs = (e.miss_one_step ? 1 : 0) + (e.perception_exception ? 1 : 0) +
                    (e.no_certified_action ? 1 : 0);
    if ((e.violation ? 1 : 0) > rhs) ++pathwise_failures_;
  }

  LedgerReport report() const noexcept {
    LedgerReport r;
    r.steps = steps_;
    r.nominal = nominal_;
    r.contingency = contingency_;
    r.braking = braking_;
    r.no_certified = no_certified_;
    r.perception_exceptions = exceptions_;
    r.violations = violations_;
    r.misses = misses_;
    r.pathwise_failures = pathwise_failures_;
    if (steps_ > 0) {
      const double t = static_cast<double>(steps_);
      r.violation_rate = static_cast<double>(violations_) / t;
      r.miss_rate = static_cast<double>(misses_) / t;
      r.exception_rate = static_cast<double>(exceptions_ + no_certified_) / t;
    }
    r.r_T = cpi_remainder(steps_, config_.c_sat);
    r.bound = config_.delta + r.r_T + r.exception_rate;
    r.pathwise_bound = r.miss_rate + r.exception_rate;
    return r;
  }

  void reset() noexcept {
    steps_ = violations_ = misses_ = exceptions_ = no_certified_ = 0;
    nominal_ = contingency_ = braking_ = pathwise_failures_ = 0;
  }

 private:
  LedgerConfig config_;
  std::int64_t steps_ = 0;
  std::int64_t violations_ = 0;
  std::int64_t misses_ = 0;
  std::int64_t exceptions_ = 0;
  std::int64_t no_certified_ = 0;
  std::int64_t nominal_ = 0;
  std::int64_t contingency_ = 0;
  std::int64_t braking_ = 0;
  std::int64_t pathwise_failures_ = 0;
};

}  // namespace coconav
