// SPDX-License-Identifier: MIT
#include "coconav/predict/constant_velocity.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "coconav/predict/predictor.hpp"

namespace coconav {
namespace predict_constant_velocity_test {
namespace {

PedestrianObservation ped(TrackId id, double x, double y) {
  PedestrianObservation o;
  o.id = id;
  o.position = Vec2(x, y);
  o.radius_m = 0.3;
  return o;
}

// Not a predictor: wrong signature. The trait must tell.
struct NotAPredictor {
  void operator()(const TrackHistory&) const {}
};
struct LambdaLike {
  bool operator()(const TrackHistory&, Forecast& out) { return out.empty(); }
};

TEST(PredictorContract, TraitAndConcept) {
  static_assert(is_predictor_v<ConstantVelocityPredictor>);
  static_assert(is_predictor_v<LambdaLike>);
  static_assert(!is_predictor_v<NotAPredictor>);
  static_assert(!is_predictor_v<int>);
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
  static_assert(PredictorFor<ConstantVelocityPredictor>);
  static_assert(!PredictorFor<NotAPredictor>);
#endif
  auto lambda = [](const TrackHistory& t, Forecast&) { return t.empty(); };
  EXPECT_TRUE(is_predictor_v<decltype(lambda)>);
}

TEST(ConstantVelocityConfig, ValidateNamesTheField) {
  ConstantVelocityConfig c;
  c.horizon = 0;
  try {
    ConstantVelocityPredictor p(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "ConstantVelocityConfig::horizon");
  }
  c = ConstantVelocityConfig{};
  c.history_length = 0;
  EXPECT_THROW(c.validate(), ConfigError);
  EXPECT_EQ(ConstantVelocityPredictor{}.config().horizon, 12);
}

TEST(ConstantVelocity, VelocityOverLastLPoints) {
  TrackHistoryConfig hc;
  hc.history_length = 8;
  TrackHistory t(hc);
  // x = 0, 1, 3, 6, 10 at steps 0..4 (id 1), y = 0.
  const double xs[] = {0, 1, 3, 6, 10};
  for (int k = 0; k < 5; ++k) t.update(k, {ped(1, xs[k], 0.0)});
  ConstantVelocityConfig c;
  c.history_length = 3;  // m = min(5, 3) = 3 -> v = (10 - 3) / 2 = 3.5 per step
  c.horizon = 4;
  ConstantVelocityPredictor p(c);
  Forecast f(4, 8);
  ASSERT_TRUE(p(t, f));
  ASSERT_EQ(f.size(), 1);
  EXPECT_EQ(f.id(0), 1);
  EXPECT_DOUBLE_EQ(f.radius(0), 0.3);
  EXPECT_DOUBLE_EQ(f.at(0, 1).x(), 13.5);
  EXPECT_DOUBLE_EQ(f.at(0, 4).x(), 24.0);  // 10 + 4 * 3.5
  EXPECT_DOUBLE_EQ(f.at(0, 4).y(), 0.0);
  // With L = 8 all 5 points count: v = (10 - 0) / 4 = 2.5 -> tau 2 at 15.
  c.history_length = 8;
  f.clear();
  ASSERT_TRUE(ConstantVelocityPredictor(c)(t, f));
  EXPECT_DOUBLE_EQ(f.at(0, 2).x(), 15.0);
}

TEST(ConstantVelocity, SinglePointMeansStanding) {
  TrackHistory t(TrackHistoryConfig{});
  t.update(0, {ped(4, 2.0, -1.0)});
  ConstantVelocityPredictor p;
  Forecast f(12, 4);
  ASSERT_TRUE(p(t, f));
  EXPECT_DOUBLE_EQ(f.at(0, 12).x(), 2.0);
  EXPECT_DOUBLE_EQ(f.at(0, 12).y(), -1.0);
}

TEST(ConstantVelocity, WrongHorizonLeavesOutputUntouched) {
  TrackHistory t(TrackHistoryConfig{});
  t.update(0, {ped(1, 0, 0)});
  ConstantVelocityPredictor p;  // H = 12
  Forecast f(5, 4);
  EXPECT_FALSE(p(t, f));
  EXPECT_TRUE(f.empty());
}

TEST(ConstantVelocity, CapacityLimitGivesPartialForecastInHistoryOrder) {
  TrackHistory t(TrackHistoryConfig{});
  t.update(0, {ped(1, 0, 0), ped(2, 1, 0), ped(3, 2, 0)});
  ConstantVelocityPredictor p;
  Forecast f(12, 2);
  EXPECT_FALSE(p(t, f));
  ASSERT_EQ(f.size(), 2);
  EXPECT_EQ(f.id(0), 1);
  EXPECT_EQ(f.id(1), 2);
}

TEST(ConstantVelocity, EmptyHistoryIsSuccess) {
  TrackHistory t(TrackHistoryConfig{});
  ConstantVelocityPredictor p;
  Forecast f(12, 2);
  EXPECT_TRUE(p(t, f));
  EXPECT_TRUE(f.empty());
}

}  // namespace
}  // namespace predict_constant_velocity_test
}  // namespace coconav
