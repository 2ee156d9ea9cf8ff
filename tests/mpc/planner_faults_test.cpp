// SPDX-License-Identifier: MIT
// Faults inside the composition: the nominal solver fails, the user's dynamics returns NaN,
// the predictor returns NaN or throws, the solve overruns its deadline. In every cycle the
// robot executes a certified roll-out or the brake, never an uncertified nominal; each fault
// is flagged in StepFaults, tallied in CoCoNavPlanner::faults(), and its effect (no nominal,
// N_k when nothing could be certified) is in the ledger.
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"
#include "mpc/planner_test_support.hpp"

namespace coconav {
namespace planner_faults_test {
namespace {

using testing::deterministic_config;
using testing::GlitchyUnicycle;
using testing::PlannerHarness;
using testing::PredictorFault;

using Harness = PlannerHarness<Unicycle>;

TEST(PlannerFaults, SolverFailureFallsBackToACertifiedContingencyOrTheBrake) {
  Harness h;
  h.clean(15);
  h.planner().nominal_planner().force_failure_for_testing(true);
  constexpr int kFaulty = 10;
  LedgerReport before;
  for (int i = 0; i < kFaulty; ++i) {
    // The ledger records the mode of step k at step k+1: after the first faulty cycle it holds
    // every clean step, and each later cycle adds one faulty one.
    if (i == 1) before = h.ledger();
    const Harness::Planner::Report& r = h.cycle();
    EXPECT_TRUE(r.faults.solver_unusable);
    EXPECT_EQ(r.solver.status, MpcStatus::kFailed);
    EXPECT_NE(r.mode, Mode::kNominal);
    // The crowd leaves room: a library manoeuvre is certified, so N_k = 0.
    EXPECT_TRUE(r.selected.certified);
  }
  h.planner().nominal_planner().force_failure_for_testing(false);
  h.cycle();  // records the mode of the last faulty cycle
  const LedgerReport after = h.ledger();
  EXPECT_EQ(after.nominal - before.nominal, 0);
  EXPECT_EQ((after.contingency + after.braking) - (before.contingency + before.braking), kFaulty);
  EXPECT_EQ(after.steps - before.steps, kFaulty);
  EXPECT_EQ(h.planner().faults().solver_unusable, kFaulty);
  EXPECT_GE(h.clean(15), 10) << "nominal planning resumes";
  EXPECT_EQ(h.ledger().pathwise_failures, 0);
}

TEST(PlannerFaults, NanFromTheUsersDynamics) {
  // NaN on every 37th step() call: a roll-out (H = 12 calls, more inside the solver) is
  // poisoned now and then; whichever is poisoned is rejected (unusable or not certified).
  PlannerHarness<GlitchyUnicycle> h(deterministic_config(), GlitchyUnicycle{});
  h.clean(15);
  GlitchyUnicycle::Control& glitch = h.model().control();
  glitch.period = 37;
  glitch.enabled = true;
  int unusable = 0;
  for (int i = 0; i < 20; ++i) unusable += h.cycle().faults.solver_unusable ? 1 : 0;
  EXPECT_GT(unusable, 0);
  // NaN on every call: nothing can be rolled out, the brake's first command (finite: it
  // comes from stop_control) is executed with N_k = 1.
  glitch.period = 1;
  LedgerReport before;
  for (int i = 0; i < 5; ++i) {
    const auto& r = h.cycle();
    if (i == 0) before = h.ledger();  // holds the steps before this phase
    EXPECT_EQ(r.mode, Mode::kBraking);
    EXPECT_TRUE(r.no_certified_action);
    EXPECT_EQ(r.selected.binding, Binding::kInvalidInput);
    EXPECT_TRUE(r.faults.solver_unusable);
  }
  glitch.enabled = false;
  h.cycle();
  const LedgerReport after = h.ledger();
  EXPECT_GT(glitch.nans, 0);
  EXPECT_EQ(after.nominal - before.nominal, 0);
  EXPECT_EQ(after.braking - before.braking, 5);
  EXPECT_EQ(after.no_certified - before.no_certified, 5);
  EXPECT_EQ(h.planner().faults().solver_unusable, unusable + 5);
  EXPECT_GE(h.clean(20), 10);
  EXPECT_EQ(h.ledger().pathwise_failures, 0);
}

TEST(PlannerFaults, PredictorNanOrThrow) {
  for (const PredictorFault fault :
       {PredictorFault::kNanPoint, PredictorFault::kThrow, PredictorFault::kReturnFalse}) {
    Harness h;
    h.clean(15);
    h.predictor().fault = fault;
    std::int64_t n0 = 0;
    for (int i = 0; i < 4; ++i) {
      const Harness::Planner::Report& r = h.cycle();
      if (i == 0) n0 = h.ledger().no_certified;  // N of the steps before the fault
      EXPECT_TRUE(r.faults.predictor_failed);
      EXPECT_EQ(r.faults.predictor_threw, fault == PredictorFault::kThrow);
      EXPECT_EQ(r.mode, Mode::kBraking);
      EXPECT_TRUE(r.no_certified_action);
      // No nominal solve without a forecast.
      EXPECT_FALSE(r.faults.solver_unusable);
    }
    h.predictor().fault = PredictorFault::kNone;
    h.cycle();
    EXPECT_EQ(h.ledger().no_certified, n0 + 4);
    EXPECT_EQ(h.planner().faults().predictor_failed, 4);
    EXPECT_EQ(h.planner().faults().predictor_threw, fault == PredictorFault::kThrow ? 4 : 0);
    EXPECT_GE(h.clean(15), 10);
    EXPECT_EQ(h.ledger().pathwise_failures, 0);
  }
}

TEST(PlannerFaults, BlownDeadlineDiscardsTheNominal) {
  PlannerConfig c = deterministic_config();
  c.deadline_s = 1e-12;  // no solve is that fast
  Harness h(c);
  constexpr int kCycles = 30;
  for (int i = 0; i < kCycles; ++i) {
    const Harness::Planner::Report& r = h.cycle();
    EXPECT_TRUE(r.faults.deadline_exceeded);
    EXPECT_NE(r.mode, Mode::kNominal);
    // From rest in free space the hold manoeuvre (zero command) is certified.
    EXPECT_TRUE(r.selected.certified);
  }
  EXPECT_EQ(h.ledger().nominal, 0);
  EXPECT_EQ(h.planner().faults().deadline_exceeded, kCycles);
  EXPECT_EQ(h.planner().faults().steps_with_fault, kCycles);
  EXPECT_EQ(h.ledger().pathwise_failures, 0);
}

TEST(PlannerFaults, ResetClearsTheTally) {
  PlannerConfig c = deterministic_config();
  c.deadline_s = 1e-12;
  Harness h(c);
  h.clean(3);
  EXPECT_EQ(h.planner().faults().deadline_exceeded, 3);
  h.planner().reset();
  EXPECT_EQ(h.planner().faults().steps, 0);
  EXPECT_EQ(h.planner().faults().deadline_exceeded, 0);
}

}  // namespace
}  // namespace planner_faults_test
}  // namespace coconav
