// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The finite-sample remainder r_T of Proposition 1 (paper Eq. "compact_cpi_bound").

#include <cmath>
#include <cstdint>
#include <limits>

namespace coconav {

/// a_t = (pi C_sat / 2) (t + 1) / log(t + 1), defined for t >= 1 (Proposition 1).
inline double cpi_saturation_level(std::int64_t t, double c_sat) noexcept {
  const double x = static_cast<double>(t) + 1.0;
  return 0.5 * 3.14159265358979323846 * c_sat * x / std::log(x);
}

/// r_T = (max_{1<=i<=T-1} a_i + 3) / T, for T >= 2 (Proposition 1); +inf for T < 2 or a
/// non-positive or non-finite C_sat (no bound is available then).
///
/// The running maximum needs no loop: x / log x decreases on (1, e) and increases on (e, inf),
/// so over the integers 1..T-1 its maximum is at i = 1 or at i = T-1.
inline double cpi_remainder(std::int64_t T, double c_sat) noexcept {
  if (T < 2 || !(c_sat > 0.0) || !std::isfinite(c_sat))
    return std::numeric_limits<double>::infinity();
  const double a1 = cpi_saturation_level(1, c_sat);
  const double a_last = cpi_saturation_level(T - 1, c_sat);
  const double a_bar = a1 > a_last ? a1 : a_last;
  return (a_bar + 3.0) / static_cast<double>(T);
}

}  // namespace coconav
