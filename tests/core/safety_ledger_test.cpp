// SPDX-License-Identifier: MIT
#include "coconav/safety/ledger.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace coconav {
namespace safety_ledger_test {
namespace {

TEST(LedgerConfig, ValidateNamesTheField) {
  const auto expect_field = [](const LedgerConfig& c, const std::string& field) {
    try {
      c.validate();
      FAIL() << "expected ConfigError for " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  LedgerConfig c;
  EXPECT_NO_THROW(c.validate());
  c.delta = 1.0;
  expect_field(c, "LedgerConfig::delta");
  c.delta = 0.0;
  expect_field(c, "LedgerConfig::delta");
  c = LedgerConfig{};
  c.c_sat = std::nan("");
  expect_field(c, "LedgerConfig::c_sat");
  c.c_sat = -1.0;  // allowed: no Prop. 1 bound
  EXPECT_NO_THROW(c.validate());
}

TEST(SafetyLedger, TenStepArithmetic) {
  // k : V e B N mode
  // 0 : 0 0 0 0 nominal
  // 1 : 0 1 0 0 nominal
  // 2 : 1 1 0 0 nominal
  // 3 : 0 0 1 0 contingency
  // 4 : 1 0 1 0 contingency
  // 5 : 0 0 0 1 braking
  // 6 : 1 0 0 1 braking
  // 7 : 0 0 0 0 nominal
  // 8 : 1 0 0 0 nominal        <- V > e + B + N: one pathwise failure
  // 9 : 0 0 1 1 braking
  // Sums: V = 4, e = 2, B = 3, N = 3. T = 10: violation rate 0.4, miss rate 0.2,
  // mean(B + N) = 0.6. Modes: 5 nominal, 2 contingency, 3 braking.
  // With delta = 0.1, C_sat = 1: a_1 = (pi/2) 2 / ln 2 = 4.532360, a_9 = (pi/2) 10 / ln 10 =
  // 6.821882, r_10 = (6.821882 + 3) / 10 = 0.9821882; bound = 0.1 + 0.9821882 + 0.6 = 1.6821882.
  // Pathwise bound: 0.2 + 0.6 = 0.8.
  SafetyLedger ledger(LedgerConfig{0.1, 1.0});
  const int rows[10][5] = {{0, 0, 0, 0, 0}, {0, 1, 0, 0, 0}, {1, 1, 0, 0, 0}, {0, 0, 1, 0, 1},
                           {1, 0, 1, 0, 1}, {0, 0, 0, 1, 2}, {1, 0, 0, 1, 2}, {0, 0, 0, 0, 0},
                           {1, 0, 0, 0, 0}, {0, 0, 1, 1, 2}};
  const Mode modes[3] = {Mode::kNominal, Mode::kContingency, Mode::kBraking};
  for (const auto& r : rows) {
    LedgerEntry e;
    e.violation = r[0] != 0;
    e.miss_one_step = r[1] != 0;
    e.perception_exception = r[2] != 0;
    e.no_certified_action = r[3] != 0;
    e.mode = modes[r[4]];
    ledger.record(e);
  }
  const LedgerReport rep = ledger.report();
  EXPECT_EQ(rep.steps, 10);
  EXPECT_DOUBLE_EQ(rep.violation_rate, 0.4);
  EXPECT_DOUBLE_EQ(rep.miss_rate, 0.2);
  EXPECT_DOUBLE_EQ(rep.exception_rate, 0.6);
  EXPECT_NEAR(rep.r_T, 0.9821882, 1e-7);
  EXPECT_NEAR(rep.bound, 1.6821882, 1e-7);
  EXPECT_DOUBLE_EQ(rep.pathwise_bound, 0.8);
  EXPECT_EQ(rep.nominal, 5);
  EXPECT_EQ(rep.contingency, 2);
  EXPECT_EQ(rep.braking, 3);
  EXPECT_EQ(rep.no_certified, 3);
  EXPECT_EQ(rep.perception_exceptions, 3);
  EXPECT_EQ(rep.violations, 4);
  EXPECT_EQ(rep.misses, 2);
  EXPECT_EQ(rep.pathwise_failures, 1);

  ledger.reset();
  EXPECT_EQ(ledger.report().steps, 0);
  EXPECT_EQ(ledger.report().pathwise_failures, 0);
}

TEST(SafetyLedger, EmptyAndUnboundedReports) {
  // T = 0: rates 0, r_T = +inf (Prop. 1 needs T >= 2). C_sat = +inf (default): never a bound.
  SafetyLedger ledger;
  LedgerReport rep = ledger.report();
  EXPECT_EQ(rep.steps, 0);
  EXPECT_EQ(rep.violation_rate, 0.0);
  EXPECT_EQ(rep.r_T, std::numeric_limits<double>::infinity());
  EXPECT_EQ(rep.bound, std::numeric_limits<double>::infinity());
  for (int k = 0; k < 100; ++k) ledger.record(LedgerEntry{});
  rep = ledger.report();
  EXPECT_EQ(rep.steps, 100);
  EXPECT_EQ(rep.nominal, 100);
  EXPECT_EQ(rep.bound, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(std::isnan(rep.bound));
}

TEST(Violation, IndicatorOfEquationCompactViolation) {
  // Robot (R_r = 0.35) at the origin, pedestrian (R_j = 0.25) at (1, 0): h = 1 - 0.6 = 0.4.
  // V = 1{h < d_safe}: d_safe = 0.4 -> no violation (boundary is safe), 0.41 -> violation.
  const std::vector<PedestrianObservation> peds = {{1, Vec2(1.0, 0.0), 0.25},
                                                   {2, Vec2(0.0, 3.0), 0.25}};
  EXPECT_NEAR(min_clearance(Vec2(0, 0), 0.35, peds), 0.4, 1e-15);
  EXPECT_FALSE(violation(Vec2(0, 0), 0.35, peds, 0.4 - 1e-12));
  EXPECT_TRUE(violation(Vec2(0, 0), 0.35, peds, 0.41));
  EXPECT_FALSE(violation(Vec2(0, 0), 0.35, {}, 10.0));  // nobody around: h = +inf
  std::vector<PedestrianObservation> bad = peds;
  bad[1].position.x() = std::nan("");
  EXPECT_TRUE(violation(Vec2(0, 0), 0.35, bad, 0.0));  // cannot be shown safe
  EXPECT_TRUE(violation(Vec2(std::nan(""), 0), 0.35, peds, 0.0));
}

}  // namespace
}  // namespace safety_ledger_test
}  // namespace coconav
