// SPDX-License-Identifier: MIT
// Proposition 1 (paper Eq. "compact_cpi_bound") checked on adversarial and random score streams.
//
// Index mapping. The paper's one-step stream runs t = 1..T; its first score is judged against
// the initial threshold q_1^{1,raw}. Our ConformalPI counts updates k = 0, 1, ...; update k
// consumes the paper's score t = k + 1 and judges it against q_raw() before the update (q_0 =
// initial_threshold is the paper's q_1). So after T updates, misses() = sum_{t=1}^T e_t^{1,raw},
// and the proposition says misses()/T <= delta + r_T with r_T = cpi_remainder(T, c_sat) for every
// T >= 2. The check runs at every T, not only at the end.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "coconav/conformal/bounds.hpp"
#include "coconav/conformal/cpi.hpp"
#include "coconav/conformal/horizon_calibrator.hpp"

namespace coconav {
namespace conformal_prop1_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A score source that may look at the threshold that will judge its score.
using Stream = std::function<double(std::int64_t k, double judged_by)>;

double just_above(double q) {
  if (q == kInf) return 0.0;   // nothing can miss +inf; any finite score is covered
  if (q == -kInf) return 0.0;  // everything finite misses -inf
  return std::nextafter(q, kInf);
}

struct NamedStream {
  std::string name;
  Stream make;
};

std::vector<NamedStream> streams() {
  std::vector<NamedStream> out;
  out.push_back({"constant", [](std::int64_t, double) { return 1.0; }});
  out.push_back({"adversary_just_above", [](std::int64_t, double q) { return just_above(q); }});
  // Adversary that also inflates the proportional rate: alternates a huge covered score with a
  // just-missing one whenever the threshold is finite.
  out.push_back({"adversary_wide_range", [](std::int64_t k, double q) {
                   if (q == kInf) return (k % 2 == 0) ? 1e6 : 0.0;
                   return just_above(q);
                 }});
  out.push_back({"alternating", [](std::int64_t k, double) { return k % 2 == 0 ? 0.0 : 100.0; }});
  out.push_back({"level_shifts", [](std::int64_t k, double) {
                   const double level = std::pow(10.0, static_cast<double>((k / 5000) % 4));
                   return level * (1.0 + 0.5 * std::sin(0.37 * static_cast<double>(k)));
                 }});
  auto pareto = std::make_shared<std::mt19937>(101);
  out.push_back({"pareto_1.1", [pareto](std::int64_t, double) {
                   std::uniform_real_distribution<double> u(0.0, 1.0);
                   return std::pow(1.0 - u(*pareto), -1.0 / 1.1);  // Pareto(x_m = 1, 1.1)
                 }});
  auto cauchy = std::make_shared<std::mt19937>(202);
  out.push_back({"cauchy_abs", [cauchy](std::int64_t, double) {
                   std::cauchy_distribution<double> c(0.0, 1.0);
                   return std::fabs(c(*cauchy));
                 }});
  auto ties = std::make_shared<std::mt19937>(303);
  out.push_back({"ties_and_zeros", [ties](std::int64_t, double) {
                   std::uniform_int_distribution<int> d(-4, 8);
                   return 0.25 * std::max(0, d(*ties));  // ~ 38% exact zeros, multiples of 0.25
                 }});
  auto expo = std::make_shared<std::mt19937>(404);
  out.push_back({"exponential", [expo](std::int64_t, double) {
                   std::exponential_distribution<double> e(2.0);
                   return e(*expo);
                 }});
  return out;
}

struct NamedConfig {
  std::string name;
  CpiConfig config;
  std::int64_t T;
};

std::vector<NamedConfig> configs() {
  std::vector<NamedConfig> out;
  out.push_back({"defaults", CpiConfig{}, 100000});
  CpiConfig c;
  c.learning_rate = 0.0;  // integrator only: the bound must hold by saturation alone
  c.k_i = 1.0;
  out.push_back({"integrator_only", c, 100000});
  c = CpiConfig{};
  c.c_sat = 0.01;
  c.k_i = 10.0;
  out.push_back({"tiny_csat", c, 20000});
  c = CpiConfig{};
  c.c_sat = 5.0;
  c.k_i = 1e-6;  // tiny gain: the finite part of tan~ barely matters, only saturation
  c.proportional_lr = false;
  c.learning_rate = 0.01;
  out.push_back({"large_csat_tiny_gain", c, 20000});
  c = CpiConfig{};
  c.alpha = 0.3;
  c.initial_threshold = -5.0;
  c.lr_window = 1;
  out.push_back({"alpha0.3_negative_start", c, 20000});
  c = CpiConfig{};
  c.proportional_k_i = true;  // scale-relative gain K_I,k = k_i max(range_k, floor)
  c.k_i = 1.0;
  out.push_back({"proportional_k_i", c, 100000});
  c.learning_rate = 0.0;  // integrator only, with a gain that moves with the scores
  c.k_i_floor_m = 1e-9;
  out.push_back({"proportional_k_i_integrator_only", c, 20000});
  return out;
}

// Runs T updates and returns the worst (misses/T - delta - r_T) over T >= 2 (<= 0 means the
// bound held at every T) and the T where it occurred.
std::pair<double, std::int64_t> worst_slack(const CpiConfig& config, const Stream& stream,
                                            std::int64_t T) {
  ConformalPI cpi(config);
  double worst = -kInf;
  std::int64_t at = 0;
  for (std::int64_t k = 0; k < T; ++k) {
    const double s = stream(k, cpi.q_raw());
    cpi.update(s);
    const std::int64_t t = k + 1;  // paper index of the score just consumed
    if (t < 2) continue;
    const double rate = static_cast<double>(cpi.misses()) / static_cast<double>(t);
    const double slack = rate - config.alpha - cpi_remainder(t, config.c_sat);
    if (slack > worst) {
      worst = slack;
      at = t;
    }
  }
  return {worst, at};
}

TEST(Proposition1, HoldsAtEveryTOnAdversarialAndRandomStreams) {
  for (const NamedConfig& nc : configs()) {
    for (const NamedStream& ns : streams()) {
      const auto [worst, at] = worst_slack(nc.config, ns.make, nc.T);
      EXPECT_LE(worst, 0.0) << nc.name << " / " << ns.name << ": violated at T = " << at;
    }
  }
}

TEST(Proposition1, AdversaryComesCloseToTheBound) {
  // With the integrator alone, the just-above adversary misses every finite threshold, so the
  // miss count is pinned to the saturation level: the excess misses/T - delta reaches a sizeable
  // fraction of r_T (the bound is not vacuous for this stream).
  CpiConfig c;
  c.learning_rate = 0.0;
  c.k_i = 1.0;
  ConformalPI cpi(c);
  double best_ratio = 0.0;
  for (std::int64_t k = 0; k < 20000; ++k) {
    cpi.update(just_above(cpi.q_raw()));
    const std::int64_t t = k + 1;
    if (t < 100) continue;
    const double excess = static_cast<double>(cpi.misses()) / static_cast<double>(t) - c.alpha;
    best_ratio = std::max(best_ratio, excess / cpi_remainder(t, c.c_sat));
  }
  EXPECT_GT(best_ratio, 0.5);
  EXPECT_LE(best_ratio, 1.0);
}

TEST(Proposition1, FailsWithoutTheIntegrator) {
  // Negative control: with K_I = 0 (plain quantile tracking, outside the proposition's
  // assumptions) the adversary misses every step, so misses/T = 1 > delta + r_T for large T.
  CpiConfig c;
  c.k_i = 0.0;
  const auto [worst, at] = worst_slack(
      c, [](std::int64_t, double q) { return just_above(q); }, 5000);
  EXPECT_GT(worst, 0.5) << "at T = " << at;
}

TEST(ProportionalIntegrator, ScalesWithTheScores) {
  // Centimetre scores from a cold start (the first scores of a horizon in an episode). The
  // fixed gain K_I = 5 m turns the first excess misses into an integrator of metres; the
  // scale-relative gain keeps it at the scale of the scores.
  const auto worst_integrator = [](bool proportional_k_i, unsigned seed) {
    CpiConfig c;
    c.initial_threshold = 0.0;
    c.proportional_k_i = proportional_k_i;
    c.k_i = proportional_k_i ? 1.0 : 5.0;
    ConformalPI cpi(c);
    std::mt19937 rng(seed);
    std::exponential_distribution<double> e(1.0);
    double worst = 0.0;
    for (int k = 0; k < 60; ++k) {
      cpi.update(0.01 * e(rng));  // mean 1 cm
      worst = std::max(worst, std::fabs(cpi.integrator_part()));
    }
    return worst;
  };
  for (const unsigned seed : {1u, 2u, 3u}) {
    EXPECT_GT(worst_integrator(false, seed), 1.0) << seed;  // measured 1.6 m
    EXPECT_LT(worst_integrator(true, seed), 0.1) << seed;
  }
  // The floor keeps the gain positive when every score is the same.
  CpiConfig c;
  c.proportional_k_i = true;
  c.learning_rate = 0.0;
  ConformalPI same(c);
  for (int k = 0; k < 400; ++k) same.update(just_above(same.q_raw()));
  EXPECT_EQ(same.q_raw(), kInf);  // saturated: the next finite score is covered
  c.k_i_floor_m = 0.0;
  EXPECT_THROW(ConformalPI{c}, ConfigError);
}

TEST(Proposition1, DelayedHorizonsObeyTheShiftedBound) {
  // Horizon tau: the score consumed by update k is judged by the threshold issued tau - 1 updates
  // earlier (tau - 1 forecasts are in flight). Bound: delta + cpi_remainder(T) + (tau - 1)/T.
  for (int tau : {1, 2, 3, 8}) {
    for (const NamedStream& ns : streams()) {
      CpiConfig c;
      c.learning_rate = 0.0;
      c.k_i = 1.0;
      HorizonCalibrator h(tau, [&] {
        CalibratorConfig cc;
        cc.cpi = c;
        return cc;
      }());
      std::vector<double> issued;  // issued[m] = threshold after m consumed scores
      issued.push_back(h.q_raw(tau));
      double worst = -kInf;
      std::int64_t worst_t = 0;
      for (std::int64_t k = 0; k < 20000; ++k) {
        const std::int64_t m = std::max<std::int64_t>(0, k - tau + 1);
        const double judged = issued[static_cast<std::size_t>(m)];
        h.update(tau, ns.make(k, judged), judged);
        issued.push_back(h.q_raw(tau));
        const std::int64_t t = k + 1;
        if (t < 2) continue;
        const double rate = static_cast<double>(h.at(tau).misses()) / static_cast<double>(t);
        const double slack = rate - c.alpha - cpi_remainder_delayed(t, c.c_sat, tau);
        if (slack > worst) {
          worst = slack;
          worst_t = t;
        }
      }
      EXPECT_LE(worst, 0.0) << "tau " << tau << " / " << ns.name << " at T = " << worst_t;
    }
  }
  EXPECT_EQ(cpi_remainder_delayed(10, 1.0, 1), cpi_remainder(10, 1.0));
  EXPECT_DOUBLE_EQ(cpi_remainder_delayed(10, 1.0, 3), cpi_remainder(10, 1.0) + 0.2);
  EXPECT_EQ(cpi_remainder_delayed(10, 1.0, 0), kInf);
}

}  // namespace
}  // namespace conformal_prop1_test
}  // namespace coconav
