// SPDX-License-Identifier: MIT
// Unit tests of AdaptiveConformal (ACI) and its NumPy-compatible quantiles.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "coconav/conformal/aci.hpp"

namespace coconav {
namespace conformal_aci_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(AciQuantile, MatchesNumPyHigherAndLinear) {
  // higher: k = ceil((n-1) p). {4,1,3,2} sorted 1,2,3,4; p = 0.5: k = ceil(1.5) = 2 -> 3.
  std::vector<double> x = {4, 1, 3, 2};
  EXPECT_EQ(detail::quantile_higher(x.data(), x.size(), 0.5), 3.0);
  EXPECT_EQ(detail::quantile_higher(x.data(), x.size(), 0.0), 1.0);
  EXPECT_EQ(detail::quantile_higher(x.data(), x.size(), 1.0), 4.0);
  // linear: v = 3 * 0.75 = 2.25, i = 2, g = 0.25 < 0.5: 3 + (4 - 3) * 0.25 = 3.25.
  EXPECT_EQ(detail::quantile_linear(x.data(), x.size(), 0.75), 3.25);
  // v >= n-1: the maximum.
  EXPECT_EQ(detail::quantile_linear(x.data(), x.size(), 1.0), 4.0);
  // g >= 0.5 branch: {10, 0}, p = 0.75: v = 0.75, i = 0, b - d (1 - g) = 10 - 10 * 0.25 = 7.5.
  std::vector<double> y = {10, 0};
  EXPECT_EQ(detail::quantile_linear(y.data(), y.size(), 0.75), 7.5);
  // A single value is its own quantile at every level.
  double one = 2.5;
  EXPECT_EQ(detail::quantile_linear(&one, 1, 0.3), 2.5);
  EXPECT_EQ(detail::quantile_higher(&one, 1, 0.3), 2.5);
}

TEST(AdaptiveConformal, BurnInPhasesAndAdaptationByHand) {
  AciConfig c;
  c.alpha = 0.25;  // ceil(1/alpha) = 4
  c.learning_rate = 0.5;
  c.window_length = 3;
  c.burnin = 5;
  AdaptiveConformal aci(c);
  // k <= 4 consumed: +inf (fewer than ceil(1/alpha) + 1 scores).
  for (double s : {1.0, 2.0, 3.0, 4.0}) {
    EXPECT_EQ(aci.q_raw(), kInf);
    EXPECT_FALSE(aci.update(s).miss);
  }
  EXPECT_EQ(aci.q_raw(), kInf);
  aci.update(5.0);
  // k = 5 <= burnin, 5 > 4: linear 0.75-quantile of {1..5}: v = 4 * 0.75 = 3 -> 4.
  EXPECT_EQ(aci.q_raw(), 4.0);
  EXPECT_EQ(aci.alpha_t(), 0.25);
  // Update number 5 (5 > burnin is false): alpha is not adapted even though 6 > 4 is a miss.
  EXPECT_TRUE(aci.update(6.0).miss);
  EXPECT_EQ(aci.alpha_t(), 0.25);
  // k = 6 > burnin: alpha 0.25 > 1/7; higher 0.75-quantile of the last 3 {4, 5, 6}: k = 2 -> 6.
  EXPECT_EQ(aci.q_raw(), 6.0);
  // 7 > 6: miss, alpha = 0.25 - 0.5 (1 - 0.25) = -0.125 <= 1/8: +inf.
  EXPECT_TRUE(aci.update(7.0).miss);
  EXPECT_EQ(aci.alpha_t(), -0.125);
  EXPECT_EQ(aci.q_raw(), kInf);
  // Covered: alpha = -0.125 + 0.5 * 0.25 = 0 <= 1/9: still +inf.
  EXPECT_FALSE(aci.update(0.0).miss);
  EXPECT_EQ(aci.alpha_t(), 0.0);
  EXPECT_EQ(aci.q_raw(), kInf);
  // Covered: alpha = 0.125 > 1/10: higher 0.875-quantile of {7, 0, 2}: k = ceil(1.75) = 2 -> 7.
  EXPECT_FALSE(aci.update(2.0).miss);
  EXPECT_EQ(aci.alpha_t(), 0.125);
  EXPECT_EQ(aci.q_raw(), 7.0);
  EXPECT_EQ(aci.steps(), 9);
  EXPECT_EQ(aci.misses(), 2);
}

TEST(AdaptiveConformal, AlphaAboveOneGivesTheWindowMinimum) {
  AciConfig c;
  c.alpha = 0.5;
  c.learning_rate = 2.0;
  c.window_length = 10;
  c.burnin = 0;
  AdaptiveConformal aci(c);
  aci.update(3.0);  // update 0 is burn-in; k = 1: alpha 0.5 <= 1/2 -> +inf
  EXPECT_EQ(aci.q_raw(), kInf);
  aci.update(1.0);  // covered: alpha = 0.5 + 2 * 0.5 = 1.5; level 1 - clip(1.5) = 0 -> min
  EXPECT_EQ(aci.alpha_t(), 1.5);
  EXPECT_EQ(aci.q_raw(), 1.0);
  EXPECT_EQ(aci.q_eff(), 1.0);
}

TEST(AdaptiveConformal, BurnInLongerThanWindowStillUsesAllScores) {
  AciConfig c;
  c.alpha = 0.25;
  c.window_length = 2;
  c.burnin = 8;  // storage is max(2, 8) = 8 scores
  AdaptiveConformal aci(c);
  for (double s : {8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0}) aci.update(s);
  // k = 8 <= burnin: linear 0.75-quantile of 1..8: v = 7 * 0.75 = 5.25 -> 6 + 0.25 = 6.25.
  EXPECT_EQ(aci.q_raw(), 6.25);
  aci.update(0.0);
  // k = 9 > burnin: higher 0.75-quantile of the last 2 {4, 0}: k = ceil(0.75) = 1 -> 4.
  EXPECT_EQ(aci.q_raw(), 4.0);
}

TEST(AdaptiveConformal, JudgesAgainstTheIssuedThreshold) {
  AciConfig c;
  c.burnin = 0;
  c.learning_rate = 0.1;
  AdaptiveConformal a(c);
  AdaptiveConformal b(c);
  a.update(1.0);
  b.update(1.0);
  // Update 1 adapts alpha: a miss against 0.5 raises alpha_t, a hit against 2 lowers it.
  EXPECT_TRUE(a.update(1.0, 0.5).miss);
  EXPECT_FALSE(b.update(1.0, 2.0).miss);
  EXPECT_DOUBLE_EQ(a.alpha_t(), 0.1 - 0.1 * 0.9);
  EXPECT_DOUBLE_EQ(b.alpha_t(), 0.1 + 0.1 * 0.1);
}

TEST(AdaptiveConformal, LongRunMissRateNearAlpha) {
  AciConfig c;
  c.alpha = 0.1;
  c.learning_rate = 0.005;
  c.window_length = 200;
  c.burnin = 20;
  AdaptiveConformal aci(c);
  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 1.0);
  const int n = 5000;
  for (int k = 0; k < n; ++k) aci.update(std::fabs(noise(rng)));
  // ACI's long-run miss rate is within (max alpha_t - alpha + gamma)/(gamma T) of alpha; for
  // this stream it is observed within 0.01.
  EXPECT_NEAR(static_cast<double>(aci.misses()) / n, 0.1, 0.01);
}

