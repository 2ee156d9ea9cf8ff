// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Check a user's dynamics model against the contract's differentiability requirement: the
/// Jacobian of step() obtained with ceres::Jet is compared with central finite differences.

#include <ceres/jet.h>

#include <algorithm>
#include <cmath>

#include "coconav/models/dynamics.hpp"

namespace coconav {

/// Result of `check_dynamics_jacobian()`.
struct DynamicsCheckResult {
  double max_abs_error = 0.0;  ///< max |J_jet - J_num| over all entries of d x_next / d(x, u)
  double max_rel_error = 0.0;  ///< max |J_jet - J_num| / max(1, |J_num|)
  bool finite = true;          ///< false when step() produced a non-finite value or derivative
  /// True when finite and max_rel_error <= tolerance.
  bool ok(double tolerance = 1e-6) const noexcept { return finite && max_rel_error <= tolerance; }
};

/// Compares the autodiff Jacobian of `dyn.step()` at (x, u) with central differences using the
/// step `h * max(1, |v|)` per coordinate v. Points on a kink of the model (a clamp switching
/// inside [v - h, v + h]) legitimately disagree; choose points away from the limits.
template <class D>
DynamicsCheckResult check_dynamics_jacobian(const D& dyn, const double* x, const double* u,
                                            double h = 1e-6) {
  static_assert(is_dynamics_v<D>, "D must satisfy the dynamics contract (models/dynamics.hpp)");
  constexpr int nx = D::kStateSize;
  constexpr int nu = D::kControlSize;
  constexpr int n = nx + nu;
  using Jet = ceres::Jet<double, n>;
  Jet xj[nx], uj[nu], xn[nx];
  for (int i = 0; i < nx; ++i) xj[i] = Jet(x[i], i);
  for (int i = 0; i < nu; ++i) uj[i] = Jet(u[i], nx + i);
  dyn.template step<Jet>(xj, uj, xn);

  DynamicsCheckResult result;
  double z[n], zp[n], zm[n], fp[nx], fm[nx];
  for (int i = 0; i < nx; ++i) z[i] = x[i];
  for (int i = 0; i < nu; ++i) z[nx + i] = u[i];
  for (int c = 0; c < n; ++c) {
    std::copy(z, z + n, zp);
    std::copy(z, z + n, zm);
    const double hc = h * std::max(1.0, std::abs(z[c]));
    zp[c] += hc;
    zm[c] -= hc;
    dyn.template step<double>(zp, zp + nx, fp);
    dyn.template step<double>(zm, zm + nx, fm);
    for (int r = 0; r < nx; ++r) {
      const double numeric = (fp[r] - fm[r]) / (2.0 * hc);
      const double analytic = xn[r].v[c];
      if (!std::isfinite(numeric) || !std::isfinite(analytic) || !std::isfinite(xn[r].a)) {
        result.finite = false;
        continue;
      }
      const double err = std::abs(analytic - numeric);
      result.max_abs_error = std::max(result.max_abs_error, err);
      result.max_rel_error = std::max(result.max_rel_error, err / std::max(1.0, std::abs(numeric)));
    }
  }
  return result;
}

}  // namespace coconav
