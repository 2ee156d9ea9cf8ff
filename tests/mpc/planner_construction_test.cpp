// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"

namespace coconav {
namespace planner_construction_test {
namespace {

TEST(PlannerConstruction, PredictorWithAnotherHorizonIsAConfigurationError) {
  // ConstantVelocityPredictor{} forecasts 12 steps; a planner with H = 8 would see it fail on
  // every cycle and brake forever, so the constructor refuses the pair, naming the field.
  PlannerConfig c;
  c.horizon = 8;
  try {
    CoCoNavPlanner<Unicycle> p(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor{}, c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "PlannerConfig::horizon");
  }
  // The matching predictor is accepted.
  ConstantVelocityConfig pc;
  pc.horizon = 8;
  EXPECT_NO_THROW(
      (CoCoNavPlanner<Unicycle>(Unicycle(UnicycleConfig{}), ConstantVelocityPredictor(pc), c)));
}

}  // namespace
}  // namespace planner_construction_test
}  // namespace coconav
