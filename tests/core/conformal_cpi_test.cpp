// SPDX-License-Identifier: MIT
// Unit tests of ConformalPI, QuantileTracker and Calibrator (paper Section IV-B).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "coconav/conformal/calibrator.hpp"
#include "coconav/conformal/cpi.hpp"
#include "coconav/conformal/quantile_tracker.hpp"

namespace coconav {
namespace conformal_cpi_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

CpiConfig small_config() {
  CpiConfig c;
  c.alpha = 0.25;
  c.learning_rate = 0.5;
  c.proportional_lr = false;
  c.c_sat = 2.0;
  c.k_i = 1.0;
  c.initial_threshold = 0.0;
  return c;
}

TEST(ConformalPI, FirstThreeUpdatesByHand) {
  ConformalPI cpi(small_config());
  EXPECT_EQ(cpi.q_raw(), 0.0);  // q_0 = P_0 = initial_threshold
  EXPECT_EQ(cpi.steps(), 0);

  // k = 0, s = 1 > q_0 = 0: miss. P_1 = 0 - 0.5 * (-(1 - 0.25)) = 0.375.
  // G_{-1} = 0 - 0 * 0.25 = 0 and log(1) = 0, so I_1 = 0: q_1 = 0.375.
  CalibrationUpdate u = cpi.update(1.0);
  EXPECT_TRUE(u.ok());
  EXPECT_TRUE(u.miss);
  EXPECT_EQ(u.q_raw, 0.375);
  EXPECT_EQ(cpi.integrator_part(), 0.0);

  // k = 1, s = 0 <= 0.375: covered. P_2 = 0.375 - 0.5 * 0.25 = 0.25.
  // G_0 = 1 - 1 * 0.25 = 0.75; I_2 = tan(0.75 log 2 / (2 * 2)) = tan(0.12997) = 0.13071.
  u = cpi.update(0.0);
  EXPECT_FALSE(u.miss);
  EXPECT_EQ(cpi.proportional_part(), 0.25);
  EXPECT_DOUBLE_EQ(cpi.integrator_part(), std::tan(0.75 * std::log(2.0) / 4.0));
  EXPECT_NEAR(cpi.q_raw(), 0.38071, 1e-5);

  // k = 2, s = 2 > 0.38071: miss. P_3 = 0.25 + 0.375 = 0.625.
  // G_1 = 1 - 2 * 0.25 = 0.5; I_3 = tan(0.5 log 3 / (2 * 3)) = tan(0.091551) = 0.091808.
  u = cpi.update(2.0);
  EXPECT_TRUE(u.miss);
  EXPECT_EQ(cpi.proportional_part(), 0.625);
  EXPECT_DOUBLE_EQ(cpi.q_raw(), 0.625 + std::tan(0.5 * std::log(3.0) / 6.0));
  EXPECT_EQ(cpi.steps(), 3);
  EXPECT_EQ(cpi.misses(), 2);
  // G_2 = 2 - 3 * 0.25 = 1.25 is the argument of the next update.
  EXPECT_DOUBLE_EQ(cpi.excess_misses(), 1.25);
}

TEST(ConformalPI, ProportionalRateUsesTheLastWScoresExcludingTheCurrent) {
  CpiConfig c;
  c.alpha = 0.1;
  c.learning_rate = 0.1;
  c.proportional_lr = true;
  c.lr_window = 2;
  c.k_i = 0.0;
  ConformalPI cpi(c);
  // Every score below is a miss (q stays under it), so each step adds eta_k * 0.9.
  // eta_0 = 0.1 (no past score);                     P_1 = 0.09
  cpi.update(1.0);
  EXPECT_DOUBLE_EQ(cpi.q_raw(), 0.09);
  // eta_1 = 0.1 * range{1} = 0;                      P_2 = 0.09
  cpi.update(3.0);
  EXPECT_DOUBLE_EQ(cpi.q_raw(), 0.09);
  // eta_2 = 0.1 * range{1, 3} = 0.2;                 P_3 = 0.09 + 0.18 = 0.27
  cpi.update(2.0);
  EXPECT_DOUBLE_EQ(cpi.q_raw(), 0.27);
  // eta_3 = 0.1 * range{3, 2} = 0.1 (1 left the window); P_4 = 0.27 + 0.09 = 0.36
  cpi.update(10.0);
  EXPECT_DOUBLE_EQ(cpi.q_raw(), 0.36);
  // eta_4 = 0.1 * range{2, 10} = 0.8; s = 0 is covered: P_5 = 0.36 - 0.8 * 0.1 = 0.28
  EXPECT_FALSE(cpi.update(0.0).miss);
  EXPECT_DOUBLE_EQ(cpi.q_raw(), 0.28);
}

TEST(ConformalPI, FixedRateWhenProportionalIsOff) {
  CpiConfig c;
  c.alpha = 0.1;
  c.learning_rate = 0.2;
  c.proportional_lr = false;
  c.k_i = 0.0;
  ConformalPI cpi(c);
  // Miss, miss, covered: 0 + 0.18 + 0.18 - 0.02 = 0.34 regardless of the score sizes.
  cpi.update(100.0);
  cpi.update(50.0);
  cpi.update(-3.0);
  EXPECT_DOUBLE_EQ(cpi.q_raw(), 0.34);
}

TEST(ConformalPI, TieCountsAsCovered) {
  ConformalPI cpi(small_config());
  EXPECT_FALSE(cpi.update(0.0).miss);  // s = q_0 = 0
  const double q = cpi.q_raw();
  EXPECT_FALSE(cpi.update(q, q).miss);
  EXPECT_TRUE(cpi.update(std::nextafter(q, kInf), q).miss);
}

TEST(ConformalPI, JudgesAgainstTheIssuedThreshold) {
  ConformalPI a(small_config());
  ConformalPI b(small_config());
  // Same score, different stored thresholds: only the coverage decision differs.
  EXPECT_TRUE(a.update(1.0, 0.5).miss);
  EXPECT_FALSE(b.update(1.0, 1.5).miss);
  EXPECT_EQ(a.q_raw(), 0.375);   // 0 + 0.5 * 0.75
  EXPECT_EQ(b.q_raw(), -0.125);  // 0 - 0.5 * 0.25
  // +inf issued covers any finite score; -inf misses it.
  EXPECT_FALSE(a.update(1e300, kInf).miss);
  EXPECT_TRUE(a.update(-1e300, -kInf).miss);
}

TEST(ConformalPI, UpdateWithoutThresholdEqualsUpdateWithCurrentThreshold) {
  std::mt19937 rng(7);
  std::exponential_distribution<double> score(1.0);
  ConformalPI a(CpiConfig{});
  ConformalPI b(CpiConfig{});
  for (int k = 0; k < 500; ++k) {
    const double s = score(rng);
    const CalibrationUpdate ua = a.update(s);
    const CalibrationUpdate ub = b.update(s, b.q_raw());
    ASSERT_EQ(ua.miss, ub.miss);
    ASSERT_EQ(ua.q_raw, ub.q_raw);
  }
}

TEST(ConformalPI, SaturatesToPlusInfinityAndBackWithoutNaN) {
  CpiConfig c = small_config();
  c.c_sat = 0.01;  // a_k = (pi/2) 0.01 (k+1)/log(k+1): a_1 = 0.045
  ConformalPI cpi(c);
  cpi.update(1.0);  // miss at k = 0; G_0 = 1 - 0.25 = 0.75
  cpi.update(1.0);  // k = 1: I_2 = tan~(0.75 log 2 / (0.01 * 2)) = tan~(26) = +inf
  EXPECT_EQ(cpi.q_raw(), kInf);
  EXPECT_EQ(cpi.q_eff(), kInf);
  EXPECT_FALSE(cpi.update(1e300).miss);  // +inf covers every finite score
  EXPECT_FALSE(std::isnan(cpi.q_raw()));
}

TEST(ConformalPI, SaturatesToMinusInfinityWhenOverCovering) {
  CpiConfig c = small_config();
  c.c_sat = 0.01;
  c.initial_threshold = 10.0;
  ConformalPI cpi(c);
  // k = 0, 1 covered: G_0 = -0.25, I_2 = tan~(-0.25 log 2 / 0.02) = tan~(-8.7) = -inf.
  cpi.update(0.0);
  cpi.update(0.0);
  EXPECT_EQ(cpi.q_raw(), -kInf);
  EXPECT_EQ(cpi.q_eff(), 0.0);  // Eq. compact_effective_q: the physical budget is 0
  EXPECT_TRUE(cpi.update(-1e300).miss);
  EXPECT_FALSE(std::isnan(cpi.q_raw()));
}

TEST(ConformalPI, ZeroGainGivesExactlyZeroIntegratorEvenWhenTheArgumentSaturates) {
  CpiConfig c = small_config();
  c.k_i = 0.0;
  c.c_sat = 1e-300;  // the tan argument is +-inf-sized: 0 * inf must not appear
  ConformalPI cpi(c);
  for (int k = 0; k < 20; ++k) {
    cpi.update(k % 3 == 0 ? 5.0 : -5.0);
    ASSERT_EQ(cpi.integrator_part(), 0.0);
    ASSERT_TRUE(std::isfinite(cpi.q_raw()));
  }
}

TEST(ConformalPI, NeverNaNOnExtremeStreams) {
  // Alternating +-1e308 with the proportional rate: the range overflows to inf; eta and P are
  // clamped to the largest finite double, so P + I is never inf - inf.
  CpiConfig c;
  c.learning_rate = 1.0;
  c.c_sat = 1e-3;
  c.k_i = 1e300;
  ConformalPI cpi(c);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> pick(0, 3);
  const double extremes[] = {1e308, -1e308, 0.0, std::numeric_limits<double>::max()};
  for (int k = 0; k < 2000; ++k) {
    cpi.update(extremes[pick(rng)]);
    ASSERT_FALSE(std::isnan(cpi.q_raw())) << k;
    ASSERT_FALSE(std::isnan(cpi.q_eff())) << k;
    ASSERT_TRUE(std::isfinite(cpi.proportional_part())) << k;
  }
}

TEST(ConformalPI, RejectsNonFiniteScoresAndNaNThresholdsWithoutChangingState) {
  ConformalPI cpi(small_config());
  cpi.update(1.0);
  const double q = cpi.q_raw();
  for (double bad : {std::nan(""), kInf, -kInf}) {
    const CalibrationUpdate u = cpi.update(bad);
    EXPECT_EQ(u.status, CalibrationStatus::kRejectedNonFinite);
    EXPECT_FALSE(u.miss);
    EXPECT_EQ(u.q_raw, q);
  }
  const CalibrationUpdate u = cpi.update(1.0, std::nan(""));
  EXPECT_EQ(u.status, CalibrationStatus::kRejectedBadThreshold);
  EXPECT_EQ(cpi.steps(), 1);
  EXPECT_EQ(cpi.q_raw(), q);
  // The rejected scores did not enter the rate window: the next step equals a fresh replay.
  ConformalPI fresh(small_config());
  fresh.update(1.0);
  EXPECT_EQ(cpi.update(0.3).q_raw, fresh.update(0.3).q_raw);
  EXPECT_STREQ(to_string(CalibrationStatus::kRejectedNonFinite), "rejected_non_finite");
  EXPECT_STREQ(to_string(CalibrationStatus::kOk), "ok");
}

TEST(ConformalPI, ResetReturnsToTheInitialState) {
  CpiConfig c;
  c.initial_threshold = 0.7;
  ConformalPI cpi(c);
  EXPECT_EQ(cpi.q_raw(), 0.7);
  EXPECT_EQ(cpi.q_eff(), 0.7);
  std::vector<double> first;
  for (double s : {0.1, 2.0, 0.5, 3.0, 0.0}) first.push_back(cpi.update(s).q_raw);
  cpi.reset();
  EXPECT_EQ(cpi.q_raw(), 0.7);
  EXPECT_EQ(cpi.steps(), 0);
  EXPECT_EQ(cpi.misses(), 0);
  std::vector<double> second;
  for (double s : {0.1, 2.0, 0.5, 3.0, 0.0}) second.push_back(cpi.update(s).q_raw);
  EXPECT_EQ(first, second);
}

TEST(ConformalPI, NegativeRawThresholdHasZeroEffectiveBudget) {
  CpiConfig c;
  c.initial_threshold = -0.2;
  ConformalPI cpi(c);
  EXPECT_EQ(cpi.q_raw(), -0.2);
  EXPECT_EQ(cpi.q_eff(), 0.0);
}

TEST(ConformalPI, IntegratorFunctionMatchesEquation) {
  // r_k(x) = K_I tan~(x log(k+1) / (C_sat (k+1))).
  EXPECT_EQ(cpi_integrator(3.0, 0, 1.0, 2.0), 0.0);  // log 1 = 0
  EXPECT_DOUBLE_EQ(cpi_integrator(1.0, 1, 1.0, 2.0), 2.0 * std::tan(std::log(2.0) / 2.0));
  // Saturation exactly at x log(k+1)/(C (k+1)) = pi/2: x = a_k.
  EXPECT_EQ(cpi_integrator(1e3, 1, 1.0, 2.0), kInf);
  EXPECT_EQ(cpi_integrator(-1e3, 1, 1.0, 2.0), -kInf);
  EXPECT_EQ(cpi_integrator(1e3, 1, 1.0, 0.0), 0.0);
  EXPECT_EQ(detail::saturating_tan(detail::kHalfPi), kInf);
  EXPECT_EQ(detail::saturating_tan(-detail::kHalfPi), -kInf);
  const double below = std::nextafter(detail::kHalfPi, 0.0);
  EXPECT_TRUE(std::isfinite(detail::saturating_tan(below)));
  EXPECT_GT(detail::saturating_tan(below), 1e15);
}

TEST(CpiConfig, ValidateNamesTheField) {
  struct Case {
    void (*mutate)(CpiConfig&);
    const char* field;
  };
  const Case cases[] = {
      {[](CpiConfig& c) { c.alpha = 0.0; }, "CpiConfig::alpha"},
      {[](CpiConfig& c) { c.alpha = 1.0; }, "CpiConfig::alpha"},
      {[](CpiConfig& c) { c.alpha = std::nan(""); }, "CpiConfig::alpha"},
      {[](CpiConfig& c) { c.learning_rate = -0.1; }, "CpiConfig::learning_rate"},
      {[](CpiConfig& c) { c.learning_rate = kInf; }, "CpiConfig::learning_rate"},
      {[](CpiConfig& c) { c.lr_window = 0; }, "CpiConfig::lr_window"},
      {[](CpiConfig& c) { c.c_sat = 0.0; }, "CpiConfig::c_sat"},
      {[](CpiConfig& c) { c.c_sat = kInf; }, "CpiConfig::c_sat"},
      {[](CpiConfig& c) { c.k_i = -1.0; }, "CpiConfig::k_i"},
      {[](CpiConfig& c) { c.k_i = std::nan(""); }, "CpiConfig::k_i"},
      {[](CpiConfig& c) { c.initial_threshold = kInf; }, "CpiConfig::initial_threshold"},
  };
  EXPECT_NO_THROW(CpiConfig{}.validate());
  for (const Case& k : cases) {
    CpiConfig c;
    k.mutate(c);
    try {
      ConformalPI cpi(c);
      ADD_FAILURE() << "expected ConfigError for " << k.field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), k.field);
    }
  }
}

