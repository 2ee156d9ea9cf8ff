// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The clearance-violation indicator V_k of paper Eq. "compact_violation".

#include <cmath>
#include <limits>
#include <vector>

#include "coconav/core/types.hpp"

namespace coconav {

/// h_k = min_j c_j(p_k, y_{k,j}) over the given pedestrians (+inf when there are none), metres.
/// NaN when any input is non-finite.
inline double min_clearance(const Vec2& robot_position, double robot_radius_m,
                            const std::vector<PedestrianObservation>& pedestrians) noexcept {
  double h = std::numeric_limits<double>::infinity();
  if (!robot_position.allFinite() || !std::isfinite(robot_radius_m))
    return std::numeric_limits<double>::quiet_NaN();
  for (const PedestrianObservation& ped : pedestrians) {
    if (!ped.position.allFinite() || !std::isfinite(ped.radius_m))
      return std::numeric_limits<double>::quiet_NaN();
    const double c = clearance(robot_position, ped.position, robot_radius_m, ped.radius_m);
    if (c < h) h = c;
  }
  return h;
}

/// V_k = 1{h_k < d_safe} (Eq. compact_violation), with h_k over `pedestrians`, which should be
/// all safety-relevant pedestrians I_k (ground truth in evaluation), not only the tracked ones.
/// Non-finite input counts as a violation: a clearance that cannot be computed cannot be shown
/// to be safe.
inline bool violation(const Vec2& robot_position, double robot_radius,
                      const std::vector<PedestrianObservation>& pedestrians,
                      double d_safe) noexcept {
  const double h = min_clearance(robot_position, robot_radius, pedestrians);
  return !(h >= d_safe);
}

}  // namespace coconav
