// SPDX-License-Identifier: MIT
// Example 01: calibrate forecast radii offline, with delayed feedback.
//
// What it shows: the calibration stage on its own, without a planner, a robot or Ceres. A
// synthetic stream of forecast errors (scores, metres) jumps to a larger level half-way through,
// as when a crowd starts to behave differently. For each method (CPI, the plain P-control
// quantile tracker and ACI) a HorizonCalibrator keeps one state per horizon tau = 1..3.
//
// Delayed feedback: a forecast issued at step k for horizon tau can only be scored at step
// k + tau, and it must be judged against the threshold that was issued *with that forecast*
// (q_k^{tau,raw}), not the current one. So we keep the issued thresholds in a small ring buffer
// indexed by the issuing step and pass them back as `issued_q_raw` when the score matures.
//
// Check: CPI's tau = 1 miscoverage is within alpha + r_T of Proposition 1 (cpi_remainder).
// Core only: includes no Ceres header. Exits 0 when the check holds.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "coconav/conformal/bounds.hpp"
#include "coconav/conformal/calibrator.hpp"
#include "coconav/conformal/horizon_calibrator.hpp"

namespace {

constexpr int kHorizon = 3;          // tau = 1..3
constexpr int kSteps = 4000;         // planning steps k
constexpr int kRing = kHorizon + 1;  // a threshold is needed for tau steps after issue

// Score of the forecast issued at step k for horizon tau: a half-normal error whose scale grows
// with sqrt(tau) (errors accumulate) and jumps from 0.2 m to 0.5 m at k = kSteps / 2.
double synthetic_score(int k, int tau, std::mt19937& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  const double level = k < kSteps / 2 ? 0.2 : 0.5;
  return level * std::sqrt(static_cast<double>(tau)) * std::fabs(n01(rng));
}

struct Result {
  std::array<std::int64_t, kHorizon> scored{}, missed{}, finite_q{};
  std::array<double, kHorizon> q_eff_sum{};
};

Result run(const coconav::CalibratorConfig& config) {
  coconav::HorizonCalibrator cal(kHorizon, config);
  std::mt19937 rng(20240611);  // same seed for every method: same score stream
  // Pre-draw the scores so that every method sees exactly the same numbers.
  std::vector<std::array<double, kHorizon>> scores(kSteps);
  for (int k = 0; k < kSteps; ++k)
    for (int tau = 1; tau <= kHorizon; ++tau) scores[k][tau - 1] = synthetic_score(k, tau, rng);

  // issued[k % kRing][tau - 1] = q_k^{tau,raw}, the threshold issued with the forecast of step k.
  std::array<std::array<double, kHorizon>, kRing> issued{};
  Result res;
  for (int k = 0; k < kSteps; ++k) {
    // 1) Scores that mature now: the forecast issued at k - tau for horizon tau.
    for (int tau = 1; tau <= kHorizon; ++tau) {
      const int k_issue = k - tau;
      if (k_issue < 0) continue;
      const double q_issued = issued[k_issue % kRing][tau - 1];
      const coconav::CalibrationUpdate u = cal.update(tau, scores[k_issue][tau - 1], q_issued);
      if (!u.ok()) continue;
      ++res.scored[tau - 1];
      res.missed[tau - 1] += u.miss ? 1 : 0;
    }
    // 2) Issue this step's forecast with the current thresholds, and keep them for later.
    for (int tau = 1; tau <= kHorizon; ++tau) {
      issued[k % kRing][tau - 1] = cal.q_raw(tau);
      const double q = cal.q_eff(tau);  // the radius a planner would inflate by
      if (std::isfinite(q)) {
        res.q_eff_sum[tau - 1] += q;
        ++res.finite_q[tau - 1];
      }
    }
  }
  return res;
}

}  // namespace

int main() {
  coconav::CalibratorConfig cpi;  // library defaults: alpha = 0.1, C_sat = 1, K_I = 5
  coconav::CalibratorConfig p = cpi;
  p.method = coconav::CalibratorMethod::kQuantileTracker;  // P-control only, no integrator
  coconav::CalibratorConfig aci = cpi;
  aci.method = coconav::CalibratorMethod::kAci;  // starts at +inf until its burn-in ends

  const double alpha = cpi.cpi.alpha;
  std::printf("target miscoverage alpha = %.3f, %d steps, level shift at k = %d\n\n", alpha, kSteps,
              kSteps / 2);
  std::printf("%-18s %4s %8s %12s %12s\n", "method", "tau", "scored", "miscoverage", "mean q_eff");
  Result cpi_result;
  for (const coconav::CalibratorConfig* c : {&cpi, &p, &aci}) {
    const Result r = run(*c);
    if (c == &cpi) cpi_result = r;
    for (int tau = 1; tau <= kHorizon; ++tau) {
      const std::size_t i = static_cast<std::size_t>(tau - 1);
      const double miscov = static_cast<double>(r.missed[i]) / static_cast<double>(r.scored[i]);
      const double mean_q =
          r.finite_q[i] > 0 ? r.q_eff_sum[i] / static_cast<double>(r.finite_q[i]) : NAN;
      std::printf("%-18s %4d %8lld %12.4f %12.4f\n", coconav::to_string(c->method), tau,
                  static_cast<long long>(r.scored[i]), miscov, mean_q);
    }
  }

  // Proposition 1: |mean miss rate - alpha| <= r_T for CPI, whatever the score stream.
  const std::int64_t t1 = cpi_result.scored[0];
  const double miscov1 = static_cast<double>(cpi_result.missed[0]) / static_cast<double>(t1);
  const double bound = alpha + coconav::cpi_remainder(t1, cpi.cpi.c_sat);
  const bool ok = miscov1 <= bound;
  std::printf("\nCPI tau=1: miscoverage %.4f <= alpha + r_T = %.4f ? %s\n", miscov1, bound,
              ok ? "yes" : "NO");
  return ok ? 0 : 1;
}