TEST(AdaptiveConformal, RejectsNonFiniteAndResets) {
  AdaptiveConformal aci;
  for (int k = 0; k < 30; ++k) aci.update(0.1 * k);
  const double q = aci.q_raw();
  EXPECT_EQ(aci.update(std::nan("")).status, CalibrationStatus::kRejectedNonFinite);
  EXPECT_EQ(aci.update(kInf).status, CalibrationStatus::kRejectedNonFinite);
  EXPECT_EQ(aci.update(1.0, std::nan("")).status, CalibrationStatus::kRejectedBadThreshold);
  EXPECT_EQ(aci.q_raw(), q);
  EXPECT_EQ(aci.steps(), 30);
  aci.reset();
  EXPECT_EQ(aci.steps(), 0);
  EXPECT_EQ(aci.q_raw(), kInf);  // ACI starts at +inf
  EXPECT_EQ(aci.alpha_t(), aci.config().alpha);
}

TEST(AciConfig, ValidateNamesTheField) {
  struct Case {
    void (*mutate)(AciConfig&);
    const char* field;
  };
  const Case cases[] = {
      {[](AciConfig& c) { c.alpha = 0.0; }, "AciConfig::alpha"},
      {[](AciConfig& c) { c.alpha = 1.0; }, "AciConfig::alpha"},
      {[](AciConfig& c) { c.learning_rate = -1.0; }, "AciConfig::learning_rate"},
      {[](AciConfig& c) { c.learning_rate = kInf; }, "AciConfig::learning_rate"},
      {[](AciConfig& c) { c.window_length = 0; }, "AciConfig::window_length"},
      {[](AciConfig& c) { c.burnin = -1; }, "AciConfig::burnin"},
  };
  EXPECT_NO_THROW(AciConfig{}.validate());
  for (const Case& k : cases) {
    AciConfig c;
    k.mutate(c);
    try {
      AdaptiveConformal a(c);
      ADD_FAILURE() << "expected ConfigError for " << k.field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), k.field);
    }
  }
}

}  // namespace
}  // namespace conformal_aci_test
}  // namespace coconav
