// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Unicycle with velocity and acceleration limits, the robot model of the paper (u = (v, omega)).

#include <Eigen/Core>
#include <cmath>

#include "coconav/core/error.hpp"
#include "coconav/models/dynamics.hpp"

namespace coconav {

/// Limits of the unicycle. All limits are enforced inside `Unicycle::step()`.
struct UnicycleConfig {
  double dt_s = 0.2;              ///< step length, seconds, > 0
  double v_min_mps = 0.0;         ///< lowest forward speed, m/s (0: no reversing)
  double v_max_mps = 1.0;         ///< highest forward speed, m/s, >= v_min_mps
  double omega_max_radps = 1.0;   ///< |omega| bound, rad/s, > 0
  double a_max_mps2 = 1.0;        ///< |dv/dt| bound, m/s^2, > 0
  double alpha_max_radps2 = 2.0;  ///< |domega/dt| bound, rad/s^2, > 0

  /// @throws ConfigError naming the first invalid field.
  void validate() const {
    detail::require(std::isfinite(dt_s) && dt_s > 0.0, "UnicycleConfig::dt_s",
                    "must be finite and > 0");
    detail::require(std::isfinite(v_min_mps), "UnicycleConfig::v_min_mps", "must be finite");
    detail::require(std::isfinite(v_max_mps) && v_max_mps >= v_min_mps, "UnicycleConfig::v_max_mps",
                    "must be finite and >= v_min_mps");
    detail::require(std::isfinite(omega_max_radps) && omega_max_radps > 0.0,
                    "UnicycleConfig::omega_max_radps", "must be finite and > 0");
    detail::require(std::isfinite(a_max_mps2) && a_max_mps2 > 0.0, "UnicycleConfig::a_max_mps2",
                    "must be finite and > 0");
    detail::require(std::isfinite(alpha_max_radps2) && alpha_max_radps2 > 0.0,
                    "UnicycleConfig::alpha_max_radps2", "must be finite and > 0");
  }
};

/// Unicycle with state x = (x, y, theta, v, omega) (metres, radians, m/s, rad/s) and control
/// u = (v_cmd, omega_cmd) (m/s, rad/s). theta is not wrapped (it stays continuous along a
/// roll-out).
///
/// One step of dt (see docs/models.md):
///   v'     = clamp(v + clamp(v_cmd - v, -a_max dt, a_max dt), v_min, v_max)
///   omega' = clamp(omega + clamp(omega_cmd - omega, -alpha_max dt, alpha_max dt), -omega_max,
///                  omega_max)
///   x'     = x + v' dt cos(theta + omega' dt / 2)       (midpoint integration)
///   y'     = y + v' dt sin(theta + omega' dt / 2)
///   theta' = theta + omega' dt
/// The acceleration limit clamps the per-step change of the velocity towards the command, then the
/// velocity bounds clamp the result; the new velocities are applied over the whole step.
class Unicycle {
 public:
  static constexpr int kStateSize = 5;
  static constexpr int kControlSize = 2;
  static constexpr int kX = 0, kY = 1, kTheta = 2, kV = 3, kOmega = 4;
  static constexpr int kVCmd = 0, kOmegaCmd = 1;

  /// @throws ConfigError if `config` is invalid.
  explicit Unicycle(const UnicycleConfig& config = UnicycleConfig{}) : config_(config) {
    config_.validate();
  }

  const UnicycleConfig& config() const noexcept { return config_; }
  double dt() const noexcept { return config_.dt_s; }

  /// Velocities (v', omega') actually applied for command `u` from state `x` (the two clamps).
  template <typename T>
  void applied_control(const T* x, const T* u, T* u_applied) const {
    const double dt = config_.dt_s;
    const T dv_max(config_.a_max_mps2 * dt);
    const T dw_max(config_.alpha_max_radps2 * dt);
    u_applied[kVCmd] =
        detail::clamp(T(x[kV] + detail::clamp(T(u[kVCmd] - x[kV]), T(-dv_max), dv_max)),
                      T(config_.v_min_mps), T(config_.v_max_mps));
    u_applied[kOmegaCmd] =
        detail::clamp(T(x[kOmega] + detail::clamp(T(u[kOmegaCmd] - x[kOmega]), T(-dw_max), dw_max)),
                      T(-config_.omega_max_radps), T(config_.omega_max_radps));
  }

  /// One step of dt seconds (see the class comment). `x_next` must not alias `x` or `u`.
  template <typename T>
  void step(const T* x, const T* u, T* x_next) const {
    using std::cos;
    using std::sin;
    T w[kControlSize];
    applied_control(x, u, w);
    const T dt(config_.dt_s);
    const T heading = x[kTheta] + w[kOmegaCmd] * dt * T(0.5);
    x_next[kX] = x[kX] + w[kVCmd] * dt * cos(heading);
    x_next[kY] = x[kY] + w[kVCmd] * dt * sin(heading);
    x_next[kTheta] = x[kTheta] + w[kOmegaCmd] * dt;
    x_next[kV] = w[kVCmd];
    x_next[kOmega] = w[kOmegaCmd];
  }

  template <typename T>
  Eigen::Matrix<T, 2, 1> position(const T* x) const {
    return Eigen::Matrix<T, 2, 1>(x[kX], x[kY]);
  }

  /// Box U: v_cmd in [v_min, v_max], omega_cmd in [-omega_max, omega_max].
  double control_lower(int i) const noexcept {
    return i == kVCmd ? config_.v_min_mps : -config_.omega_max_radps;
  }
  double control_upper(int i) const noexcept {
    return i == kVCmd ? config_.v_max_mps : config_.omega_max_radps;
  }

  /// Commands zero speed (or v_min when v_min > 0, the slowest the robot can go) and zero turn
  /// rate; step() then decelerates at a_max / alpha_max, the fastest the limits allow.
  void stop_control(const double* /*x*/, double* u) const noexcept {
    u[kVCmd] = config_.v_min_mps > 0.0 ? config_.v_min_mps
                                       : (config_.v_max_mps < 0.0 ? config_.v_max_mps : 0.0);
    u[kOmegaCmd] = 0.0;
  }

 private:
  UnicycleConfig config_;
};

static_assert(is_dynamics_v<Unicycle>, "Unicycle must satisfy the dynamics contract");
static_assert(has_applied_control_v<Unicycle>, "Unicycle provides applied_control");
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
static_assert(DynamicsModel<Unicycle>);
#endif

}  // namespace coconav
