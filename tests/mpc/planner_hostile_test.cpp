// SPDX-License-Identifier: MIT
// Hostile per-cycle input to CoCoNavPlanner::step(): non-finite pedestrians and robot states,
// duplicate and reused ids, time going backwards or repeating, empty and oversized crowds, and
// a predictor whose output is malformed. For each: step() returns (it is noexcept: a throw
// would terminate the test), never executes an uncertified nominal, returns a finite command,
// and the fault is visible in StepFaults and charged to B or N in the report and the ledger.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"
#include "mpc/planner_test_support.hpp"

namespace coconav {
namespace planner_hostile_test {
namespace {

using testing::HostilePredictor;
using testing::PredictorFault;
using testing::Walker;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

using Harness = testing::PlannerHarness<Unicycle>;
using Planner = Harness::Planner;
using Tamper = Harness::Tamper;

/// Expects the cycle to have degraded (no nominal) and B_k to be charged in the report and,
/// since the ledger records B_k at step k, in the ledger.
void expect_degraded_with_b(Harness& h, const Planner::Report& r, std::int64_t b_before) {
  EXPECT_NE(r.mode, Mode::kNominal);
  EXPECT_TRUE(r.perception_exception);
  EXPECT_EQ(h.ledger().perception_exceptions, b_before + 1);
}

TEST(PlannerHostile, CleanCrowdRunsCertifiedNominal) {
  // The baseline the other tests degrade from: without faults the nominal is executed.
  Harness h;
  h.clean(10);
  const int nominal = h.clean(30);
  EXPECT_GE(nominal, 25);
  EXPECT_EQ(h.planner().faults().steps_with_fault, 0);
  EXPECT_EQ(h.ledger().pathwise_failures, 0);
}

TEST(PlannerHostile, NonFinitePedestrianPositions) {
  Harness h;
  h.clean(15);
  const std::vector<Vec2> bad = {Vec2(kNan, 1.0), Vec2(1.0, kInf), Vec2(-kInf, kNan)};
  for (const Vec2& p : bad) {
    const std::int64_t b0 = h.ledger().perception_exceptions;
    const Planner::Report& r = h.cycle([&](Planner::Input&, auto& obs) { obs[1].position = p; });
    EXPECT_EQ(r.faults.observations_rejected, 1);
    // A pedestrian of unknown position cannot be shown to be clear: V_k = 1, covered by B_k.
    EXPECT_TRUE(r.violation);
    expect_degraded_with_b(h, r, b0);
    EXPECT_GE(h.clean(15), 5) << "the planner recovers once the input is clean again";
  }
  EXPECT_EQ(h.planner().faults().observations_rejected, 3);
  EXPECT_EQ(h.ledger().pathwise_failures, 0);
}

TEST(PlannerHostile, NonFiniteOrNegativePedestrianRadius) {
  Harness h;
  h.clean(15);
  for (const double radius : {kNan, kInf, -0.1}) {
    const std::int64_t b0 = h.ledger().perception_exceptions;
    const Planner::Report& r =
        h.cycle([&](Planner::Input&, auto& obs) { obs[2].radius_m = radius; });
    EXPECT_EQ(r.faults.observations_rejected, 1);
    expect_degraded_with_b(h, r, b0);
    h.clean(10);
  }
}

TEST(PlannerHostile, NonFiniteRobotState) {
  Harness h;
  h.clean(15);
  for (const int index : {Unicycle::kX, Unicycle::kTheta, Unicycle::kV}) {
    for (const double bad : {kNan, kInf}) {
      const std::int64_t b0 = h.ledger().perception_exceptions;
      const Planner::Report& r = h.cycle([&](Planner::Input& in, auto&) { in.state(index) = bad; });
      const std::int64_t n0 = h.ledger().no_certified;  // N up to the step before the fault
      EXPECT_TRUE(r.faults.state_non_finite);
      EXPECT_EQ(r.mode, Mode::kBraking);
      EXPECT_TRUE(r.no_certified_action);  // N_k = 1
      expect_degraded_with_b(h, r, b0);
      if (index == Unicycle::kX) {
        EXPECT_TRUE(r.violation);  // the robot position is unknown
      }
      h.cycle();
      EXPECT_EQ(h.ledger().no_certified, n0 + 1) << "N_k is recorded with step k+1";
      h.clean(10);
    }
  }
  EXPECT_EQ(h.planner().faults().state_non_finite, 6);
  EXPECT_EQ(h.ledger().pathwise_failures, 0);
}

TEST(PlannerHostile, DuplicateIdsInOneFrame) {
  Harness h;
  h.clean(15);
  const std::int64_t b0 = h.ledger().perception_exceptions;
  // Two different positions under one id: which one is the pedestrian is ambiguous.
  const Planner::Report& r = h.cycle([](Planner::Input&, auto& obs) {
    PedestrianObservation twin = obs[0];
    twin.position += Vec2(0.8, 0.3);
    obs.push_back(twin);
  });
  EXPECT_EQ(r.faults.observations_rejected, 1);
  expect_degraded_with_b(h, r, b0);
  // The same entry repeated verbatim is rejected too (one rule for every duplicate).
  const Planner::Report& r2 = h.cycle([](Planner::Input&, auto& obs) { obs.push_back(obs[3]); });
  EXPECT_EQ(r2.faults.observations_rejected, 1);
  EXPECT_NE(r2.mode, Mode::kNominal);
  EXPECT_GE(h.clean(15), 5);
}

TEST(PlannerHostile, ReusedIds) {
  Harness h;
  h.clean(15);
  // Walker 0 leaves the tracker for three frames: B at the frame it vanishes (a relevant
  // track of the last forecast is missing).
  const std::int64_t b0 = h.ledger().perception_exceptions;
  const Planner::Report& gone = h.cycle([](Planner::Input&, auto& obs) { obs.erase(obs.begin()); });
  EXPECT_TRUE(gone.perception_exception);
  EXPECT_EQ(h.ledger().perception_exceptions, b0 + 1);
  h.cycle([](Planner::Input&, auto& obs) { obs.erase(obs.begin()); });
  h.cycle([](Planner::Input&, auto& obs) { obs.erase(obs.begin()); });
  // Id 0 comes back on somebody else, 1.5 m away: a new segment that the last forecast did
  // not cover, so B again, and the track restarts.
  h.walkers()[0].p += Vec2(1.0, 1.1);
  const Planner::Report& back = h.cycle();
  EXPECT_TRUE(back.perception_exception);
  const int i0 = h.planner().tracks().find(0);
  ASSERT_GE(i0, 0);
  EXPECT_EQ(h.planner().tracks().length(i0), 1);
  EXPECT_GE(h.clean(20), 5);
  // Immediate reuse (a tracker swapping two ids between frames) is not detectable: it is a
  // forecast miss, which the calibrator charges to e; the invariants (checked every cycle by
  // the harness) and the pathwise inequality still hold.
  std::swap(h.walkers()[0].id, h.walkers()[2].id);
  h.clean(30);
  EXPECT_EQ(h.ledger().pathwise_failures, 0);
}

TEST(PlannerHostile, ExceptionRadiusDecidesWhichVanishedTracksAreCharged) {
  // PlannerConfig::exception_radius_m only decides what the ledger charges to B: two planners
  // that differ in it alone issue the same commands on the same input. Walker 0 starts 1.5 m
  // to the robot's left, walker 1 3.2 m away on its right (behind); both vanish from the
  // tracker within the first second, before the robot has moved far.
  PlannerConfig narrow = testing::deterministic_config();
  narrow.exception_radius_m = 2.5;  // the default
  PlannerConfig wide = narrow;
  wide.exception_radius_m = kInf;  // the relevance radius, 5 m
  Harness hn(narrow);
  Harness hw(wide);
  for (Harness* h : {&hn, &hw}) h->walkers()[0].p = Vec2(-1.5, 0.0);
  for (int i = 0; i < 4; ++i) {
    const Planner::Report& rn = hn.cycle();
    const Planner::Report& rw = hw.cycle();
    ASSERT_EQ(rn.command, rw.command) << "cycle " << i;
    ASSERT_EQ(rn.mode, rw.mode) << "cycle " << i;
  }
  const auto drop = [](TrackId id) {
    return [id](Planner::Input&, std::vector<PedestrianObservation>& obs) {
      for (std::size_t i = 0; i < obs.size(); ++i) {
        if (obs[i].id == id) {
          obs.erase(obs.begin() + static_cast<std::ptrdiff_t>(i));
          return;
        }
      }
    };
  };
  const auto distance = [](Harness& h, int walker) {
    return (h.walkers()[static_cast<std::size_t>(walker)].p - h.state().head<2>()).norm();
  };
  // Walker 1, beyond 2.5 m, could not reach the robot's clearance within one step: charged
  // only when B is judged within the whole relevance radius.
  ASSERT_GT(distance(hn, 1), 3.0);
  const std::int64_t bn = hn.ledger().perception_exceptions;
  const std::int64_t bw = hw.ledger().perception_exceptions;
  EXPECT_FALSE(hn.cycle(drop(1)).perception_exception);
  EXPECT_TRUE(hw.cycle(drop(1)).perception_exception);
  EXPECT_EQ(hn.ledger().perception_exceptions, bn);
  EXPECT_EQ(hw.ledger().perception_exceptions, bw + 1);
  hn.walkers().erase(hn.walkers().begin() + 1);
  hw.walkers().erase(hw.walkers().begin() + 1);
  // Walker 0, within 2 m, is charged in both.
  ASSERT_LT(distance(hn, 0), 2.0);
  EXPECT_TRUE(hn.cycle(drop(0)).perception_exception);
  EXPECT_TRUE(hw.cycle(drop(0)).perception_exception);
  // A walker born 2 m from the robot is charged in both, one born 4 m away only with the wide
  // radius.
  hn.clean(5);
  hw.clean(5);
  for (Harness* h : {&hn, &hw}) {
    const Vec2 robot = h->state().head<2>();
    h->walkers().push_back({40, robot + Vec2(4.0, 0.0), Vec2(0.0, 0.6), 0.25});
  }
  EXPECT_FALSE(hn.cycle().perception_exception);
  EXPECT_TRUE(hw.cycle().perception_exception);
  hn.clean(5);
  hw.clean(5);
  for (Harness* h : {&hn, &hw}) {
    const Vec2 robot = h->state().head<2>();
    h->walkers().push_back({41, robot + Vec2(-2.0, 0.5), Vec2(0.0, 0.6), 0.25});
  }
  EXPECT_TRUE(hn.cycle().perception_exception);
  EXPECT_TRUE(hw.cycle().perception_exception);
  EXPECT_EQ(hn.ledger().pathwise_failures, 0);
  EXPECT_EQ(hw.ledger().pathwise_failures, 0);
  // Same commands all along: the robots are where each other is.
  EXPECT_EQ(hn.state(), hw.state());
}

TEST(PlannerHostile, TimeGoingBackwardsOrRepeating) {
  Harness h;
  h.clean(15);
  const auto expect_rejected = [&](const Planner::Report& r) {
    EXPECT_TRUE(r.faults.time_rejected);
    EXPECT_EQ(r.mode, Mode::kBraking);
    EXPECT_TRUE(r.no_certified_action);
    EXPECT_TRUE(r.perception_exception);
  };
  const double last = h.time() - 0.2;  // stamp of the last accepted frame
  for (const double stamp : {last, last - 1.0, -1e9, kNan, kInf, -kInf}) {
    const std::int64_t b0 = h.ledger().perception_exceptions;
    const double saved = h.time();
    h.time() = stamp;
    const Planner::Report& r = h.cycle();
    const std::int64_t n0 = h.ledger().no_certified;
    expect_rejected(r);
    EXPECT_EQ(h.ledger().perception_exceptions, b0 + 1);
    h.time() = saved + 0.2;  // the clean clock resumes after the rejected frame
    h.cycle();
    EXPECT_EQ(h.ledger().no_certified, n0 + 1) << "stamp " << stamp;
  }
  EXPECT_EQ(h.planner().faults().time_rejected, 6);
  EXPECT_GE(h.clean(20), 10);
  EXPECT_EQ(h.ledger().pathwise_failures, 0);
}

TEST(PlannerHostile, NonFiniteTimeOnTheFirstCycleDoesNotLockThePlanner) {
  // Regression: a NaN stamp on the first call used to be accepted, after which every later
  // stamp compared as "not increasing" and the planner braked forever.
  for (const double first : {kNan, kInf}) {
    Harness h;
    h.time() = first;
    const Planner::Report& r = h.cycle();
    EXPECT_TRUE(r.faults.time_rejected);
    EXPECT_EQ(r.mode, Mode::kBraking);
    h.time() = 0.2;
    EXPECT_GE(h.clean(30), 15);
    EXPECT_EQ(h.planner().faults().time_rejected, 1);
  }
}

TEST(PlannerHostile, ZeroPedestrians) {
  Harness h;
  h.walkers().clear();
  h.clean(5);
  // Both spellings of "nobody": an empty vector and a null pointer.
  for (int i = 0; i < 10; ++i) {
    const Planner::Report& r = h.cycle([i](Planner::Input& in, auto&) {
      if (i % 2 == 1) in.pedestrians = nullptr;
    });
    EXPECT_EQ(r.mode, Mode::kNominal);
    EXPECT_TRUE(r.selected.certified);
    EXPECT_FALSE(r.perception_exception);
    EXPECT_FALSE(r.faults.any());
    EXPECT_EQ(r.tracked, 0);
  }
}

TEST(PlannerHostile, FiveHundredPedestriansAboveCapacity) {
  // 500 pedestrians (capacity 64) on a 40 m x 40 m square around the robot, none closer than
  // 1.5 m. The history keeps 64, the other 436 are overflow: B_k = 1 and no nominal.
  Harness h;
  h.clean(5);
  std::mt19937 rng(5001u);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  std::vector<Vec2> crowd;
  while (crowd.size() < 500) {
    const Vec2 p(u(rng), u(rng));
    if (p.norm() > 1.5) crowd.push_back(p);
  }
  const Tamper flood = [&](Planner::Input& in, auto& obs) {
    const Vec2 robot(in.state(0), in.state(1));
    obs.clear();
    for (std::size_t j = 0; j < crowd.size(); ++j)
      obs.push_back({static_cast<TrackId>(100 + j), robot + crowd[j], 0.25});
  };
  for (int i = 0; i < 5; ++i) {
    const std::int64_t b0 = h.ledger().perception_exceptions;
    const Planner::Report& r = h.cycle(flood);
    EXPECT_EQ(r.faults.observations_rejected, 436);
    EXPECT_EQ(h.planner().tracks().size(), 64);
    expect_degraded_with_b(h, r, b0);
  }
  EXPECT_GE(h.clean(20), 5);
  EXPECT_EQ(h.ledger().pathwise_failures, 0);
}

TEST(PlannerHostile, PredictorReplacesTheForecastWithAnotherHorizon) {
  Harness h;
  h.clean(15);
  h.predictor().fault = PredictorFault::kWrongHorizon;
  const Planner::Report& r = h.cycle();
  const std::int64_t n0 = h.ledger().no_certified;
  EXPECT_TRUE(r.faults.predictor_failed);
  EXPECT_EQ(r.mode, Mode::kBraking);
  EXPECT_TRUE(r.no_certified_action);
  h.predictor().fault = PredictorFault::kNone;
  h.cycle();
  EXPECT_EQ(h.ledger().no_certified, n0 + 1);
  // The planner restored its forecast storage: the well-behaved predictor works again.
  EXPECT_GE(h.clean(15), 5);
  EXPECT_EQ(h.planner().faults().predictor_failed, 1);
}

TEST(PlannerHostile, PredictorOutputMissingOrNonFinite) {
  struct Case {
    PredictorFault fault;
    bool incomplete;  // StepFaults::forecast_incomplete, else predictor_failed
  };
  for (const Case c :
       {Case{PredictorFault::kMissingTrack, true}, Case{PredictorFault::kNanPoint, false},
        Case{PredictorFault::kInfPoint, false}}) {
    Harness h;
    h.clean(15);
    h.predictor().fault = c.fault;
    std::int64_t n0 = 0;
    for (int i = 0; i < 3; ++i) {
      const Planner::Report& r = h.cycle();
      if (i == 0) n0 = h.ledger().no_certified;
      EXPECT_EQ(r.faults.forecast_incomplete, c.incomplete);
      EXPECT_EQ(r.faults.predictor_failed, !c.incomplete);
      // Nothing can be certified against a pedestrian without a usable forecast.
      EXPECT_EQ(r.mode, Mode::kBraking);
      EXPECT_TRUE(r.no_certified_action);
    }
    h.predictor().fault = PredictorFault::kNone;
    h.cycle();
    EXPECT_EQ(h.ledger().no_certified, n0 + 3);
    EXPECT_GE(h.clean(15), 5);
    EXPECT_EQ(h.ledger().pathwise_failures, 0);
  }
}

TEST(PlannerHostile, PredictorCannotShrinkPedestriansOrAddGhosts) {
  Harness h;
  h.clean(15);
  h.predictor().fault = PredictorFault::kShrunkRadius;
  const Planner::Report& r = h.cycle();
  EXPECT_FALSE(r.faults.any());
  ASSERT_EQ(h.planner().forecast().size(), 4);
  for (int j = 0; j < 4; ++j) EXPECT_EQ(h.planner().forecast().radius(j), 0.25);
  // Entries for ids that are not tracked (here with NaN points) are ignored.
  h.predictor().fault = PredictorFault::kExtraTracks;
  int nominal = 0;
  for (int i = 0; i < 10; ++i) {
    const Planner::Report& e = h.cycle();
    EXPECT_FALSE(e.faults.any());
    nominal += e.mode == Mode::kNominal ? 1 : 0;
  }
  EXPECT_GE(nominal, 8);
  EXPECT_EQ(h.planner().forecast().size(), 4);
}

TEST(PlannerHostile, NonFiniteReferenceAndObstacles) {
  Harness h;
  h.clean(15);
  // A NaN goal makes the nominal unusable: a certified contingency or the brake follows.
  const Planner::Report& r =
      h.cycle([](Planner::Input& in, auto&) { in.reference.goal = Vec2(kNan, 3.0); });
  EXPECT_TRUE(r.faults.solver_unusable);
  EXPECT_NE(r.mode, Mode::kNominal);
  // A NaN obstacle makes every certificate invalid: the brake, N_k = 1.
  StaticObstacles bad;
  bad.discs.push_back({Vec2(kNan, 0.0), 0.3});
  const Planner::Report& o = h.cycle([&](Planner::Input& in, auto&) { in.obstacles = &bad; });
  const std::int64_t n0 = h.ledger().no_certified;
  EXPECT_EQ(o.mode, Mode::kBraking);
  EXPECT_TRUE(o.no_certified_action);
  EXPECT_EQ(o.selected.binding, Binding::kInvalidInput);
  h.cycle();
  EXPECT_EQ(h.ledger().no_certified, n0 + 1);
}

}  // namespace
}  // namespace planner_hostile_test
}  // namespace coconav
