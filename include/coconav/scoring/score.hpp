// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Per-pedestrian forecast errors and the joint nonconformity score that the conformal
/// calibrators consume (paper Eqs. "compact_individual_error", "compact_joint_score").

#include <cmath>

#include "coconav/core/types.hpp"

namespace coconav {

/// How the per-pedestrian errors d_{k,j}^tau of one horizon combine into s_k^tau.
enum class JointScore {
  kStacked,  ///< ||col_j z_j||_2 = sqrt(sum_j d_j^2): the paper's default (Eq. compact_joint_score)
  kMax,      ///< max_j d_j: per-pedestrian balls (the score of ACP-MPC baselines)
};

inline const char* to_string(JointScore s) noexcept {
  return s == JointScore::kMax ? "max" : "stacked";
}

/// d_{k,j}^{tau,pred} = ||y_{k,j} - yhat_{k-tau,j}^tau||_2 in metres (Eq.
/// compact_individual_error).
inline double individual_error(const Vec2& observed, const Vec2& forecast) noexcept {
  return (observed - forecast).norm();
}

/// Joint score s_k^tau of `n` per-pedestrian errors (metres, each >= 0).
///
/// Both kinds satisfy score dominance d_j <= s (Eq. compact_score_dominance) exactly in floating
/// point: the stacked norm is computed as m * sqrt(sum (d_j / m)^2) with m = max_j d_j, so the
/// largest term is exactly 1, the sum is >= 1 and the result is >= m (this scaling also avoids
/// overflow and underflow). Returns 0 for n <= 0 (an empty norm; callers decide whether an
/// empty set is a score at all — the forecast archive reports it as unavailable). A NaN error
/// makes the result NaN, so it is rejected downstream rather than silently covered; +inf gives
/// +inf.
inline double joint_score(const double* errors, int n, JointScore kind) noexcept {
  if (n <= 0) return 0.0;
  double m = 0.0;
  bool nan = false;
  for (int j = 0; j < n; ++j) {
    const double d = std::fabs(errors[j]);
    if (std::isnan(d)) nan = true;
    if (d > m) m = d;
  }
  if (nan) return std::nan("");
  if (kind == JointScore::kMax || m == 0.0 || std::isinf(m)) return m;
  double sum = 0.0;
  for (int j = 0; j < n; ++j) {
    const double r = std::fabs(errors[j]) / m;
    sum += r * r;
  }
  const double s = m * std::sqrt(sum);
  return s < m ? m : s;  // guards dominance against any rounding below m
}

}  // namespace coconav
