// SPDX-License-Identifier: MIT
// Randomized closed loop built from the certifier, the contingency library, the safety filter
// and the ledger, with a constant-velocity forecast and a one-line quantile tracker standing in
// for the calibrator. Checks the pathwise inequality of Theorem 1's proof,
// V_{k+1} <= e_{k+1}^{1,raw} + B_{k+1} + N_k, at every step (all pedestrians tracked: B = 0).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "coconav/models/rollout.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/safety/ledger.hpp"
#include "coconav/safety/safety_filter.hpp"

namespace coconav {
namespace safety_closed_loop_test {
namespace {

TEST(SafetyClosedLoop, PathwiseInequalityOfTheoremOneHolds) {
  constexpr int H = 8;
  constexpr int kPeds = 8;
  constexpr double kDt = 0.2;
  constexpr double kDelta = 0.1;
  const Unicycle dyn{UnicycleConfig{}};
  const Certifier certifier{CertifierConfig{}};
  const double rr = certifier.config().robot_radius_m;
  const double d_safe = certifier.config().d_safe_m;
  ContingencyLibrary<Unicycle> library(dyn, ContingencyConfig{}, H);
  SafetyFilter<Unicycle> filter;
  SafetyLedger ledger(LedgerConfig{kDelta, 1.0});
  Forecast forecast(H, kPeds);
  Rollout nominal;
  nominal.resize(H, Unicycle::kStateSize, Unicycle::kControlSize);
  Eigen::MatrixXd u_nom(2, H);
  std::vector<double> q_eff(H, 0.0);

  std::mt19937 rng(7321u);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::int64_t steps_with_n = 0;
  std::int64_t steps_with_v = 0;

  for (int episode = 0; episode < 30; ++episode) {
    double x[5] = {0.0, -5.0, 1.5707963267948966, 0.0, 0.0};
    double u_prev[2] = {0.0, 0.0};
    const Vec2 goal(0.0, 5.0);
    std::vector<PedestrianObservation> peds(kPeds), prev(kPeds);
    std::vector<Vec2> vel(kPeds);
    for (int j = 0; j < kPeds; ++j) {
      peds[j] = {j, Vec2(-4.0 + 8.0 * unit(rng), -4.0 + 8.0 * unit(rng)), 0.25};
      vel[j] = Vec2(noise(rng), noise(rng)) * 0.6;
      prev[j] = peds[j];
      prev[j].position -= vel[j] * kDt;
    }
    double q_raw = 0.05;  // quantile-tracker stand-in for the tau = 1 calibrator
    for (int k = 0; k < 150; ++k) {
      // Forecast Yhat_k: constant velocity from the last two observations.
      forecast.clear();
      for (int j = 0; j < kPeds; ++j) {
        const int idx = forecast.add(peds[j].id, peds[j].radius_m);
        const Vec2 step = peds[j].position - prev[j].position;
        for (int tau = 1; tau <= H; ++tau) forecast.at(idx, tau) = peds[j].position + tau * step;
      }
      const double q1 = std::max(0.0, q_raw);  // q_{k+1}^{1,eff}
      for (int tau = 1; tau <= H; ++tau) q_eff[tau - 1] = q1 * std::sqrt(double(tau));
      // Nominal stand-in: full speed, proportional heading control towards the goal.
      const double heading = std::atan2(goal.y() - x[1], goal.x() - x[0]);
      double err = heading - x[2];
      err = std::atan2(std::sin(err), std::cos(err));
      u_nom.row(0).setConstant(1.0);
      u_nom.row(1).setConstant(std::clamp(2.0 * err, -1.0, 1.0));
      rollout(dyn, x, u_nom, nominal);
      library.generate(x, u_prev);
      const FilterDecision& d =
          filter.select(&nominal, library, certifier, forecast, q_eff.data(), StaticObstacles{});
      const double u[2] = {filter.first_control()[0], filter.first_control()[1]};
      double x_next[5];
      dyn.step(x, u, x_next);
      ASSERT_EQ(dyn.position(x_next), filter.selected().positions[1]);  // p_{k+1} = p_{k+1|k}
      // Pedestrians move: velocity random walk plus occasional large jumps (forecast misses).
      double score = 0.0;  // s_{k+1}^1 = max_j ||y_{k+1,j} - yhat_{k,j}^1|| (dominates each d)
      for (int j = 0; j < kPeds; ++j) {
        vel[j] += Vec2(noise(rng), noise(rng)) * 0.15;
        if (unit(rng) < 0.03) vel[j] += Vec2(noise(rng), noise(rng)) * 1.5;
        prev[j] = peds[j];
        peds[j].position += vel[j] * kDt;
        const int idx = forecast.find(peds[j].id);
        score = std::max(score, (peds[j].position - forecast.at(idx, 1)).norm());
      }
      const bool miss = score > q_raw;  // e_{k+1}^{1,raw}
      q_raw += 0.02 * ((miss ? 1.0 : 0.0) - kDelta);
      LedgerEntry entry;
      entry.violation = violation(dyn.position(x_next), rr, peds, d_safe);
      entry.miss_one_step = miss;
      entry.perception_exception = false;
      entry.no_certified_action = d.no_certified_action;
      entry.mode = d.mode;
      ledger.record(entry);
      ASSERT_LE(int(entry.violation), int(miss) + int(d.no_certified_action))
          << "episode " << episode << " step " << k;
      steps_with_n += d.no_certified_action ? 1 : 0;
      steps_with_v += entry.violation ? 1 : 0;
      std::copy(x_next, x_next + 5, x);
      std::copy(u, u + 2, u_prev);
    }
  }
  const LedgerReport rep = ledger.report();
  EXPECT_EQ(rep.steps, 30 * 150);
  EXPECT_EQ(rep.pathwise_failures, 0);
  EXPECT_LE(rep.violation_rate, rep.pathwise_bound);
  // The loop must actually exercise the filter: every mode occurs.
  EXPECT_GT(rep.nominal, 0);
  EXPECT_GT(rep.contingency, 0);
  EXPECT_GT(rep.braking, 0);
  EXPECT_GT(rep.misses, 0);
  RecordProperty("violations", static_cast<int>(steps_with_v));
  RecordProperty("no_certified", static_cast<int>(steps_with_n));
  // Seed 7321 gives T = 4500, V = 77, misses = 849, N = 259, modes 4103 / 138 / 259.
}

}  // namespace
}  // namespace safety_closed_loop_test
}  // namespace coconav
