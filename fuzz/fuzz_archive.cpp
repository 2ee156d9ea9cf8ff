// SPDX-License-Identifier: MIT
// libFuzzer target: TrackHistory and ForecastArchive on arbitrary frames (ids from a small
// range so that duplicates and reuse are frequent, positions and radii NaN/inf/huge, step
// indices that repeat or go backwards), with the constant-velocity forecast issued every
// step. Checks the bookkeeping invariants of both classes after every call.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/scoring/forecast_archive.hpp"
#include "fuzz_support.hpp"

namespace {

using coconav::fuzz::any_double;
using coconav::fuzz::mostly_in;

void check_history(const coconav::TrackHistory& h, const coconav::TrackHistoryConfig& c) {
  COCONAV_FUZZ_CHECK(h.size() >= 0 && h.size() <= c.max_tracks);
  for (int i = 0; i < h.size(); ++i) {
    COCONAV_FUZZ_CHECK(h.length(i) >= 1 && h.length(i) <= c.history_length);
    COCONAV_FUZZ_CHECK(h.since(i) <= h.last_step());
    COCONAV_FUZZ_CHECK(std::isfinite(h.radius(i)) && h.radius(i) >= 0.0);
    for (int lag = 0; lag < h.length(i); ++lag) COCONAV_FUZZ_CHECK(h.position(i, lag).allFinite());
    COCONAV_FUZZ_CHECK(h.find(h.id(i)) == i);  // ids are unique within a step
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  coconav::TrackHistoryConfig hc;
  hc.history_length = in.ConsumeIntegralInRange<int>(0, 10);
  hc.max_tracks = in.ConsumeIntegralInRange<int>(0, 12);
  coconav::ArchiveConfig ac;
  ac.horizon = in.ConsumeIntegralInRange<int>(0, 8);
  ac.max_tracks = in.ConsumeIntegralInRange<int>(0, 12);
  ac.score = in.ConsumeBool() ? coconav::JointScore::kStacked : coconav::JointScore::kMax;
  ac.relevance_radius_m = mostly_in(in, 0.0, 8.0);
  std::unique_ptr<coconav::TrackHistory> history;
  std::unique_ptr<coconav::ForecastArchive> archive;
  std::unique_ptr<coconav::ConstantVelocityPredictor> predictor;
  try {
    history = std::make_unique<coconav::TrackHistory>(hc);
    archive = std::make_unique<coconav::ForecastArchive>(ac);
    predictor = std::make_unique<coconav::ConstantVelocityPredictor>(
        coconav::ConstantVelocityConfig{hc.history_length, ac.horizon});
  } catch (const coconav::ConfigError&) {
    return 0;
  }
  coconav::Forecast forecast(ac.horizon, ac.max_tracks);
  std::vector<double> q(static_cast<std::size_t>(ac.horizon), 0.0);
  std::vector<coconav::PedestrianObservation> frame;
  frame.reserve(32);
  std::int64_t k = 0;

  while (in.remaining_bytes() > 0) {
    // Mostly the next step; sometimes a gap, a repeat or a jump backwards.
    switch (in.ConsumeIntegralInRange<int>(0, 7)) {
      case 0:
        k -= in.ConsumeIntegralInRange<int>(0, 3);
        break;
      case 1:
        k += in.ConsumeIntegralInRange<int>(2, 5);
        break;
      default:
        ++k;
    }
    frame.clear();
    const int n = in.ConsumeIntegralInRange<int>(0, 20);
    for (int o = 0; o < n; ++o) {
      coconav::PedestrianObservation obs;
      obs.id = in.ConsumeIntegralInRange<coconav::TrackId>(-2, 9);
      obs.position = coconav::Vec2(mostly_in(in, -10.0, 10.0), mostly_in(in, -10.0, 10.0));
      obs.radius_m = mostly_in(in, 0.0, 0.5);
      frame.push_back(obs);
    }
    const std::int64_t last_before = history->last_step();
    const bool had_step = history->has_step();
    const coconav::TrackUpdateStatus st = history->update(k, frame);
    if (st.time_rejected) {
      COCONAV_FUZZ_CHECK(had_step && k <= last_before);
      COCONAV_FUZZ_CHECK(st.accepted == 0 && st.rejected_non_finite == 0 &&
                         st.rejected_duplicate == 0 && st.rejected_overflow == 0);
      COCONAV_FUZZ_CHECK(history->last_step() == last_before);
    } else {
      COCONAV_FUZZ_CHECK(
          st.accepted + st.rejected_non_finite + st.rejected_duplicate + st.rejected_overflow == n);
      COCONAV_FUZZ_CHECK(history->size() == st.accepted);
      COCONAV_FUZZ_CHECK(history->last_step() == k);
    }
    check_history(*history, hc);

    const coconav::Vec2 robot(mostly_in(in, -10.0, 10.0), mostly_in(in, -10.0, 10.0));
    const coconav::ArchiveReport& r = archive->evaluate(k, *history, robot);
    COCONAV_FUZZ_CHECK(static_cast<int>(r.per_tau.size()) == ac.horizon);
    COCONAV_FUZZ_CHECK(r.missing_relevant >= 0 && r.unforecast_relevant >= 0);
    for (int tau = 1; tau <= ac.horizon; ++tau) {
      const coconav::HorizonScore& hs = r.per_tau[static_cast<std::size_t>(tau - 1)];
      COCONAV_FUZZ_CHECK(hs.matched >= 0 && hs.missing >= 0);
      COCONAV_FUZZ_CHECK(hs.matched + hs.missing <= ac.max_tracks);
      COCONAV_FUZZ_CHECK(archive->error_count(tau) == hs.matched);
      if (hs.available) {
        COCONAV_FUZZ_CHECK(hs.issued && hs.matched > 0);
        COCONAV_FUZZ_CHECK(!std::isnan(hs.score) && hs.score >= 0.0);
        COCONAV_FUZZ_CHECK(!std::isnan(hs.issued_q_raw));
        // Score dominance d <= s over the matched errors.
        for (int e = 0; e < hs.matched; ++e)
          COCONAV_FUZZ_CHECK(archive->errors(tau)[e] <= hs.score);
      } else {
        COCONAV_FUZZ_CHECK(hs.score == 0.0);
      }
      if (!hs.issued) COCONAV_FUZZ_CHECK(hs.matched == 0 && hs.missing == 0);
    }
    COCONAV_FUZZ_CHECK(archive->stored() <= archive->slots());
    COCONAV_FUZZ_CHECK(archive->slots() == ac.horizon + 1);

    forecast.clear();
    const bool predicted = (*predictor)(*history, forecast);
    COCONAV_FUZZ_CHECK(forecast.size() <= forecast.capacity());
    COCONAV_FUZZ_CHECK(predicted == (history->size() <= forecast.capacity()));
    for (double& v : q) v = in.ConsumeIntegralInRange<int>(0, 9) == 0 ? any_double(in) : 0.3;
    bool q_nan = false;
    for (const double v : q) q_nan = q_nan || std::isnan(v);
    bool forecast_finite = true;
    for (int j = 0; j < forecast.size(); ++j)
      for (int tau = 1; tau <= ac.horizon; ++tau)
        forecast_finite = forecast_finite && forecast.at(j, tau).allFinite();
    const bool issued = archive->issue(k, forecast, q.data(), robot);
    if (q_nan || !robot.allFinite() || !forecast_finite) COCONAV_FUZZ_CHECK(!issued);
    if (in.ConsumeIntegralInRange<int>(0, 31) == 0) {
      history->reset();
      archive->reset();
      COCONAV_FUZZ_CHECK(history->size() == 0 && archive->stored() == 0);
    }
  }
  return 0;
}
