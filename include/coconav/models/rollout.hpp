// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Roll-out of a control sequence through a dynamics model (Algorithm 1, "Rollout(x_k, U)").

#include <Eigen/Core>

#include "coconav/core/types.hpp"
#include "coconav/models/dynamics.hpp"

namespace coconav {

/// Rolls `controls` (nu x H, column-major, contiguous: control t at controls + nu t) out from
/// `x0` and writes states, controls and positions into `out`, which must already be sized by
/// `out.resize(H, nx, nu)`. Limits are whatever `dyn.step()` enforces; `out.controls` holds the
/// commands as given. Returns false, leaving `out` untouched, when the sizes of `out` do not
/// match (H taken from `out`). No allocation.
template <class D>
bool rollout(const D& dyn, const double* x0, const double* controls, Rollout& out) noexcept {
  static_assert(is_dynamics_v<D>, "D must satisfy the dynamics contract (models/dynamics.hpp)");
  constexpr int nx = D::kStateSize;
  constexpr int nu = D::kControlSize;
  const int horizon = out.horizon();
  if (out.states.rows() != nx || out.states.cols() != horizon + 1 || out.controls.rows() != nu ||
      static_cast<int>(out.positions.size()) != horizon + 1)
    return false;
  for (int i = 0; i < nx; ++i) out.states(i, 0) = x0[i];
  for (int t = 0; t < horizon; ++t) {
    for (int i = 0; i < nu; ++i) out.controls(i, t) = controls[nu * t + i];
    dyn.template step<double>(out.states.col(t).data(), out.controls.col(t).data(),
                              out.states.col(t + 1).data());
  }
  for (int t = 0; t <= horizon; ++t) {
    out.positions[static_cast<std::size_t>(t)] =
        dyn.template position<double>(out.states.col(t).data());
  }
  return true;
}

/// As above with `controls` an nu x H matrix; returns false on any size mismatch.
template <class D>
bool rollout(const D& dyn, const double* x0, const Eigen::MatrixXd& controls,
             Rollout& out) noexcept {
  if (controls.rows() != D::kControlSize || controls.cols() != out.horizon()) return false;
  return rollout(dyn, x0, controls.data(), out);
}

}  // namespace coconav
