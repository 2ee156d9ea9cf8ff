// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The default parameters of every calibrator, in one place.
///
/// Scores are metres (the joint score s_k^tau of the scoring stage: the stacked Euclidean norm of
/// the per-pedestrian forecast errors, paper Eq. "compact_joint_score"). The values below are
/// starting points for a planner running at 2.5-10 Hz with a horizon of a few seconds; tune
/// them on logged scores with the `coconav_calibrate` app (docs/calibration.md).

#include <cstdint>

namespace coconav {
namespace calibration_defaults {

/// Target long-run miscoverage delta (the paper's delta; the reference code calls it alpha).
inline constexpr double kAlpha = 0.1;

/// CPI / quantile tracker: base learning rate. With the proportional rate (default) the step is
/// kLearningRate x (score range over the last kLrWindow scores), so it is unitless; 0.3 moves
/// the threshold by 0.3 x 0.9 of the recent range after a miss and 0.3 x 0.1 after a hit.
/// 0.3 (with kKI = 5) is the one parameter set that keeps every horizon within +/-0.02 of the
/// target coverage on the ETH, HOTEL and ZARA1 scenes (docs/eth_ucy_calibration.md).
inline constexpr double kLearningRate = 0.3;
inline constexpr bool kProportionalLr = true;
/// Window W (scores) of the proportional rate; 100 steps = 20 s at 5 Hz.
inline constexpr int kLrWindow = 100;

/// CPI integrator saturation constant C_sat (unitless). 1.0 is the value the reference quantile
/// tracker hard-codes; the integrator then saturates to +inf once the excess miss count
/// G_{k-1} reaches a_k = (pi/2) C_sat (k+1)/log(k+1) (>= 4.29 for every k >= 1).
inline constexpr double kCSat = 1.0;
/// CPI integrator gain K_I, metres (scales the tan-shaped correction of the threshold).
inline constexpr double kKI = 5.0;
/// Threshold issued before the first score of a horizon matures, metres (the reference starts at
/// q_0 = 0). See docs/calibration.md for what it means for safety.
inline constexpr double kInitialThreshold = 0.0;

/// ACI (Gibbs & Candes) step size on alpha_t (their default gamma).
inline constexpr double kAciLearningRate = 0.005;
/// ACI score window (the reference's default 10'000'000 is meant for offline studies; 500 steps
/// = 100 s at 5 Hz keeps the per-update selection cheap).
inline constexpr std::int64_t kAciWindowLength = 500;
/// ACI burn-in (steps with the plain empirical quantile, or +inf while fewer than ceil(1/alpha)
/// scores exist).
inline constexpr std::int64_t kAciBurnin = 20;

}  // namespace calibration_defaults
}  // namespace coconav
