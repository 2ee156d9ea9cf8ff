// SPDX-License-Identifier: MIT
#pragma once

// Shared scenes of the MPC tests (test-only header).

#include <cmath>
#include <random>
#include <vector>

#include "coconav/core/types.hpp"

namespace coconav {
namespace testing {

/// A pedestrian crossing the robot's straight path from below: at tau it is at
/// (1.6, -1.2 + 0.1 tau) (0.5 m/s, dt 0.2 s), radius 0.25 m.
inline Forecast crossing_forecast(int horizon) {
  Forecast f(horizon, 4);
  const int j = f.add(7, 0.25);
  for (int tau = 1; tau <= horizon; ++tau) f.at(j, tau) = Vec2(1.6, -1.2 + 0.1 * tau);
  return f;
}

/// `n` pedestrians on a ring of radius 3 m around (3, 0), walking towards the centre at 0.4 m/s
/// with seeded jitter; used for timings and allocation checks.
inline Forecast crowd_forecast(int horizon, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  Forecast f(horizon, n);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n + jitter(rng);
    const Vec2 start = Vec2(3.0, 0.0) + 3.0 * Vec2(std::cos(a), std::sin(a));
    const Vec2 vel = -0.4 * 0.2 * Vec2(std::cos(a), std::sin(a));
    const int j = f.add(i, 0.25);
    for (int tau = 1; tau <= horizon; ++tau) f.at(j, tau) = start + tau * vel;
  }
  return f;
}

}  // namespace testing
}  // namespace coconav
