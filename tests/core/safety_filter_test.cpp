// SPDX-License-Identifier: MIT
#include "coconav/safety/safety_filter.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "coconav/models/rollout.hpp"
#include "coconav/models/unicycle.hpp"

namespace coconav {
namespace safety_filter_test {
namespace {

// Same scene as contingency_selection_test: robot at the origin heading +x at 1 m/s, H = 10,
// a still pedestrian at (1.9, 0) (certificate needs x <= 1.18 on the axis).
struct Scene {
  Unicycle dyn{UnicycleConfig{}};
  Forecast forecast{10, 4};
  std::vector<double> q = std::vector<double>(10, 0.0);
  StaticObstacles obstacles;
  double x0[5] = {0.0, 0.0, 0.0, 1.0, 0.0};
  double u_prev[2] = {1.0, 0.0};
  ContingencyLibrary<Unicycle> library{dyn, ContingencyConfig{}, 10};
  Certifier certifier;
  Scene() {
    forecast.add(11, 0.25);
    for (int tau = 1; tau <= 10; ++tau) forecast.at(0, tau) = Vec2(1.9, 0.0);
    library.generate(x0, u_prev);
  }
  // A nominal roll-out that turns away at full rate (omega_cmd = 1): it curves off the axis.
  Rollout nominal_turning_away() const {
    Rollout z;
    z.resize(10, 5, 2);
    Eigen::MatrixXd u(2, 10);
    u.row(0).setConstant(1.0);
    u.row(1).setConstant(1.0);
    rollout(dyn, x0, u, z);
    return z;
  }
  // A nominal roll-out straight through the pedestrian.
  Rollout nominal_straight() const {
    Rollout z;
    z.resize(10, 5, 2);
    Eigen::MatrixXd u(2, 10);
    u.row(0).setConstant(1.0);
    u.row(1).setZero();
    rollout(dyn, x0, u, z);
    return z;
  }
};

TEST(SafetyFilter, CertifiedNominalIsExecuted) {
  Scene s;
  const Rollout nominal = s.nominal_turning_away();
  ASSERT_TRUE(s.certifier.certify(nominal, s.forecast, s.q.data(), {}).certified);
  SafetyFilter<Unicycle> filter;
  const FilterDecision& d =
      filter.select(&nominal, s.library, s.certifier, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(d.mode, Mode::kNominal);
  EXPECT_EQ(d.kind, ContingencyKind::kNone);
  EXPECT_TRUE(d.nominal_available);
  EXPECT_TRUE(d.nominal.certified);
  EXPECT_FALSE(d.no_certified_action);
  EXPECT_FALSE(d.library_evaluated);  // line 7: the library is not consulted
  EXPECT_EQ(&filter.selected(), &nominal);
  EXPECT_EQ(filter.first_control()[0], 1.0);
  EXPECT_EQ(filter.first_control()[1], 1.0);
}

TEST(SafetyFilter, RejectedNominalHandsOverToTheLibrary) {
  Scene s;
  const Rollout nominal = s.nominal_straight();
  SafetyFilter<Unicycle> filter;
  const FilterDecision& d =
      filter.select(&nominal, s.library, s.certifier, s.forecast, s.q.data(), s.obstacles);
  EXPECT_FALSE(d.nominal.certified);
  EXPECT_EQ(d.nominal.track_id, 11);
  EXPECT_EQ(d.mode, Mode::kContingency);
  EXPECT_TRUE(d.library_evaluated);
  EXPECT_EQ(d.candidates_certified, 5);
  EXPECT_TRUE(d.selected.certified);
  EXPECT_FALSE(d.no_certified_action);
  const FallbackSelection f =
      select_fallback(s.library, s.certifier, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(d.candidate, f.candidate);
  EXPECT_EQ(d.kind, f.kind);
  EXPECT_EQ(&filter.selected(), &s.library.candidate(f.candidate));
}

TEST(SafetyFilter, MissingNominalIsTreatedAsNotCertified) {
  Scene s;
  SafetyFilter<Unicycle> filter;
  const Rollout nominal = s.nominal_straight();
  const FilterDecision with =
      filter.select(&nominal, s.library, s.certifier, s.forecast, s.q.data(), s.obstacles);
  const FilterDecision& without =
      filter.select(nullptr, s.library, s.certifier, s.forecast, s.q.data(), s.obstacles);
  EXPECT_FALSE(without.nominal_available);
  EXPECT_EQ(without.nominal.binding, Binding::kInvalidInput);
  EXPECT_EQ(without.mode, with.mode);
  EXPECT_EQ(without.candidate, with.candidate);
  EXPECT_EQ(without.selected.margin, with.selected.margin);
}

TEST(SafetyFilter, BoxedInBrakesAndRecordsN) {
  Scene s;
  s.forecast.clear();
  const Vec2 around[4] = {Vec2(0.3, 0), Vec2(-0.3, 0), Vec2(0, 0.3), Vec2(0, -0.3)};
  for (int j = 0; j < 4; ++j) {
    s.forecast.add(20 + j, 0.25);
    for (int tau = 1; tau <= 10; ++tau) s.forecast.at(j, tau) = around[j];
  }
  SafetyFilter<Unicycle> filter;
  const FilterDecision& d =
      filter.select(nullptr, s.library, s.certifier, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(d.mode, Mode::kBraking);
  EXPECT_EQ(d.kind, ContingencyKind::kBrake);
  EXPECT_EQ(d.candidate, -1);
  EXPECT_EQ(d.candidates_certified, 0);
  EXPECT_TRUE(d.no_certified_action);  // N_k = 1
  EXPECT_FALSE(d.selected.certified);
  EXPECT_EQ(&filter.selected(), &s.library.braking());
  EXPECT_EQ(filter.first_control()[0], 0.0);  // stop_control: v_cmd = 0
}

TEST(SafetyFilter, InvalidThresholdsNeverCertify) {
  // NaN q_eff: nothing certifies, not even a nominal that would otherwise pass -> braking, N = 1.
  Scene s;
  const Rollout nominal = s.nominal_turning_away();
  s.q[3] = std::nan("");
  SafetyFilter<Unicycle> filter;
  const FilterDecision& d =
      filter.select(&nominal, s.library, s.certifier, s.forecast, s.q.data(), s.obstacles);
  EXPECT_EQ(d.mode, Mode::kBraking);
  EXPECT_TRUE(d.no_certified_action);
  EXPECT_EQ(d.selected.binding, Binding::kInvalidInput);
}

TEST(Mode, ToString) {
  EXPECT_STREQ(to_string(Mode::kNominal), "nominal");
  EXPECT_STREQ(to_string(Mode::kContingency), "contingency");
  EXPECT_STREQ(to_string(Mode::kBraking), "braking");
}

}  // namespace
}  // namespace safety_filter_test
}  // namespace coconav
