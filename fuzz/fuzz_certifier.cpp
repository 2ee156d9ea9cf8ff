// SPDX-License-Identifier: MIT
// libFuzzer target: Certifier on arbitrary roll-outs, forecasts, thresholds and obstacles
// (sizes may mismatch; values may be NaN/inf/huge). Aborts when certify() and is_certified()
// disagree, when a certified roll-out has a non-finite entry, or when the margin of a valid
// input differs from the brute-force minimum of the residuals.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "coconav/certify/certifier.hpp"
#include "coconav/core/error.hpp"
#include "fuzz_support.hpp"

namespace {

using coconav::fuzz::any_double;
using coconav::fuzz::mostly_in;

double pick(FuzzedDataProvider& in, double lo, double hi) {
  return in.ConsumeIntegralInRange<int>(0, 15) == 0
             ? any_double(in, hi)
             : in.ConsumeFloatingPointInRange<double>(lo, hi);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  coconav::CertifierConfig cc;
  cc.robot_radius_m = mostly_in(in, 0.0, 0.5);
  cc.d_safe_m = mostly_in(in, 0.0, 0.3);
  cc.epsilon_m = mostly_in(in, 0.0, 0.1);
  cc.obstacle_margin_m = mostly_in(in, 0.0, 0.2);
  std::unique_ptr<coconav::Certifier> cert;
  try {
    cert = std::make_unique<coconav::Certifier>(cc);
  } catch (const coconav::ConfigError&) {
    return 0;
  }
  const int horizon = in.ConsumeIntegralInRange<int>(1, 8);
  const int forecast_horizon =
      in.ConsumeIntegralInRange<int>(0, 3) == 0 ? in.ConsumeIntegralInRange<int>(1, 9) : horizon;
  coconav::Rollout z;
  z.resize(horizon, 3, 2);
  if (in.ConsumeIntegralInRange<int>(0, 15) == 0) z.positions.pop_back();  // malformed size
  for (int t = 0; t <= horizon; ++t)
    for (int i = 0; i < 3; ++i) z.states(i, t) = pick(in, -5.0, 5.0);
  for (int t = 0; t < horizon; ++t)
    for (int i = 0; i < 2; ++i) z.controls(i, t) = pick(in, -1.0, 1.0);
  for (coconav::Vec2& p : z.positions) p = coconav::Vec2(pick(in, -5.0, 5.0), pick(in, -5.0, 5.0));

  const int peds = in.ConsumeIntegralInRange<int>(0, 6);
  coconav::Forecast f(forecast_horizon, 6);
  for (int j = 0; j < peds; ++j) {
    const int d = f.add(in.ConsumeIntegral<std::int8_t>(), pick(in, 0.0, 0.5));
    for (int tau = 1; tau <= forecast_horizon; ++tau)
      f.at(d, tau) = coconav::Vec2(pick(in, -5.0, 5.0), pick(in, -5.0, 5.0));
  }
  std::vector<double> q(static_cast<std::size_t>(std::max(horizon, forecast_horizon)));
  for (double& v : q) v = pick(in, 0.0, 2.0);
  const double* q_ptr = in.ConsumeIntegralInRange<int>(0, 31) == 0 ? nullptr : q.data();

  coconav::StaticObstacles obs;
  const int discs = in.ConsumeIntegralInRange<int>(0, 3);
  for (int o = 0; o < discs; ++o)
    obs.discs.push_back(
        {coconav::Vec2(pick(in, -5.0, 5.0), pick(in, -5.0, 5.0)), pick(in, 0.0, 1.0)});
  const int segments = in.ConsumeIntegralInRange<int>(0, 3);
  for (int s = 0; s < segments; ++s)
    obs.segments.push_back({coconav::Vec2(pick(in, -5.0, 5.0), pick(in, -5.0, 5.0)),
                            coconav::Vec2(pick(in, -5.0, 5.0), pick(in, -5.0, 5.0))});

  const coconav::Certificate c = cert->certify(z, f, q_ptr, obs);
  const bool fast = cert->is_certified(z, f, q_ptr, obs);
  if (c.certified != fast) {
    std::fprintf(stderr, "certify: %d margin %.17g binding %s tau %d index %d; is_certified: %d\n",
                 c.certified ? 1 : 0, c.margin, coconav::to_string(c.binding), c.tau, c.index,
                 fast ? 1 : 0);
    for (int tau = 1; tau <= horizon && tau < static_cast<int>(z.positions.size()); ++tau) {
      std::fprintf(stderr, " tau %d p (%.17g, %.17g) q %.17g\n", tau, z.positions[tau].x(),
                   z.positions[tau].y(), q_ptr ? q_ptr[tau - 1] : -1.0);
      for (int j = 0; j < f.size() && forecast_horizon == horizon; ++j)
        std::fprintf(stderr, "   ped %d y (%.17g, %.17g) r %.17g\n", j, f.at(j, tau).x(),
                     f.at(j, tau).y(), f.radius(j));
      for (const auto& d : obs.discs)
        std::fprintf(stderr, "   disc (%.17g, %.17g) r %.17g\n", d.center.x(), d.center.y(),
                     d.radius_m);
      for (const auto& sg : obs.segments)
        std::fprintf(stderr, "   seg (%.17g, %.17g)-(%.17g, %.17g)\n", sg.a.x(), sg.a.y(), sg.b.x(),
                     sg.b.y());
    }
  }
  COCONAV_FUZZ_CHECK(c.certified == fast);
  COCONAV_FUZZ_CHECK(!std::isnan(c.margin));
  COCONAV_FUZZ_CHECK(c.certified == (c.margin >= 0.0));
  if (c.certified) COCONAV_FUZZ_CHECK(z.all_finite());
  if (c.binding == coconav::Binding::kInvalidInput) {
    COCONAV_FUZZ_CHECK(!c.certified && c.margin == -std::numeric_limits<double>::infinity());
    return 0;
  }
  // Valid input: sizes agree, every value is a number. Brute-force minimum of the residuals.
  COCONAV_FUZZ_CHECK(q_ptr != nullptr && forecast_horizon == horizon);
  // A residual that is not a number (inf - inf after an overflow) cannot show clearance: it
  // counts as -inf, the certifier's documented semantics.
  double best = std::numeric_limits<double>::infinity();
  const auto take = [&best](double mu) {
    best = std::min(best, std::isnan(mu) ? -std::numeric_limits<double>::infinity() : mu);
  };
  for (int tau = 1; tau <= horizon; ++tau) {
    const coconav::Vec2& p = z.positions[static_cast<std::size_t>(tau)];
    for (int j = 0; j < f.size(); ++j) {
      const double mu = cert->residual(z, f, q_ptr, j, tau);
      const double again = cert->pedestrian_residual(p, f.at(j, tau), f.radius(j), q[tau - 1]);
      COCONAV_FUZZ_CHECK(mu == again || (std::isnan(mu) && std::isnan(again)));
      take(mu);
    }
    for (const coconav::DiscObstacle& d : obs.discs) take(cert->disc_residual(p, d));
    for (const coconav::SegmentObstacle& s : obs.segments) take(cert->segment_residual(p, s));
  }
  if (!(c.margin == best)) {
    std::fprintf(stderr, "margin %.17g (binding %s, tau %d, index %d) != brute force %.17g\n",
                 c.margin, coconav::to_string(c.binding), c.tau, c.index, best);
  }
  COCONAV_FUZZ_CHECK(c.margin == best);
  // The same input with CertifierConfig::obstacle_recovery: the fast and exact verdicts agree,
  // the margin is the brute-force minimum with an obstacle's residual r replaced by r - r_0 where
  // the roll-out starts inside its margin (r_0 < 0), and recovery never lowers the margin.
  coconav::CertifierConfig rc = cc;
  rc.obstacle_recovery = true;
  const coconav::Certifier rec(rc);
  const coconav::Certificate cr = rec.certify(z, f, q_ptr, obs);
  COCONAV_FUZZ_CHECK(cr.certified == rec.is_certified(z, f, q_ptr, obs));
  COCONAV_FUZZ_CHECK(cr.margin >= c.margin);
  double best_r = std::numeric_limits<double>::infinity();
  const auto take_r = [&best_r](double mu) {
    best_r = std::min(best_r, std::isnan(mu) ? -std::numeric_limits<double>::infinity() : mu);
  };
  const coconav::Vec2& p0 = z.positions[0];
  const auto recovered = [](double r, double r0) { return r0 < 0.0 ? r - r0 : r; };
  for (int tau = 1; tau <= horizon; ++tau) {
    const coconav::Vec2& p = z.positions[static_cast<std::size_t>(tau)];
    const coconav::Vec2& prev = z.positions[static_cast<std::size_t>(tau - 1)];
    for (int j = 0; j < f.size(); ++j) take_r(rec.residual(z, f, q_ptr, j, tau));
    for (const coconav::DiscObstacle& d : obs.discs)
      take_r(recovered(rec.disc_residual(p, d), rec.disc_residual(p0, d)));
    // A leg that touches a wall keeps the plain residual (no passing through it).
    for (const coconav::SegmentObstacle& s : obs.segments)
      take_r(coconav::segments_intersect(prev, p, s.a, s.b)
                 ? rec.segment_residual(p, s)
                 : recovered(rec.segment_residual(p, s), rec.segment_residual(p0, s)));
  }
  COCONAV_FUZZ_CHECK(cr.margin == best_r);
  // Nothing to check gives m = +inf with no binding; residuals that are all +inf (distances
  // that overflow) give the same.
  if (f.size() == 0 && obs.empty()) COCONAV_FUZZ_CHECK(c.binding == coconav::Binding::kNone);
  COCONAV_FUZZ_CHECK((c.binding == coconav::Binding::kNone) ==
                     (c.margin == std::numeric_limits<double>::infinity()));
  return 0;
}
