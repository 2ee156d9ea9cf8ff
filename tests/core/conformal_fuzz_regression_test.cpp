// SPDX-License-Identifier: MIT
// Regressions found by fuzz/fuzz_calibrator.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "coconav/conformal/calibrator.hpp"
#include "coconav/conformal/cpi.hpp"

namespace coconav {
namespace conformal_fuzz_regression_test {
namespace {

TEST(ConformalFuzzRegression, ZeroLearningRateWithOverflowingScoreRangeStaysANumber) {
  // Proportional rate eta = learning_rate x (max - min of the window). With the scores -max and
  // +max the range overflows to +inf, and learning_rate = 0 made eta = 0 x inf = NaN, hence
  // P and q_raw NaN. Now eta = 0: the thresholds stay at the initial one.
  constexpr double kMax = std::numeric_limits<double>::max();
  CpiConfig c;
  c.learning_rate = 0.0;
  c.proportional_lr = true;
  c.k_i = 0.0;  // no integrator: q_raw = P exactly
  c.initial_threshold = 0.5;
  ConformalPI cpi(c);
  cpi.update(-kMax);
  cpi.update(kMax);
  const CalibrationUpdate u = cpi.update(1.0);  // eta over the window {-max, +max}
  EXPECT_TRUE(u.ok());
  EXPECT_FALSE(std::isnan(u.q_raw));
  EXPECT_EQ(cpi.q_raw(), 0.5);  // eta = 0 every time: P never moves
  // The same through the run-time selected calibrator (P control).
  CalibratorConfig cc;
  cc.method = CalibratorMethod::kQuantileTracker;
  cc.quantile_tracker.learning_rate = 0.0;
  Calibrator q(cc);
  q.update(-kMax);
  q.update(kMax);
  EXPECT_FALSE(std::isnan(q.update(2.0).q_raw));
  EXPECT_FALSE(std::isnan(q.q_eff()));
}

TEST(ConformalFuzzRegression, OverflowingScoreRangeGivesAFiniteStep) {
  // learning_rate > 0 with the same window: eta is the largest finite double, P stays finite.
  constexpr double kMax = std::numeric_limits<double>::max();
  CpiConfig c;
  c.learning_rate = 0.3;
  c.k_i = 0.0;
  ConformalPI cpi(c);
  cpi.update(-kMax);
  cpi.update(kMax);
  cpi.update(1.0);
  EXPECT_TRUE(std::isfinite(cpi.proportional_part()));
  EXPECT_FALSE(std::isnan(cpi.q_raw()));
}

TEST(ConformalFuzzRegression, AciLinearQuantileOfExtremeScoresStaysANumber) {
  // The burn-in threshold is NumPy's "linear" quantile a + (b - a) g. With the scores -max and
  // +max, b - a overflowed to +inf and g = 0 gave inf x 0 = NaN.
  constexpr double kMax = std::numeric_limits<double>::max();
  double x[2] = {-kMax, kMax};
  EXPECT_EQ(detail::quantile_linear(x, 2, 0.0), -kMax);  // g = 0: the lower order statistic
  double y[2] = {-kMax, kMax};
  EXPECT_FALSE(std::isnan(detail::quantile_linear(y, 2, 0.3)));
  // Through the calibrator: alpha = 0.4 (ceil(1/alpha) = 3), burn-in 10, so the fourth update
  // issues the linear 0.6-quantile of four scores, v = 1.8, between -max and +max.
  AciConfig c;
  c.alpha = 0.4;
  c.burnin = 10;
  AdaptiveConformal aci(c);
  for (const double s : {-kMax, -kMax, kMax, kMax}) EXPECT_FALSE(std::isnan(aci.update(s).q_raw));
  EXPECT_FALSE(std::isnan(aci.q_eff()));
}

}  // namespace
}  // namespace conformal_fuzz_regression_test
}  // namespace coconav