TEST(CpiConfig, DefaultsComeFromOnePlace) {
  const CpiConfig c;
  EXPECT_EQ(c.alpha, calibration_defaults::kAlpha);
  EXPECT_EQ(c.learning_rate, calibration_defaults::kLearningRate);
  EXPECT_EQ(c.lr_window, calibration_defaults::kLrWindow);
  EXPECT_EQ(c.c_sat, calibration_defaults::kCSat);
  EXPECT_EQ(c.k_i, calibration_defaults::kKI);
  EXPECT_EQ(c.initial_threshold, 0.0);
  EXPECT_TRUE(c.proportional_lr);
}

TEST(QuantileTracker, EqualsCpiWithoutIntegrator) {
  QuantileTrackerConfig qc;
  qc.alpha = 0.2;
  qc.learning_rate = 0.1;
  qc.lr_window = 7;
  CpiConfig cc;
  cc.alpha = 0.2;
  cc.learning_rate = 0.1;
  cc.lr_window = 7;
  cc.k_i = 0.0;
  QuantileTracker qt(qc);
  ConformalPI cpi(cc);
  std::mt19937 rng(3);
  std::lognormal_distribution<double> score(0.0, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const double s = score(rng);
    ASSERT_EQ(qt.update(s).miss, cpi.update(s).miss);
    ASSERT_EQ(qt.q_raw(), cpi.q_raw());
  }
  EXPECT_EQ(qt.steps(), 1000);
  EXPECT_EQ(qt.misses(), cpi.misses());
  // Long-run miss rate of the tracker approaches alpha = 0.2 on an iid stream.
  EXPECT_NEAR(static_cast<double>(qt.misses()) / 1000.0, 0.2, 0.03);
  qt.reset();
  EXPECT_EQ(qt.q_raw(), 0.0);
  EXPECT_EQ(qt.q_eff(), 0.0);
}

