// SPDX-License-Identifier: MIT
// libFuzzer target: HorizonCalibrator and Calibrator fed arbitrary scores, thresholds and
// horizons (NaN and +-inf included), with configurations derived from the input. A
// ConfigError is allowed at construction only. Checks after every update: q_raw is never NaN,
// q_eff = max(0, q_raw) >= 0, a rejected update changes nothing, an accepted one advances the
// step count by one, and an out-of-range horizon is rejected with q_raw = +inf.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "coconav/conformal/calibrator.hpp"
#include "coconav/conformal/horizon_calibrator.hpp"
#include "coconav/core/error.hpp"
#include "fuzz_support.hpp"

namespace {

using coconav::fuzz::any_double;
using coconav::fuzz::mostly_in;

coconav::CalibratorConfig make_config(FuzzedDataProvider& in) {
  coconav::CalibratorConfig c;
  c.method = static_cast<coconav::CalibratorMethod>(in.ConsumeIntegralInRange<int>(0, 3));
  c.cpi.alpha = mostly_in(in, 0.0, 1.0);
  c.cpi.learning_rate = mostly_in(in, 0.0, 2.0);
  c.cpi.proportional_lr = in.ConsumeBool();
  c.cpi.lr_window = in.ConsumeIntegralInRange<int>(0, 40);
  c.cpi.c_sat = mostly_in(in, 0.0, 5.0);
  c.cpi.k_i = mostly_in(in, 0.0, 10.0);
  c.cpi.initial_threshold = mostly_in(in, -2.0, 2.0);
  c.quantile_tracker.alpha = c.cpi.alpha;
  c.quantile_tracker.learning_rate = c.cpi.learning_rate;
  c.quantile_tracker.proportional_lr = c.cpi.proportional_lr;
  c.quantile_tracker.lr_window = c.cpi.lr_window;
  c.quantile_tracker.initial_threshold = c.cpi.initial_threshold;
  c.aci.alpha = mostly_in(in, 0.0, 1.0);
  c.aci.learning_rate = mostly_in(in, 0.0, 0.1);
  c.aci.window_length = in.ConsumeIntegralInRange<std::int64_t>(0, 64);
  c.aci.burnin = in.ConsumeIntegralInRange<std::int64_t>(-1, 30);
  return c;
}

void check_q(double q_raw, double q_eff) {
  COCONAV_FUZZ_CHECK(!std::isnan(q_raw));
  COCONAV_FUZZ_CHECK(!std::isnan(q_eff));
  COCONAV_FUZZ_CHECK(q_eff >= 0.0);
  COCONAV_FUZZ_CHECK(q_eff == (q_raw > 0.0 ? q_raw : 0.0));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const int horizon = in.ConsumeIntegralInRange<int>(0, 12);
  const coconav::CalibratorConfig config = make_config(in);
  std::unique_ptr<coconav::HorizonCalibrator> horizons;
  std::unique_ptr<coconav::Calibrator> single;
  try {
    horizons = std::make_unique<coconav::HorizonCalibrator>(horizon, config);
    single = std::make_unique<coconav::Calibrator>(config);
  } catch (const coconav::ConfigError&) {
    return 0;  // rejected configuration: the only place an exception is allowed
  }
  COCONAV_FUZZ_CHECK(horizon >= 1);  // horizon 0 must have thrown
  for (int tau = 1; tau <= horizon; ++tau) check_q(horizons->q_raw(tau), horizons->q_eff(tau));

  while (in.remaining_bytes() > 0) {
    const int tau = in.ConsumeIntegralInRange<int>(-1, horizon + 1);
    const double score = any_double(in, 5.0);
    const double issued = in.ConsumeBool() ? any_double(in, 5.0) : horizons->q_raw(tau);
    const bool valid_tau = tau >= 1 && tau <= horizon;
    const double before = horizons->q_raw(tau);
    const std::int64_t steps_before = valid_tau ? horizons->at(tau).steps() : 0;
    const coconav::CalibrationUpdate u = horizons->update(tau, score, issued);
    COCONAV_FUZZ_CHECK(!std::isnan(u.q_raw));
    if (!valid_tau) {
      COCONAV_FUZZ_CHECK(u.status == coconav::CalibrationStatus::kRejectedBadHorizon);
      COCONAV_FUZZ_CHECK(std::isinf(u.q_raw) && u.q_raw > 0.0);
      COCONAV_FUZZ_CHECK(std::isinf(horizons->q_eff(tau)));
      continue;
    }
    check_q(horizons->q_raw(tau), horizons->q_eff(tau));
    const std::int64_t steps_after = horizons->at(tau).steps();
    if (u.ok()) {
      COCONAV_FUZZ_CHECK(std::isfinite(score) && !std::isnan(issued));
      COCONAV_FUZZ_CHECK(steps_after == steps_before + 1);
      COCONAV_FUZZ_CHECK(u.miss == (score > issued));
      COCONAV_FUZZ_CHECK(u.q_raw == horizons->q_raw(tau));
    } else {
      COCONAV_FUZZ_CHECK(!std::isfinite(score) || std::isnan(issued));
      COCONAV_FUZZ_CHECK(steps_after == steps_before);
      COCONAV_FUZZ_CHECK(!u.miss);
      COCONAV_FUZZ_CHECK(horizons->q_raw(tau) == before);
    }
    // The stand-alone calibrator in its tau = 1 form.
    const double q_before = single->q_raw();
    const coconav::CalibrationUpdate s = single->update(score);
    if (std::isnan(s.q_raw)) {
      std::fprintf(stderr, "method %s: q_raw %.17g -> NaN after score %.17g\n",
                   coconav::to_string(single->method()), q_before, score);
    }
    COCONAV_FUZZ_CHECK(!std::isnan(s.q_raw));
    check_q(single->q_raw(), single->q_eff());
    if (!s.ok()) COCONAV_FUZZ_CHECK(single->q_raw() == q_before);
    COCONAV_FUZZ_CHECK(single->misses() <= single->steps());
  }
  horizons->reset();
  single->reset();
  for (int tau = 1; tau <= horizon; ++tau) {
    COCONAV_FUZZ_CHECK(horizons->at(tau).steps() == 0);
    check_q(horizons->q_raw(tau), horizons->q_eff(tau));
  }
  return 0;
}
