// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// A calibrator whose method (CPI, quantile tracker or ACI) is chosen at run time.

#include <cstdint>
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

/// One calibration state of the selected method, with the common API of ConformalPI. Holds the
/// method object by value (std::variant): no virtual dispatch, no allocation after construction.
class Calibrator {
 public:
  /// @throws ConfigError if the selected method's configuration is invalid.
  explicit Calibrator(const CalibratorConfig& config = CalibratorConfig{})
      : method_((config.validate(), config.method)), impl_(make(config)) {}

  CalibratorMethod method() const noexcept { return method_; }

  double q_raw() const noexcept {
    return std::visit([](const auto& c) { return c.q_raw(); }, impl_);
  }
  /// max(0, q_raw()), paper Eq. "compact_effective_q".
  double q_eff() const noexcept {
    return std::visit([](const auto& c) { return c.q_eff(); }, impl_);
  }
  std::int64_t steps() const noexcept {
    return std::visit([](const auto& c) { return c.steps(); }, impl_);
  }
  std::int64_t misses() const noexcept {
    return std::visit([](const auto& c) { return c.misses(); }, impl_);
  }

  /// Consumes s_k judged against the threshold stored with its forecast (see
  /// ConformalPI::update).
  CalibrationUpdate update(double score, double issued_q_raw) noexcept {
    return std::visit([&](auto& c) { return c.update(score, issued_q_raw); }, impl_);
  }
  /// The tau = 1 form, judged against q_raw().
  CalibrationUpdate update(double score) noexcept {
    return std::visit([&](auto& c) { return c.update(score); }, impl_);
  }
  void reset() noexcept {
    std::visit([](auto& c) { c.reset(); }, impl_);
  }

  /// The underlying method object, or nullptr when another method is selected (diagnostics).
  const ConformalPI* cpi() const noexcept { return std::get_if<ConformalPI>(&impl_); }
  const QuantileTracker* quantile_tracker() const noexcept {
    return std::get_if<QuantileTracker>(&impl_);
  }
  const AdaptiveConformal* aci() const noexcept { return std::get_if<AdaptiveConformal>(&impl_); }

 private:
  using Impl = std::variant<ConformalPI, QuantileTracker, AdaptiveConformal>;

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