TEST(QuantileTracker, ValidateNamesTheField) {
  QuantileTrackerConfig c;
  c.lr_window = 0;
  try {
    QuantileTracker q(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "QuantileTrackerConfig::lr_window");
  }
  c = QuantileTrackerConfig{};
  c.alpha = 1.5;
  EXPECT_THROW(c.validate(), ConfigError);
  c = QuantileTrackerConfig{};
  c.learning_rate = -1.0;
  EXPECT_THROW(c.validate(), ConfigError);
  c = QuantileTrackerConfig{};
  c.initial_threshold = std::nan("");
  EXPECT_THROW(c.validate(), ConfigError);
}

TEST(Calibrator, DispatchesToTheSelectedMethod) {
  std::mt19937 rng(5);
  std::gamma_distribution<double> score(2.0, 0.5);
  std::vector<double> s(300);
  for (double& v : s) v = score(rng);

  CalibratorConfig config;
  config.aci.burnin = 5;
  config.method = CalibratorMethod::kCpi;
  Calibrator c1(config);
  ConformalPI d1(config.cpi);
  config.method = CalibratorMethod::kQuantileTracker;
  Calibrator c2(config);
  QuantileTracker d2(config.quantile_tracker);
  config.method = CalibratorMethod::kAci;
  Calibrator c3(config);
  AdaptiveConformal d3(config.aci);
  for (double v : s) {
    ASSERT_EQ(c1.update(v).q_raw, d1.update(v).q_raw);
    ASSERT_EQ(c2.update(v, 0.5).q_raw, d2.update(v, 0.5).q_raw);
    ASSERT_EQ(c3.update(v).q_raw, d3.update(v).q_raw);
  }
  EXPECT_EQ(c1.q_eff(), d1.q_eff());
  EXPECT_EQ(c3.steps(), 300);
  EXPECT_EQ(c2.misses(), d2.misses());
  EXPECT_NE(c1.cpi(), nullptr);
  EXPECT_EQ(c1.aci(), nullptr);
  EXPECT_NE(c2.quantile_tracker(), nullptr);
  EXPECT_NE(c3.aci(), nullptr);
  EXPECT_EQ(c3.method(), CalibratorMethod::kAci);
  c1.reset();
  EXPECT_EQ(c1.steps(), 0);
  EXPECT_EQ(c1.q_raw(), 0.0);
  EXPECT_STREQ(to_string(CalibratorMethod::kCpi), "cpi");
  EXPECT_STREQ(to_string(CalibratorMethod::kQuantileTracker), "quantile_tracker");
  EXPECT_STREQ(to_string(CalibratorMethod::kAci), "aci");
}

TEST(Calibrator, ValidatesOnlyTheSelectedMethod) {
  CalibratorConfig config;
  config.aci.window_length = 0;  // invalid, but ACI is not selected
  EXPECT_NO_THROW(Calibrator{config});
  config.method = CalibratorMethod::kAci;
  try {
    Calibrator c(config);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "AciConfig::window_length");
  }
}

TEST(Calibrator, UpdatesAreNoexcept) {
  Calibrator c;
  static_assert(noexcept(c.update(1.0)), "per-cycle update must be noexcept");
  static_assert(noexcept(c.update(1.0, 2.0)), "per-cycle update must be noexcept");
  ConformalPI p;
  static_assert(noexcept(p.update(1.0, 2.0)), "per-cycle update must be noexcept");
  EXPECT_TRUE(c.update(1.0).ok());
}

}  // namespace
}  // namespace conformal_cpi_test
}  // namespace coconav
