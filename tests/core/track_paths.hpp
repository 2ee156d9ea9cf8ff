// SPDX-License-Identifier: MIT
#pragma once

// Track histories built from straight paths, shared by the predictor tests.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"

namespace coconav {
namespace track_paths {

/// Tracks given as one path each (oldest first), all observed at the same steps; ids 1, 2, ...,
/// radius 0.25 m, capacity 16.
inline TrackHistory history_of(const std::vector<std::vector<Vec2>>& paths, int length = 8) {
  TrackHistory h(TrackHistoryConfig{length, 16});
  for (std::size_t k = 0; k < paths.front().size(); ++k) {
    std::vector<PedestrianObservation> frame;
    for (std::size_t i = 0; i < paths.size(); ++i) {
      PedestrianObservation o;
      o.id = static_cast<TrackId>(i + 1);
      o.position = paths[i][k];
      o.radius_m = 0.25;
      frame.push_back(o);
    }
    h.update(static_cast<std::int64_t>(k), frame);
  }
  return h;
}

/// n points from `start`, one `step` apart.
inline std::vector<Vec2> line(Vec2 start, Vec2 step, int n) {
  std::vector<Vec2> out;
  for (int k = 0; k < n; ++k) out.push_back(start + k * step);
  return out;
}

}  // namespace track_paths
}  // namespace coconav
