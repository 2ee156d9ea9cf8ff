// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Planar double integrator: a second model that shows the dynamics contract is not tied to the
/// unicycle (holonomic robot commanded in acceleration).

#include <Eigen/Core>
#include <cmath>

#include "coconav/core/error.hpp"
#include "coconav/models/dynamics.hpp"

namespace coconav {

struct DoubleIntegratorConfig {
  double dt_s = 0.2;        ///< step length, seconds, > 0
  double a_max_mps2 = 1.0;  ///< per-axis acceleration bound |a_x|, |a_y|, m/s^2, > 0

  /// @throws ConfigError naming the first invalid field.
  void validate() const {
    detail::require(std::isfinite(dt_s) && dt_s > 0.0, "DoubleIntegratorConfig::dt_s",
                    "must be finite and > 0");
    detail::require(std::isfinite(a_max_mps2) && a_max_mps2 > 0.0,
                    "DoubleIntegratorConfig::a_max_mps2", "must be finite and > 0");
  }
};

/// State x = (x, y, vx, vy) (metres, m/s), control u = (ax, ay) (m/s^2) in the box
/// [-a_max, a_max]^2. One step (exact for a constant acceleration over dt):
///   a = clamp(u, -a_max, a_max) per axis
///   p' = p + v dt + a dt^2 / 2,   v' = v + a dt
class DoubleIntegrator {
 public:
  static constexpr int kStateSize = 4;
  static constexpr int kControlSize = 2;
  static constexpr int kX = 0, kY = 1, kVx = 2, kVy = 3;
  static constexpr int kAx = 0, kAy = 1;

  /// @throws ConfigError if `config` is invalid.
  explicit DoubleIntegrator(const DoubleIntegratorConfig& config = DoubleIntegratorConfig{})
      : config_(config) {
    config_.validate();
  }

  const DoubleIntegratorConfig& config() const noexcept { return config_; }
  double dt() const noexcept { return config_.dt_s; }

  /// The acceleration step() applies: `u` clamped to the box.
  template <typename T>
  void applied_control(const T* /*x*/, const T* u, T* u_applied) const {
    const T a(config_.a_max_mps2);
    u_applied[kAx] = detail::clamp(u[kAx], T(-a), a);
    u_applied[kAy] = detail::clamp(u[kAy], T(-a), a);
  }

  /// One step of dt seconds (see the class comment). `x_next` must not alias `x` or `u`.
  template <typename T>
  void step(const T* x, const T* u, T* x_next) const {
    T a[kControlSize];
    applied_control(x, u, a);
    const T dt(config_.dt_s);
    const T half_dt2(0.5 * config_.dt_s * config_.dt_s);
    x_next[kX] = x[kX] + x[kVx] * dt + a[kAx] * half_dt2;
    x_next[kY] = x[kY] + x[kVy] * dt + a[kAy] * half_dt2;
    x_next[kVx] = x[kVx] + a[kAx] * dt;
    x_next[kVy] = x[kVy] + a[kAy] * dt;
  }

  template <typename T>
  Eigen::Matrix<T, 2, 1> position(const T* x) const {
    return Eigen::Matrix<T, 2, 1>(x[kX], x[kY]);
  }

  double control_lower(int /*i*/) const noexcept { return -config_.a_max_mps2; }
  double control_upper(int /*i*/) const noexcept { return config_.a_max_mps2; }

  /// Per axis, the largest deceleration towards rest that does not overshoot zero velocity:
  /// a = clamp(-v / dt, -a_max, a_max).
  void stop_control(const double* x, double* u) const noexcept {
    const double a = config_.a_max_mps2;
    u[kAx] = detail::clamp(-x[kVx] / config_.dt_s, -a, a);
    u[kAy] = detail::clamp(-x[kVy] / config_.dt_s, -a, a);
  }

 private:
  DoubleIntegratorConfig config_;
};

static_assert(is_dynamics_v<DoubleIntegrator>, "DoubleIntegrator must satisfy the contract");
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
static_assert(DynamicsModel<DoubleIntegrator>);
#endif

}  // namespace coconav
