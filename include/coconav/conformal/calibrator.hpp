// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// A calibrator whose method (CPI, quantile tracker or ACI) is chosen at run time.

#include <cstdint>
#include <limits>
#include <variant>

#include "coconav/conformal/aci.hpp"
#include "coconav/conformal/cpi.hpp"
#include "coconav/conformal/quantile_tracker.hpp"
#include "coconav/conformal/status.hpp"

namespace coconav {

enum class CalibratorMethod { kCpi, kQuantileTracker, kAci };

inline const char* to_string(CalibratorMethod m) noexcept {
  switch (m) {
    case CalibratorMethod::kCpi:
      return "cpi";
    case CalibratorMethod::kQuantileTracker:
      return "quantile_tracker";
    case CalibratorMethod::kAci:
      return "aci";
  }
  return "unknown";
}

/// Selects a method and carries the parameters of each; only the selected one is validated and
/// used.
struct CalibratorConfig {
  CalibratorMethod method = CalibratorMethod::kCpi;
  CpiConfig cpi;
  QuantileTrackerConfig quantile_tracker;
  AciConfig aci;

  /// The target miscoverage of the selected method.
  double alpha() const noexcept {
    switch (method) {
      case CalibratorMethod::kQuantileTracker:
        return quantile_tracker.alpha;
      case CalibratorMethod::kAci:
        return aci.alpha;
      case CalibratorMethod::kCpi:
        break;
    }
    return cpi.alpha;
  }

  /// @throws ConfigError naming the first offending field of the selected method.
  void validate() const {
    switch (method) {
      case CalibratorMethod::kCpi:
        cpi.validate();
        return;
      case CalibratorMethod::kQuantileTracker:
        quantile_tracker.validate();
        return;
      case CalibratorMethod::kAci:
        aci.validate();
        return;
    }
    throw ConfigError("CalibratorConfig::method", "unknown method");
  }
};

namespace detail {

/// CalibratorConfig of the `coconav` composition: CPI with the integrator gain relative to the
/// recent score range (CpiConfig::proportional_k_i, k_i = 1), so that small scores do not meet
/// an integrator of metres (docs/guarantees.md, "A scale-relative integrator gain").
inline CalibratorConfig composition_calibrator_defaults() noexcept {
  CalibratorConfig c;
  c.cpi.proportional_k_i = true;
  c.cpi.k_i = 1.0;
  return c;
}

}  // namespace detail

/// One calibration state of the selected method, with the common API of ConformalPI. Holds the
/// method object by value (std::variant): no virtual dispatch, no allocation after construction.
class Calibrator {
 public:
  /// @throws ConfigError if the selected method's configuration is invalid.
  explicit Calibrator(const CalibratorConfig& config = CalibratorConfig{})
      : method_((config.validate(), config.method)), impl_(make(config)) {}

  CalibratorMethod method() const noexcept { return method_; }

  double q_raw() const noexcept {
    return dispatch(impl_, kInf, [](const auto& c) { return c.q_raw(); });
  }
  /// max(0, q_raw()), paper Eq. "compact_effective_q".
  double q_eff() const noexcept {
    return dispatch(impl_, kInf, [](const auto& c) { return c.q_eff(); });
  }
  std::int64_t steps() const noexcept {
    return dispatch(impl_, std::int64_t{0}, [](const auto& c) { return c.steps(); });
  }
  std::int64_t misses() const noexcept {
    return dispatch(impl_, std::int64_t{0}, [](const auto& c) { return c.misses(); });
  }

  /// Consumes s_k judged against the threshold stored with its forecast (see
  /// ConformalPI::update).
  CalibrationUpdate update(double score, double issued_q_raw) noexcept {
    return dispatch(impl_, rejected(), [&](auto& c) { return c.update(score, issued_q_raw); });
  }
  /// The tau = 1 form, judged against q_raw().
  CalibrationUpdate update(double score) noexcept {
    return dispatch(impl_, rejected(), [&](auto& c) { return c.update(score); });
  }
  void reset() noexcept {
    if (auto* c = std::get_if<ConformalPI>(&impl_)) c->reset();
    if (auto* c = std::get_if<QuantileTracker>(&impl_)) c->reset();
    if (auto* c = std::get_if<AdaptiveConformal>(&impl_)) c->reset();
  }

  /// The complete state of the selected method (persistence; allocates).
  CalibratorStateSnapshot snapshot() const {
    if (const auto* c = std::get_if<ConformalPI>(&impl_)) return c->snapshot();
    if (const auto* c = std::get_if<QuantileTracker>(&impl_)) return c->snapshot();
    if (const auto* c = std::get_if<AdaptiveConformal>(&impl_)) return c->snapshot();
    return CalibratorStateSnapshot{};
  }
  /// Continues the selected method from a saved state. @throws ConfigError when invalid.
  void restore(const CalibratorStateSnapshot& s) {
    if (auto* c = std::get_if<ConformalPI>(&impl_)) c->restore(s);
    if (auto* c = std::get_if<QuantileTracker>(&impl_)) c->restore(s);
    if (auto* c = std::get_if<AdaptiveConformal>(&impl_)) c->restore(s);
  }

  /// The underlying method object, or nullptr when another method is selected (diagnostics).
  const ConformalPI* cpi() const noexcept { return std::get_if<ConformalPI>(&impl_); }
  const QuantileTracker* quantile_tracker() const noexcept {
    return std::get_if<QuantileTracker>(&impl_);
  }
  const AdaptiveConformal* aci() const noexcept { return std::get_if<AdaptiveConformal>(&impl_); }

 private:
  using Impl = std::variant<ConformalPI, QuantileTracker, AdaptiveConformal>;

  static constexpr double kInf = std::numeric_limits<double>::infinity();

  /// Calls f on the method held by `impl` (std::get_if instead of std::visit, which may throw
  /// std::bad_variant_access and so cannot back a noexcept member). `impl` always holds a method
  /// except after a copy assignment that threw (valueless_by_exception); then `fallback` is
  /// returned: +inf thresholds (certify nothing), zero counters, every update rejected.
  template <class V, class R, class F>
  static R dispatch(V& impl, R fallback, F&& f) noexcept {
    if (auto* c = std::get_if<ConformalPI>(&impl)) return f(*c);
    if (auto* c = std::get_if<QuantileTracker>(&impl)) return f(*c);
    if (auto* c = std::get_if<AdaptiveConformal>(&impl)) return f(*c);
    return fallback;
  }

  /// The answer of a valueless calibrator to an update: rejected, state untouched, +inf.
  static CalibrationUpdate rejected() noexcept {
    CalibrationUpdate out;
    out.status = CalibrationStatus::kRejectedBadThreshold;
    out.q_raw = kInf;
    return out;
  }

  static Impl make(const CalibratorConfig& config) {
    switch (config.method) {
      case CalibratorMethod::kQuantileTracker:
        return Impl(std::in_place_type<QuantileTracker>, config.quantile_tracker);
      case CalibratorMethod::kAci:
        return Impl(std::in_place_type<AdaptiveConformal>, config.aci);
      case CalibratorMethod::kCpi:
        break;
    }
    return Impl(std::in_place_type<ConformalPI>, config.cpi);
  }

  CalibratorMethod method_;
  Impl impl_;
};

}  // namespace coconav
