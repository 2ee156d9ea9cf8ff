// SPDX-License-Identifier: MIT
// HorizonCalibrator: one independent state per horizon, fed its own delayed stream.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "coconav/conformal/horizon_calibrator.hpp"

namespace coconav {
namespace conformal_horizon_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

CalibratorConfig cpi_config(double initial = 0.4) {
  CalibratorConfig c;
  c.cpi.initial_threshold = initial;
  return c;
}

TEST(HorizonCalibrator, StartsAtTheInitialThresholdForEveryHorizon) {
  HorizonCalibrator h(4, cpi_config(0.4));
  EXPECT_EQ(h.horizon(), 4);
  for (int tau = 1; tau <= 4; ++tau) {
    EXPECT_EQ(h.q_raw(tau), 0.4);
    EXPECT_EQ(h.q_eff(tau), 0.4);
    EXPECT_EQ(h.q_raw_all()[tau - 1], 0.4);
    EXPECT_EQ(h.q_eff_all()[tau - 1], 0.4);
    EXPECT_EQ(h.at(tau).steps(), 0);
  }
  // ACI has no initial threshold: +inf until enough scores matured.
  CalibratorConfig aci;
  aci.method = CalibratorMethod::kAci;
  HorizonCalibrator ha(2, aci);
  EXPECT_EQ(ha.q_raw(2), kInf);
}

TEST(HorizonCalibrator, RejectsBadHorizonsWithoutTouchingState) {
  HorizonCalibrator h(3, cpi_config());
  for (int tau : {0, -1, 4, 1000}) {
    const CalibrationUpdate u = h.update(tau, 1.0, 0.0);
    EXPECT_EQ(u.status, CalibrationStatus::kRejectedBadHorizon);
    EXPECT_FALSE(u.miss);
    EXPECT_EQ(u.q_raw, kInf);
    EXPECT_EQ(h.q_raw(tau), kInf);  // an infinite budget certifies nothing: the safe side
    EXPECT_EQ(h.q_eff(tau), kInf);
    EXPECT_THROW(h.at(tau), std::out_of_range);
  }
  for (int tau = 1; tau <= 3; ++tau) EXPECT_EQ(h.at(tau).steps(), 0);
  EXPECT_STREQ(to_string(CalibrationStatus::kRejectedBadHorizon), "rejected_bad_horizon");
}

TEST(HorizonCalibrator, RejectsNonFiniteScoresPerHorizon) {
  HorizonCalibrator h(2, cpi_config());
  EXPECT_EQ(h.update(2, std::nan(""), 0.4).status, CalibrationStatus::kRejectedNonFinite);
  EXPECT_EQ(h.update(2, 1.0, std::nan("")).status, CalibrationStatus::kRejectedBadThreshold);
  EXPECT_EQ(h.at(2).steps(), 0);
  EXPECT_EQ(h.q_raw(2), 0.4);
}

TEST(HorizonCalibrator, ValidatesConfiguration) {
  try {
    HorizonCalibrator h(0, cpi_config());
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "HorizonCalibrator::horizon");
  }
  CalibratorConfig bad = cpi_config();
  bad.cpi.alpha = 2.0;
  try {
    HorizonCalibrator h(3, bad);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "CpiConfig::alpha");
  }
}

TEST(HorizonCalibrator, HorizonsAreIndependent) {
  CalibratorConfig config = cpi_config(0.0);
  config.cpi.learning_rate = 0.05;  // pinned (not the default) so the number below stays fixed
  HorizonCalibrator h(3, config);
  // A miss at horizon 2: P_1 = 0 + 0.05 * 0.9 (eta_0 = learning_rate) = 0.045; others untouched.
  const CalibrationUpdate u = h.update(2, 1.0, 0.0);
  EXPECT_TRUE(u.ok());
  EXPECT_TRUE(u.miss);
  EXPECT_DOUBLE_EQ(h.q_raw(2), 0.045);
  EXPECT_EQ(h.q_raw_all()[1], h.q_raw(2));
  EXPECT_EQ(h.q_raw(1), 0.0);
  EXPECT_EQ(h.q_raw(3), 0.0);
  EXPECT_EQ(h.at(1).steps(), 0);
  EXPECT_EQ(h.at(2).steps(), 1);
  h.reset();
  EXPECT_EQ(h.q_raw(2), 0.0);
  EXPECT_EQ(h.at(2).steps(), 0);
}

// The pipeline of Algorithm 1: at step k, horizon tau's score s_k^tau matures (k >= tau) and is
// judged against the threshold issued with that forecast at step k - tau; then every horizon
// issues q_{k+1}^{tau,raw}, stored with the new forecast.
TEST(HorizonCalibrator, EachHorizonIsTheOneStepRecursionOnItsOwnDelayedStream) {
  const int H = 4;
  const std::int64_t K = 3000;
  CalibratorConfig config = cpi_config(0.4);
  HorizonCalibrator h(H, config);
  std::vector<ConformalPI> alone(H, ConformalPI(config.cpi));
  std::vector<std::vector<double>> issued(H + 1);  // issued[tau][k]
  std::mt19937 rng(17);
  std::gamma_distribution<double> err(2.0, 0.3);
  for (std::int64_t k = 0; k < K; ++k) {
    for (int tau = 1; tau <= H; ++tau) {
      if (k < tau) {
        // Nothing matured yet for this horizon: it still issues the initial threshold.
        EXPECT_EQ(h.q_raw(tau), 0.4);
        continue;
      }
      const double s = err(rng) * std::sqrt(static_cast<double>(tau));  // grows with tau
      const double stored = issued[tau][static_cast<std::size_t>(k - tau)];
      const CalibrationUpdate u = h.update(tau, s, stored);
      const CalibrationUpdate v = alone[tau - 1].update(s, stored);
      ASSERT_EQ(u.miss, v.miss);
      ASSERT_EQ(u.q_raw, v.q_raw);  // bit-identical: the same recursion
      ASSERT_EQ(u.miss, s > stored);
    }
    for (int tau = 1; tau <= H; ++tau) issued[tau].push_back(h.q_raw(tau));
  }
  for (int tau = 1; tau <= H; ++tau) {
    // "k" of r_k is the horizon's own count: K - tau scores matured for horizon tau.
    EXPECT_EQ(h.at(tau).steps(), K - tau);
    const double rate =
        static_cast<double>(h.at(tau).misses()) / static_cast<double>(h.at(tau).steps());
    EXPECT_NEAR(rate, config.cpi.alpha, 0.03) << "tau " << tau;
    EXPECT_GE(h.q_eff(tau), 0.0);
  }
  // Longer horizons see larger errors, so their calibrated thresholds are larger.
  EXPECT_GT(h.q_raw(4), h.q_raw(1));
}

TEST(HorizonCalibrator, EveryMethodWorksPerHorizon) {
  for (CalibratorMethod m :
       {CalibratorMethod::kCpi, CalibratorMethod::kQuantileTracker, CalibratorMethod::kAci}) {
    CalibratorConfig c;
    c.method = m;
    c.aci.burnin = 10;
    HorizonCalibrator h(2, c);
    Calibrator ref(c);
    for (int k = 0; k < 200; ++k) {
      const double s = 0.01 * static_cast<double>(k % 37);
      const CalibrationUpdate u = h.update(2, s, 0.2);
      ASSERT_EQ(u.q_raw, ref.update(s, 0.2).q_raw) << to_string(m);
    }
    EXPECT_EQ(h.at(2).method(), m);
    EXPECT_EQ(h.at(1).steps(), 0);
  }
}

}  // namespace
}  // namespace conformal_horizon_test
}  // namespace coconav
