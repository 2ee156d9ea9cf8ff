// SPDX-License-Identifier: MIT
// The levers of the `coconav` composition, stage by stage: the pedestrian certificate horizon
// H_c, the braking continuation, the evasive contingencies, the least-violating fallback and
// the calibration feedback against q_eff.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "coconav/certify/certifier.hpp"
#include "coconav/conformal/cpi.hpp"
#include "coconav/contingency/library.hpp"
#include "coconav/models/rollout.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/safety/safety_filter.hpp"

namespace coconav {
namespace composition_levers_test {
namespace {

constexpr int kH = 10;

// Robot at the origin heading +x at 1 m/s (dt 0.2 s); a straight roll-out at 1 m/s.
struct Scene {
  Unicycle dyn{UnicycleConfig{}};
  Forecast forecast{kH, 4};
  std::vector<double> q = std::vector<double>(kH, 0.0);
  StaticObstacles obstacles;
  double x0[5] = {0.0, 0.0, 0.0, 1.0, 0.0};
  double u_prev[2] = {1.0, 0.0};

  Rollout straight(double v = 1.0) const {
    Rollout z;
    z.resize(kH, 5, 2);
    Eigen::MatrixXd u(2, kH);
    u.row(0).setConstant(v);
    u.row(1).setZero();
    rollout(dyn, x0, u, z);
    return z;
  }
  // A still pedestrian at (x, y) at every tau.
  void still_pedestrian(double x, double y) {
    const int j = forecast.add(7, 0.25);
    for (int tau = 1; tau <= kH; ++tau) forecast.at(j, tau) = Vec2(x, y);
  }
};

TEST(PedestrianHorizon, OnlyTheFirstHcStepsOfPedestriansAreChecked) {
  Scene s;
  s.still_pedestrian(1.6, 0.0);  // the straight roll-out reaches it after about 1 s (tau ~ 5)
  const Rollout z = s.straight();
  CertifierConfig full;
  CertifierConfig short_h;
  short_h.pedestrian_horizon = 2;  // 0.4 s: the robot is still about 1 m away
  const Certifier a(full), b(short_h);
  EXPECT_FALSE(a.certify(z, s.forecast, s.q.data(), s.obstacles).certified);
  const Certificate c = b.certify(z, s.forecast, s.q.data(), s.obstacles);
  EXPECT_TRUE(c.certified);
  EXPECT_EQ(c.binding, Binding::kPedestrian);
  EXPECT_LE(c.tau, 2);
  EXPECT_EQ(b.is_certified(z, s.forecast, s.q.data(), s.obstacles), c.certified);
  // The explicit overload overrides the configured horizon in both directions.
  EXPECT_FALSE(b.certify(z, s.forecast, s.q.data(), s.obstacles, 0).certified);
  EXPECT_FALSE(b.is_certified(z, s.forecast, s.q.data(), s.obstacles, kH));
  EXPECT_TRUE(a.certify(z, s.forecast, s.q.data(), s.obstacles, 2).certified);
}

TEST(PedestrianHorizon, ObstaclesAreStillCheckedOverTheWholeRollout) {
  Scene s;
  s.obstacles.discs.push_back(DiscObstacle{Vec2(1.6, 0.0), 0.2});
  CertifierConfig c;
  c.pedestrian_horizon = 1;
  const Certifier cert(c);
  const Certificate r = cert.certify(s.straight(), s.forecast, s.q.data(), s.obstacles);
  EXPECT_FALSE(r.certified);
  EXPECT_EQ(r.binding, Binding::kDisc);
  EXPECT_GT(r.tau, 1);
}

TEST(PedestrianHorizon, NegativeValueIsAConfigurationError) {
  CertifierConfig c;
  c.pedestrian_horizon = -1;
  try {
    c.validate();
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "CertifierConfig::pedestrian_horizon");
  }
}

TEST(BrakingContinuation, FirstControlThenTheBrakeUntilStandstill) {
  Scene s;
  ContingencyLibrary<Unicycle> lib(s.dyn, ContingencyConfig{}, kH);
  const Rollout z = s.straight(1.0);
  Rollout c;
  c.resize(kH, 5, 2);
  const int standstill = lib.braking_continuation(z, c);
  EXPECT_DOUBLE_EQ(c.controls(0, 0), z.controls(0, 0));
  for (int t = 1; t < kH; ++t) EXPECT_DOUBLE_EQ(c.controls(0, t), 0.0) << "t = " << t;
  // From 1 m/s at a_max = 1 m/s^2 the robot stops within about 1 s (5-6 steps of 0.2 s).
  EXPECT_GE(standstill, 5);
  EXPECT_LE(standstill, 7);
  const Vec2 end = c.positions[static_cast<std::size_t>(standstill)];
  for (int t = standstill; t <= kH; ++t)
    EXPECT_NEAR((c.positions[static_cast<std::size_t>(t)] - end).norm(), 0.0, 1e-3);
  // The continuation stops short of where the straight roll-out goes.
  EXPECT_LT(end.x(), z.positions.back().x());
  // An output of the wrong size is never resized (no allocation): it comes back non-finite.
  Rollout wrong;
  wrong.resize(kH - 1, 5, 2);
  lib.braking_continuation(z, wrong);
  EXPECT_FALSE(wrong.all_finite());
}

TEST(BrakingContinuation, FilterRejectsARolloutWhoseBrakeCannotStopInTime) {
  Scene s;
  // A pedestrian 0.9 m ahead: the roll-out that turns away at once clears it within H_c = 1,
  // but braking after its first step still slides into it.
  s.still_pedestrian(1.3, 0.0);
  CertifierConfig cc;
  cc.pedestrian_horizon = 1;
  const Certifier cert(cc);
  ContingencyLibrary<Unicycle> lib(s.dyn, ContingencyConfig{}, kH);
  lib.generate(s.x0, s.u_prev);
  const Rollout z = s.straight(1.0);
  ASSERT_TRUE(cert.certify(z, s.forecast, s.q.data(), s.obstacles).certified);
  SafetyFilterConfig with;
  with.braking_continuation = true;
  SafetyFilter<Unicycle> plain(SafetyFilterConfig{}, kH), guarded(with, kH);
  EXPECT_TRUE(plain.certify(z, lib, cert, s.forecast, s.q.data(), s.obstacles).certified);
  const Certificate g = guarded.certify(z, lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_FALSE(g.certified);
  EXPECT_LT(g.margin, 0.0);
  EXPECT_EQ(g.binding, Binding::kPedestrian);
  // Far away, the continuation changes nothing.
  Scene far;
  far.still_pedestrian(8.0, 3.0);
  EXPECT_TRUE(guarded.certify(z, lib, cert, far.forecast, far.q.data(), far.obstacles).certified);
}

TEST(EvasiveContinuation, FirstControlThenTheTailAsTheLibraryWouldBuildIt) {
  Scene s;
  ContingencyLibrary<Unicycle> lib(s.dyn, ContingencyConfig{}, kH);
  const Rollout z = s.straight(1.0);
  Rollout c, b;
  c.resize(kH, 5, 2);
  b.resize(kH, 5, 2);
  // The brake as the tail is the braking continuation, bit for bit.
  EXPECT_EQ(lib.continuation(z, ContingencyRequest{ContingencyKind::kBrake, 1.0, 0.0}, c),
            lib.braking_continuation(z, b));
  EXPECT_TRUE(c.states == b.states);
  // Keep speed and turn left: u_0 of z, then (v of u_0, +w), never stopping.
  const ContingencyRequest& keep_left = lib.evasive_tail(0);
  ASSERT_EQ(keep_left.kind, ContingencyKind::kKeepTurnLeft);
  EXPECT_EQ(lib.continuation(z, keep_left, c), kH);
  EXPECT_DOUBLE_EQ(c.controls(0, 0), z.controls(0, 0));
  EXPECT_DOUBLE_EQ(c.controls(1, 0), z.controls(1, 0));
  for (int t = 1; t < kH; ++t) {
    EXPECT_DOUBLE_EQ(c.controls(0, t), 1.0) << "t = " << t;
    EXPECT_DOUBLE_EQ(c.controls(1, t), ContingencyConfig{}.evasive_turn_rate_radps);
  }
  EXPECT_GT(c.positions.back().y(), 0.5);
  // Side-step right: its turning phases count from x_1 (steps 1-3 turn right, 4-6 back).
  const ContingencyRequest& step_right = lib.evasive_tail(3);
  ASSERT_EQ(step_right.kind, ContingencyKind::kSideStepRight);
  lib.continuation(z, step_right, c);
  const int n = ContingencyConfig{}.side_step_turn_steps;
  for (int t = 1; t < kH; ++t) {
    const double w = t <= n       ? step_right.turn_rate_radps
                     : t <= 2 * n ? -step_right.turn_rate_radps
                                  : 0.0;
    EXPECT_DOUBLE_EQ(c.controls(1, t), w) << "t = " << t;
  }
  EXPECT_LT(c.positions.back().y(), -0.3);
  // A tail the model cannot express (no reversing) and a wrong size give non-finite roll-outs.
  EXPECT_EQ(lib.continuation(z, ContingencyRequest{ContingencyKind::kBackOff, 1.0, 0.0}, c), kH);
  EXPECT_FALSE(c.all_finite());
  Rollout wrong;
  wrong.resize(kH + 1, 5, 2);
  lib.continuation(z, keep_left, wrong);
  EXPECT_FALSE(wrong.all_finite());
}

// A pedestrian walking head-on at 1.5 m/s from 2 m ahead: with H_c = 1 the straight roll-out is
// certified on its own, but wherever the robot brakes to a stop on the line, the walker arrives
// there; no member of the paper's library has a certified continuation either.
struct HeadOn : Scene {
  HeadOn() {
    const int j = forecast.add(9, 0.25);
    for (int tau = 1; tau <= kH; ++tau) forecast.at(j, tau) = Vec2(2.0 - 0.3 * tau, 0.0);
  }
};

// A walker 3.2 m ahead, 0.4 m to the right of the robot's line, coming at 1.5 m/s: wherever the
// robot stops it is walked past within 0.4 m, but turning left at speed clears it.
struct PassingWalker : Scene {
  PassingWalker() {
    const int j = forecast.add(11, 0.25);
    for (int tau = 1; tau <= kH; ++tau) forecast.at(j, tau) = Vec2(3.2 - 0.3 * tau, -0.4);
  }
};

TEST(EvasiveContinuation, StandsInForABrakeThatIsWalkedInto) {
  PassingWalker s;
  CertifierConfig cc;
  cc.pedestrian_horizon = 1;
  const Certifier cert(cc);
  ContingencyLibrary<Unicycle> lib(s.dyn, ContingencyConfig{}, kH);
  lib.generate(s.x0, s.u_prev);
  const Rollout z = s.straight(1.0);
  ASSERT_TRUE(cert.certify(z, s.forecast, s.q.data(), s.obstacles).certified);
  SafetyFilterConfig brake_only;
  brake_only.braking_continuation = true;
  brake_only.continuation_hold_steps = kH;
  brake_only.continuation_rule = ContinuationRule::kPreferred;
  SafetyFilterConfig evasive = brake_only;
  evasive.evasive_continuations = true;
  SafetyFilter<Unicycle> a(brake_only, kH), b(evasive, kH);
  const Certificate ca = a.certify(z, lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_FALSE(ca.certified);
  EXPECT_EQ(ca.binding, Binding::kPedestrian);
  const Certificate cb = b.certify(z, lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_TRUE(cb.certified);
  EXPECT_GE(cb.margin, 0.0);
  // The same roll-out is now in the strong tier.
  EXPECT_FALSE(a.select(&z, lib, cert, s.forecast, s.q.data(), s.obstacles).continuation_certified);
  const FilterDecision& d = b.select(&z, lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(d.mode, Mode::kNominal);
  EXPECT_TRUE(d.continuation_certified);
  // Without the braking continuation the option changes nothing.
  SafetyFilterConfig off;
  off.evasive_continuations = true;
  SafetyFilter<Unicycle> c(off, kH);
  const Certificate own = cert.certify(z, s.forecast, s.q.data(), s.obstacles);
  const Certificate cc2 = c.certify(z, lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(cc2.certified, own.certified);
  EXPECT_DOUBLE_EQ(cc2.margin, own.margin);
  // A walker who blocks every continuation (head-on at the robot) still fails with it.
  HeadOn h;
  EXPECT_FALSE(b.certify(z, lib, cert, h.forecast, h.q.data(), h.obstacles).certified);
}

TEST(EvasiveContingencies, OffByDefaultOnWhenAsked) {
  Scene s;
  ContingencyLibrary<Unicycle> paper(s.dyn, ContingencyConfig{}, kH);
  ContingencyConfig ec;
  ec.include_evasive = true;
  ContingencyLibrary<Unicycle> evasive(s.dyn, ec, kH);
  paper.generate(s.x0, s.u_prev);
  evasive.generate(s.x0, s.u_prev);
  // Unicycle has v_min = 0: no back-off; the other four evasive members are there.
  EXPECT_EQ(evasive.size(), paper.size() + 4);
  for (int i = 0; i < paper.size(); ++i) EXPECT_EQ(evasive.kind(i), paper.kind(i));
  int left = -1, right = -1;
  for (int i = 0; i < evasive.size(); ++i) {
    if (evasive.kind(i) == ContingencyKind::kSideStepLeft) left = i;
    if (evasive.kind(i) == ContingencyKind::kSideStepRight) right = i;
    EXPECT_NE(evasive.kind(i), ContingencyKind::kBackOff);
  }
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  // A side-step shifts the robot sideways and ends near its original heading.
  const Rollout& l = evasive.candidate(left);
  const Rollout& r = evasive.candidate(right);
  EXPECT_GT(l.positions.back().y(), 0.3);
  EXPECT_LT(r.positions.back().y(), -0.3);
  EXPECT_GT(l.positions.back().x(), 1.0);  // at speed, not stopped
  EXPECT_NEAR(l.states(Unicycle::kTheta, kH), 0.0, 0.5);
}

TEST(EvasiveContingencies, BackOffOnlyForModelsThatReverse) {
  UnicycleConfig uc;
  uc.v_min_mps = -0.3;
  const Unicycle dyn(uc);
  ContingencyConfig ec;
  ec.include_evasive = true;
  ContingencyLibrary<Unicycle> lib(dyn, ec, kH);
  const double x0[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
  const double u_prev[2] = {0.0, 0.0};
  lib.generate(x0, u_prev);
  int back = -1;
  for (int i = 0; i < lib.size(); ++i)
    if (lib.kind(i) == ContingencyKind::kBackOff) back = i;
  ASSERT_GE(back, 0);
  EXPECT_LT(lib.candidate(back).positions.back().x(), -0.1);
  EXPECT_STREQ(to_string(ContingencyKind::kBackOff), "back_off");
}

TEST(Fallback, LeastViolatingExecutesTheLargestMarginWhenNothingIsCertified) {
  Scene s;
  // Pedestrians surround the robot closely: nothing can be certified.
  s.still_pedestrian(0.55, 0.0);
  s.still_pedestrian(-0.55, 0.0);
  s.still_pedestrian(0.0, 0.65);
  s.still_pedestrian(0.0, -0.65);
  const Certifier cert;
  ContingencyConfig ec;
  ec.include_evasive = true;
  ContingencyLibrary<Unicycle> lib(s.dyn, ec, kH);
  lib.generate(s.x0, s.u_prev);
  SafetyFilter<Unicycle> brake(SafetyFilterConfig{}, kH);
  SafetyFilterConfig lv;
  lv.fallback = FallbackRule::kLeastViolating;
  SafetyFilter<Unicycle> least(lv, kH);
  const FilterDecision a = brake.select(nullptr, lib, cert, s.forecast, s.q.data(), s.obstacles);
  const FilterDecision b = least.select(nullptr, lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(a.mode, Mode::kBraking);
  EXPECT_TRUE(a.no_certified_action);
  EXPECT_TRUE(b.no_certified_action);  // N_k = 1 either way
  EXPECT_GE(b.selected.margin, a.selected.margin);
  // The choice is the argmax of the margin over the library and Z_br.
  double best = cert.certify(lib.braking(), s.forecast, s.q.data(), s.obstacles).margin;
  for (int i = 0; i < lib.size(); ++i)
    best =
        std::max(best, cert.certify(lib.candidate(i), s.forecast, s.q.data(), s.obstacles).margin);
  EXPECT_DOUBLE_EQ(b.selected.margin, best);
}

// SafetyFilterConfig::static_obstacles_first on scenes where nothing is certified: 400 scenes of
// four walkers (random positions, velocities and radii) and a wall 0.55-0.95 m to one side. The
// plain least-violating rule trades wall metres for pedestrian metres and runs into the wall in
// some of them; with the option the choice keeps clear of the wall whenever some candidate or
// the brake does, and it is the largest margin among those that do.
TEST(Fallback, StaticObstaclesFirstKeepsTheRobotOutOfTheWall) {
  std::mt19937 rng(7);
  const auto uniform = [&rng]() { return 2.0 * (static_cast<double>(rng()) / 4294967296.0) - 1.0; };
  int uncertified = 0, plain_into_wall = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Scene s;
    s.q.assign(kH, 0.3 + 0.3 * (uniform() + 1.0));
    for (int j = 0; j < 4; ++j) {
      const int id = s.forecast.add(j + 1, 0.25);
      const Vec2 p(1.0 + 1.2 * uniform(), 1.5 * uniform());
      const Vec2 v(-1.0 + 0.5 * uniform(), 0.5 * uniform());
      for (int tau = 1; tau <= kH; ++tau) s.forecast.at(id, tau) = p + 0.2 * tau * v;
    }
    const double side = uniform() > 0.0 ? 1.0 : -1.0;
    const double wy = side * (0.55 + 0.2 * (uniform() + 1.0));
    s.obstacles.segments.push_back(SegmentObstacle{Vec2(-3.0, wy), Vec2(3.0, wy)});
    const Certifier cert;
    ContingencyConfig ec;
    ec.include_evasive = true;
    ContingencyLibrary<Unicycle> lib(s.dyn, ec, kH);
    lib.generate(s.x0, s.u_prev);
    SafetyFilterConfig plain_cfg;
    plain_cfg.fallback = FallbackRule::kLeastViolating;
    SafetyFilterConfig first_cfg = plain_cfg;
    first_cfg.static_obstacles_first = true;
    SafetyFilter<Unicycle> plain(plain_cfg, kH), first(first_cfg, kH);
    const FilterDecision a = plain.select(nullptr, lib, cert, s.forecast, s.q.data(), s.obstacles);
    const FilterDecision b = first.select(nullptr, lib, cert, s.forecast, s.q.data(), s.obstacles);
    ASSERT_EQ(a.no_certified_action, b.no_certified_action);
    if (!b.no_certified_action) {  // something certified: the option changes nothing
      EXPECT_EQ(a.candidate, b.candidate);
      continue;
    }
    ++uncertified;
    const auto rollout_of = [&lib](int i) -> const Rollout& {
      return i >= 0 ? lib.candidate(i) : lib.braking();
    };
    const auto clear = [&](int i) {
      return cert.obstacle_margin(rollout_of(i), s.obstacles) >= 0.0;
    };
    const auto margin = [&](int i) {
      return cert.certify(rollout_of(i), s.forecast, s.q.data(), s.obstacles).margin;
    };
    plain_into_wall += clear(a.candidate) ? 0 : 1;
    EXPECT_DOUBLE_EQ(b.selected.margin, margin(b.candidate));
    for (int i = -1; i < lib.size(); ++i) {
      if (clear(i) && !clear(b.candidate)) {
        ADD_FAILURE() << "scene " << trial << ": candidate " << i << " keeps clear of the wall";
      }
      if (clear(i) == clear(b.candidate)) {
        EXPECT_LE(margin(i), b.selected.margin) << "scene " << trial;
      }
    }
  }
  EXPECT_GT(uncertified, 300);
  EXPECT_GT(plain_into_wall, 50);  // the plain rule does run into the wall (149 of 398 here)
}

TEST(Fallback, DefaultFilterIsThePapersRule) {
  Scene s;
  s.still_pedestrian(1.9, 0.0);
  const Certifier cert;
  ContingencyLibrary<Unicycle> lib(s.dyn, ContingencyConfig{}, kH);
  lib.generate(s.x0, s.u_prev);
  SafetyFilter<Unicycle> f(SafetyFilterConfig{}, kH);
  const Rollout z = s.straight();
  const FilterDecision& d = f.select(&z, lib, cert, s.forecast, s.q.data(), s.obstacles);
  const FallbackSelection ref = select_fallback(lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(d.candidate, ref.candidate);
  EXPECT_EQ(d.kind, ref.kind);
  EXPECT_EQ(d.selected.margin, ref.certificate.margin);
  EXPECT_EQ(d.candidates_certified, ref.candidates_certified);
}

TEST(Fallback, OfferedNominalReplacesAContingencyOnlyWhenCertified) {
  Scene s;
  s.still_pedestrian(1.9, 0.0);
  const Certifier cert;
  ContingencyLibrary<Unicycle> lib(s.dyn, ContingencyConfig{}, kH);
  lib.generate(s.x0, s.u_prev);
  SafetyFilter<Unicycle> f(SafetyFilterConfig{}, kH);
  const Rollout through = s.straight();
  f.select(&through, lib, cert, s.forecast, s.q.data(), s.obstacles);
  ASSERT_NE(f.decision().mode, Mode::kNominal);
  EXPECT_FALSE(f.offer_nominal(through, lib, cert, s.forecast, s.q.data(), s.obstacles));
  const Rollout slow = s.straight(0.0);  // decelerates at once and stops short
  ASSERT_TRUE(cert.certify(slow, s.forecast, s.q.data(), s.obstacles).certified);
  EXPECT_TRUE(f.offer_nominal(slow, lib, cert, s.forecast, s.q.data(), s.obstacles));
  EXPECT_EQ(f.decision().mode, Mode::kNominal);
  EXPECT_FALSE(f.decision().no_certified_action);
  EXPECT_EQ(&f.selected(), &slow);
}

TEST(ContinuationRule, PreferredFallsBackToTheCertifiersOwnVerdict) {
  HeadOn s;
  CertifierConfig cc;
  cc.pedestrian_horizon = 1;
  const Certifier cert(cc);
  ContingencyLibrary<Unicycle> lib(s.dyn, ContingencyConfig{}, kH);
  lib.generate(s.x0, s.u_prev);
  const Rollout z = s.straight(1.0);
  ASSERT_TRUE(cert.certify(z, s.forecast, s.q.data(), s.obstacles).certified);
  SafetyFilterConfig required;
  required.braking_continuation = true;
  SafetyFilterConfig preferred = required;
  preferred.continuation_rule = ContinuationRule::kPreferred;
  SafetyFilter<Unicycle> a(required, kH), b(preferred, kH);
  for (int i = 0; i < lib.size(); ++i)
    ASSERT_FALSE(
        a.certify(lib.candidate(i), lib, cert, s.forecast, s.q.data(), s.obstacles).certified)
        << to_string(lib.kind(i));
  const FilterDecision da = a.select(&z, lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_TRUE(da.no_certified_action);
  EXPECT_FALSE(da.continuation_certified);
  const FilterDecision db = b.select(&z, lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(db.mode, Mode::kNominal);
  EXPECT_FALSE(db.no_certified_action);  // Theorem 1 needs only the certifier's verdict
  EXPECT_FALSE(db.continuation_certified);
  EXPECT_TRUE(db.selected.certified);
  EXPECT_EQ(&b.selected(), &z);
  // Without a nominal, the weak tier takes the library's rule with the certifier alone.
  const FilterDecision dn = b.select(nullptr, lib, cert, s.forecast, s.q.data(), s.obstacles);
  const FallbackSelection ref = select_fallback(lib, cert, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(dn.no_certified_action, !ref.certificate.certified);
  EXPECT_EQ(dn.candidate, ref.candidate);
  EXPECT_FALSE(dn.continuation_certified);
}

TEST(ContinuationRule, StrongTierStillWinsAndIsReported) {
  Scene far;  // nothing near: the nominal and its continuation are certified
  far.still_pedestrian(8.0, 3.0);
  CertifierConfig cc;
  cc.pedestrian_horizon = 1;
  const Certifier cert(cc);
  ContingencyLibrary<Unicycle> lib(far.dyn, ContingencyConfig{}, kH);
  lib.generate(far.x0, far.u_prev);
  SafetyFilterConfig preferred;
  preferred.braking_continuation = true;
  preferred.continuation_rule = ContinuationRule::kPreferred;
  SafetyFilter<Unicycle> f(preferred, kH);
  const Rollout z = far.straight();
  const FilterDecision& d = f.select(&z, lib, cert, far.forecast, far.q.data(), far.obstacles);
  EXPECT_EQ(d.mode, Mode::kNominal);
  EXPECT_TRUE(d.continuation_certified);
  EXPECT_FALSE(f.offer_nominal(z, lib, cert, far.forecast, far.q.data(), far.obstacles));
  // A weak nominal is not replaced by another weak one.
  HeadOn s;
  f.select(&z, lib, cert, s.forecast, s.q.data(), s.obstacles);
  ASSERT_EQ(f.decision().mode, Mode::kNominal);
  ASSERT_FALSE(f.decision().continuation_certified);
  const Rollout slower = s.straight(0.8);
  ASSERT_TRUE(cert.certify(slower, s.forecast, s.q.data(), s.obstacles).certified);
  EXPECT_FALSE(f.offer_nominal(slower, lib, cert, s.forecast, s.q.data(), s.obstacles));
  EXPECT_EQ(&f.selected(), &z);
}

// The robot 0.05 m inside the 0.05 m margin of a disc on its left.
TEST(ObstacleRecovery, InsideTheMarginARolloutThatGetsNoCloserIsCertified) {
  Scene s;
  s.obstacles.discs.push_back(DiscObstacle{Vec2(0.0, 0.6), 0.25});
  CertifierConfig plain_cfg;
  CertifierConfig rec_cfg;
  rec_cfg.obstacle_recovery = true;
  const Certifier plain(plain_cfg), rec(rec_cfg);
  const Rollout away = s.straight(1.0);  // along +x: the distance to the disc grows
  // The certifier reads the positions only: a roll-out that creeps towards the disc.
  Rollout toward = away;
  for (int tau = 1; tau <= kH; ++tau)
    toward.positions[static_cast<std::size_t>(tau)] = Vec2(0.0, 0.01 * tau);
  ASSERT_LT(plain.disc_residual(away.positions[0], s.obstacles.discs[0]), 0.0);
  const Certificate pa = plain.certify(away, s.forecast, s.q.data(), s.obstacles);
  const Certificate ra = rec.certify(away, s.forecast, s.q.data(), s.obstacles);
  EXPECT_FALSE(pa.certified);
  EXPECT_EQ(pa.binding, Binding::kDisc);
  EXPECT_TRUE(ra.certified);
  EXPECT_FALSE(rec.certify(toward, s.forecast, s.q.data(), s.obstacles).certified);
  for (const Certifier* c : {&plain, &rec})
    for (const Rollout* z :
         {static_cast<const Rollout*>(&away), static_cast<const Rollout*>(&toward)})
      EXPECT_EQ(c->is_certified(*z, s.forecast, s.q.data(), s.obstacles),
                c->certify(*z, s.forecast, s.q.data(), s.obstacles).certified);
  // Outside the margin nothing changes: the same residuals, bit for bit.
  Scene o;
  o.obstacles.discs.push_back(DiscObstacle{Vec2(1.0, 1.2), 0.25});
  const Rollout t = o.straight();
  EXPECT_EQ(plain.certify(t, o.forecast, o.q.data(), o.obstacles).margin,
            rec.certify(t, o.forecast, o.q.data(), o.obstacles).margin);
  // Pedestrians are never relaxed.
  Scene p;
  p.still_pedestrian(0.3, 0.3);
  EXPECT_FALSE(rec.certify(p.straight(), p.forecast, p.q.data(), p.obstacles).certified);
}

TEST(ObstacleRecovery, SegmentsRecoverToo) {
  Scene s;
  s.obstacles.segments.push_back(SegmentObstacle{Vec2(-5.0, 0.37), Vec2(5.0, 0.37)});
  CertifierConfig rec_cfg;
  rec_cfg.obstacle_recovery = true;
  const Certifier plain, rec(rec_cfg);
  Rollout away;
  away.resize(kH, 5, 2);
  Eigen::MatrixXd u(2, kH);
  u.row(0).setConstant(1.0);
  u.row(1).setConstant(-1.0);  // turns right, away from the wall at y = 0.37
  rollout(s.dyn, s.x0, u, away);
  EXPECT_FALSE(plain.certify(away, s.forecast, s.q.data(), s.obstacles).certified);
  EXPECT_TRUE(rec.certify(away, s.forecast, s.q.data(), s.obstacles).certified);
  EXPECT_TRUE(rec.is_certified(away, s.forecast, s.q.data(), s.obstacles));
}

// A wall is two-sided: a roll-out that starts inside its margin and steps through it also gets
// farther from it, step by step. Recovery lets the robot back away from the wall, not pass.
TEST(ObstacleRecovery, ARolloutThatPassesThroughAWallIsNotCertified) {
  Scene s;
  s.obstacles.segments.push_back(SegmentObstacle{Vec2(0.03, -5.0), Vec2(0.03, 5.0)});  // x = 0.03
  CertifierConfig rec_cfg;
  rec_cfg.obstacle_recovery = true;
  const Certifier rec(rec_cfg);
  Rollout through = s.straight(1.0);  // positions only: 0.1 m per step along +x
  Rollout back = through;
  for (int tau = 0; tau <= kH; ++tau) {
    through.positions[static_cast<std::size_t>(tau)] = Vec2(0.1 * tau, 0.0);
    back.positions[static_cast<std::size_t>(tau)] = Vec2(-0.1 * tau, 0.0);
  }
  // Every position of `through` is at least as far from the wall as the start (0.03 m)...
  const SegmentObstacle& wall = s.obstacles.segments[0];
  for (int tau = 1; tau <= kH; ++tau)
    ASSERT_GE(coconav::distance_to_segment(through.positions[static_cast<std::size_t>(tau)], wall.a,
                                           wall.b),
              0.03 - 1e-12);
  // ...but its first leg crosses it.
  const Certificate c = rec.certify(through, s.forecast, s.q.data(), s.obstacles);
  EXPECT_FALSE(c.certified);
  EXPECT_EQ(c.binding, Binding::kSegment);
  EXPECT_EQ(c.tau, 1);
  EXPECT_FALSE(rec.is_certified(through, s.forecast, s.q.data(), s.obstacles));
  EXPECT_TRUE(rec.certify(back, s.forecast, s.q.data(), s.obstacles).certified);
  EXPECT_TRUE(rec.is_certified(back, s.forecast, s.q.data(), s.obstacles));
  // The obstacle-only margin follows the same rule.
  EXPECT_LT(rec.obstacle_margin(through, s.obstacles), 0.0);
  EXPECT_GE(rec.obstacle_margin(back, s.obstacles), 0.0);
  EXPECT_EQ(rec.obstacle_margin(back, StaticObstacles{}), std::numeric_limits<double>::infinity());
  Rollout broken = back;
  broken.positions[3] = Vec2(std::numeric_limits<double>::quiet_NaN(), 0.0);
  EXPECT_EQ(rec.obstacle_margin(broken, s.obstacles), -std::numeric_limits<double>::infinity());
  // The crossing test itself: touching counts, parallel and disjoint do not.
  EXPECT_TRUE(coconav::segments_intersect(Vec2(0, 0), Vec2(1, 0), Vec2(1, -1), Vec2(1, 1)));
  EXPECT_TRUE(coconav::segments_intersect(Vec2(0, 0), Vec2(2, 0), Vec2(1, -1), Vec2(1, 1)));
  EXPECT_FALSE(coconav::segments_intersect(Vec2(0, 0), Vec2(0.9, 0), Vec2(1, -1), Vec2(1, 1)));
  EXPECT_FALSE(coconav::segments_intersect(Vec2(0, 0), Vec2(1, 0), Vec2(0, 1), Vec2(1, 1)));
  EXPECT_TRUE(coconav::segments_intersect(Vec2(0, 0), Vec2(2, 0), Vec2(1, 0), Vec2(3, 0)));
}

// Exact forecasts give scores of exactly 0. Judged against q_raw (the paper's e^raw), a score
// of 0 is a miss as soon as q_raw < 0, and the integrator then pumps the radius up; judged
// against q_eff = max(0, q_raw) it is always covered.
TEST(CalibrationFeedback, ExactForecastsNoLongerInflateTheRadius) {
  ConformalPI raw, eff;
  double worst_raw = 0.0, worst_eff = 0.0;
  for (int k = 0; k < 400; ++k) {
    raw.update(0.0, raw.q_raw());
    eff.update(0.0, std::max(0.0, eff.q_raw()));
    worst_raw = std::max(worst_raw, raw.q_eff());
    worst_eff = std::max(worst_eff, eff.q_eff());
  }
  EXPECT_GT(worst_raw, 0.5);  // the paper's rule inflates the radius from exact forecasts
  EXPECT_EQ(worst_eff, 0.0);  // the effective rule never misses a score of 0
  EXPECT_EQ(eff.misses(), 0);
  EXPECT_GT(raw.misses(), 0);
}

}  // namespace
}  // namespace composition_levers_test
}  // namespace coconav
