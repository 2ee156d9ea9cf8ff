// SPDX-License-Identifier: MIT
#include "coconav/contingency/library.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "coconav/models/double_integrator.hpp"
#include "coconav/models/unicycle.hpp"

namespace coconav {
namespace contingency_library_test {
namespace {

// A holonomic robot commanded in acceleration, used to show the customization point; a distinct
// type so that the specialization below stays local to this test.
struct HoloRobot : DoubleIntegrator {
  using DoubleIntegrator::DoubleIntegrator;
};

}  // namespace
}  // namespace contingency_library_test

/// Example specialization for an acceleration-commanded model: kSlow drives the velocity towards
/// s * v0 (v0 = velocity at x_k), kStraightBrake is the model's own stop_control; the turning
/// brakes are not expressible and are absent.
template <>
struct ContingencyPolicy<contingency_library_test::HoloRobot> {
  static bool command(const contingency_library_test::HoloRobot& d, const ContingencyRequest& req,
                      const double* x0, const double* u_prev, const double* x, int /*t*/,
                      double* u) noexcept {
    const double dt = d.dt();
    switch (req.kind) {
      case ContingencyKind::kHold:
        if (u_prev == nullptr) return false;
        u[0] = u_prev[0];
        u[1] = u_prev[1];
        return true;
      case ContingencyKind::kSlow:
        u[0] = (req.scale * x0[contingency_library_test::HoloRobot::kVx] -
                x[contingency_library_test::HoloRobot::kVx]) /
               dt;
        u[1] = (req.scale * x0[contingency_library_test::HoloRobot::kVy] -
                x[contingency_library_test::HoloRobot::kVy]) /
               dt;
        return true;
      case ContingencyKind::kStraightBrake:
        d.stop_control(x, u);
        return true;
      default:
        return false;
    }
  }
};

namespace contingency_library_test {
namespace {

UnicycleConfig unicycle_config() {
  UnicycleConfig c;  // dt 0.2, v in [0, 1], |omega| <= 1, a_max 1, alpha_max 2
  return c;
}

// Re-simulates `z` from its first state with its own controls and checks that it is exactly the
// roll-out the dynamics produce, that the controls lie in U, and that positions match states.
template <class D>
void expect_admissible(const D& dyn, const Rollout& z, const std::string& what) {
  constexpr int nx = D::kStateSize;
  constexpr int nu = D::kControlSize;
  for (int t = 0; t < z.horizon(); ++t) {
    double next[nx];
    dyn.template step<double>(z.states.col(t).data(), z.controls.col(t).data(), next);
    for (int i = 0; i < nx; ++i) EXPECT_EQ(next[i], z.states(i, t + 1)) << what << " t=" << t;
    for (int i = 0; i < nu; ++i) {
      EXPECT_GE(z.controls(i, t), dyn.control_lower(i)) << what;
      EXPECT_LE(z.controls(i, t), dyn.control_upper(i)) << what;
    }
  }
  for (int t = 0; t <= z.horizon(); ++t)
    EXPECT_EQ(z.positions[t], dyn.template position<double>(z.states.col(t).data())) << what;
}

TEST(ContingencyConfig, ValidateNamesTheField) {
  const auto expect_field = [](const ContingencyConfig& c, const std::string& field) {
    try {
      c.validate();
      FAIL() << "expected ConfigError for " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  ContingencyConfig c;
  EXPECT_NO_THROW(c.validate());
  c.slow_scales = {0.5, 1.0};
  expect_field(c, "ContingencyConfig::slow_scales");
  c = ContingencyConfig{};
  c.turn_rate_radps = -0.1;
  expect_field(c, "ContingencyConfig::turn_rate_radps");
  c = ContingencyConfig{};
  c.w_speed = std::nan("");
  expect_field(c, "ContingencyConfig::w_speed");
  c = ContingencyConfig{};
  c.w_smooth = -1.0;
  expect_field(c, "ContingencyConfig::w_smooth");
  c = ContingencyConfig{};
  c.w_progress = -0.5;
  expect_field(c, "ContingencyConfig::w_progress");
  try {
    ContingencyLibrary<Unicycle> lib(Unicycle(), ContingencyConfig{}, 0);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "ContingencyLibrary::horizon");
  }
}

TEST(ContingencyLibrary, UnicycleCandidatesInOrderAndAdmissible) {
  const Unicycle dyn(unicycle_config());
  ContingencyLibrary<Unicycle> lib(dyn, ContingencyConfig{}, 10);
  const double x0[5] = {1.0, 2.0, 0.3, 0.8, 0.2};
  const double u_prev[2] = {0.8, 0.2};
  lib.generate(x0, u_prev);
  ASSERT_EQ(lib.size(), 7);  // hold, slow x3, straight, left, right
  EXPECT_EQ(lib.capacity(), 7);
  const ContingencyKind expected[7] = {
      ContingencyKind::kHold,          ContingencyKind::kSlow,
      ContingencyKind::kSlow,          ContingencyKind::kSlow,
      ContingencyKind::kStraightBrake, ContingencyKind::kTurnLeftBrake,
      ContingencyKind::kTurnRightBrake};
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(lib.kind(i), expected[i]) << i;
    expect_admissible(dyn, lib.candidate(i), to_string(lib.kind(i)));
    const Rollout& z = lib.candidate(i);
    for (int t = 0; t <= 10; ++t) {
      EXPECT_EQ(z.states(Unicycle::kX, 0), 1.0);
      // Velocity limits and acceleration limits (a_max dt = 0.2, alpha_max dt = 0.4).
      EXPECT_GE(z.states(Unicycle::kV, t), 0.0);
      EXPECT_LE(z.states(Unicycle::kV, t), 1.0);
      EXPECT_LE(std::abs(z.states(Unicycle::kOmega, t)), 1.0);
      if (t > 0) {
        EXPECT_LE(std::abs(z.states(Unicycle::kV, t) - z.states(Unicycle::kV, t - 1)), 0.2 + 1e-12);
        EXPECT_LE(std::abs(z.states(Unicycle::kOmega, t) - z.states(Unicycle::kOmega, t - 1)),
                  0.4 + 1e-12);
      }
    }
  }
  EXPECT_DOUBLE_EQ(lib.request(2).scale, 0.5);
  expect_admissible(dyn, lib.braking(), "braking");
  EXPECT_TRUE(lib.finite());

  // Hold repeats u_prev; slow 0.5 commands (0.4, 0.1); the turning brakes command +-0.5 rad/s.
  EXPECT_EQ(lib.candidate(0).controls(0, 9), 0.8);
  EXPECT_EQ(lib.candidate(2).controls(0, 3), 0.4);
  EXPECT_EQ(lib.candidate(2).controls(1, 3), 0.1);
  EXPECT_EQ(lib.candidate(5).controls(1, 0), 0.5);
  EXPECT_EQ(lib.candidate(6).controls(1, 0), -0.5);
  EXPECT_EQ(lib.candidate(4).controls(1, 0), 0.0);
  // Slow 0.5 from v = 0.8: 0.6 after one step (a_max dt = 0.2), then 0.4 and stays.
  EXPECT_NEAR(lib.candidate(2).states(Unicycle::kV, 1), 0.6, 1e-12);
  EXPECT_NEAR(lib.candidate(2).states(Unicycle::kV, 5), 0.4, 1e-12);
}

TEST(ContingencyLibrary, BrakingReachesRestAsFastAsLimitsAllow) {
  // v0 = 1 m/s, a_max dt = 0.2 m/s per step: v_t = max(0, 1 - 0.2 t), at rest from t = 5 =
  // ceil(v0 / (a_max dt)); no admissible roll-out can stop sooner since |dv| <= 0.2 per step.
  // omega0 = 0.5 rad/s, alpha_max dt = 0.4: omega = 0.1 at t = 1, 0 from t = 2.
  const Unicycle dyn(unicycle_config());
  ContingencyLibrary<Unicycle> lib(dyn, ContingencyConfig{}, 8);
  const double x0[5] = {0.0, 0.0, 0.0, 1.0, 0.5};
  const double u_prev[2] = {1.0, 0.5};
  lib.generate(x0, u_prev);
  const Rollout& br = lib.braking();
  for (int t = 0; t <= 8; ++t) {
    EXPECT_NEAR(br.states(Unicycle::kV, t), std::max(0.0, 1.0 - 0.2 * t), 1e-12) << t;
  }
  EXPECT_NEAR(br.states(Unicycle::kOmega, 1), 0.1, 1e-12);
  EXPECT_EQ(br.states(Unicycle::kOmega, 2), 0.0);
  // Stopping distance: dt * (0.8 + 0.6 + 0.4 + 0.2) = 0.4 m (path length; heading turns a
  // little in the first step).
  double path = 0.0;
  for (int t = 1; t <= 8; ++t) path += (br.positions[t] - br.positions[t - 1]).norm();
  EXPECT_NEAR(path, 0.4, 1e-12);
  EXPECT_EQ(br.positions[8], br.positions[5]);
  expect_admissible(dyn, br, "braking");
}

TEST(ContingencyLibrary, TurningBrakesMirrorEachOther) {
  // From heading 0 with zero yaw rate, the left and right brakes are mirror images in y.
  const Unicycle dyn(unicycle_config());
  ContingencyLibrary<Unicycle> lib(dyn, ContingencyConfig{}, 6);
  const double x0[5] = {0.0, 0.0, 0.0, 1.0, 0.0};
  const double u_prev[2] = {1.0, 0.0};
  lib.generate(x0, u_prev);
  const Rollout& left = lib.candidate(5);
  const Rollout& right = lib.candidate(6);
  const Rollout& straight = lib.candidate(4);
  for (int t = 1; t <= 6; ++t) {
    EXPECT_GT(left.positions[t].y(), 0.0);
    EXPECT_EQ(left.positions[t].y(), -right.positions[t].y());
    EXPECT_EQ(left.positions[t].x(), right.positions[t].x());
    EXPECT_EQ(straight.positions[t].y(), 0.0);
  }
}

TEST(ContingencyLibrary, WithoutPreviousCommandHoldAndSlowAreAbsent) {
  const Unicycle dyn(unicycle_config());
  ContingencyLibrary<Unicycle> lib(dyn, ContingencyConfig{}, 4);
  const double x0[5] = {0.0, 0.0, 0.0, 0.5, 0.0};
  lib.generate(x0, nullptr);
  ASSERT_EQ(lib.size(), 3);
  EXPECT_EQ(lib.kind(0), ContingencyKind::kStraightBrake);
  EXPECT_EQ(lib.kind(2), ContingencyKind::kTurnRightBrake);
}

TEST(ContingencyLibrary, NonFiniteStateIsReported) {
  const Unicycle dyn(unicycle_config());
  ContingencyLibrary<Unicycle> lib(dyn, ContingencyConfig{}, 4);
  const double x0[5] = {std::nan(""), 0.0, 0.0, 0.5, 0.0};
  const double u_prev[2] = {0.5, 0.0};
  lib.generate(x0, u_prev);
  EXPECT_FALSE(lib.finite());
  const Forecast f(4, 1);
  const std::vector<double> q(4, 0.0);
  EXPECT_FALSE(Certifier().certify(lib.braking(), f, q.data(), {}).certified);
}

TEST(ContingencyLibrary, SecondaryCostNumbers) {
  // H = 5, dt = 0.2, x0 moving at v = 1 straight ahead, u_prev = (1, 0), weights 0.3 / 0.1.
  // Hold: mean speed 1 m/s, no command change: J = -0.3.
  // Slow 0.5: v = 0.8, 0.6, 0.5, 0.5, 0.5 -> path 0.2 * 2.9 = 0.58 m in 1 s, mean 0.58 m/s;
  //   command change only at t = 0: ((0.5 - 1) / range 1)^2 = 0.25, S = 0.25 / 5 = 0.05;
  //   J = -0.3 * 0.58 + 0.1 * 0.05 = -0.169.
  // Straight brake: v = 0.8 .. 0 -> path 0.4 m... with v: 0.8, 0.6, 0.4, 0.2, 0.0: path 0.4,
  //   mean 0.4; change (0 - 1)^2 = 1 at t = 0, S = 0.2; J = -0.12 + 0.02 = -0.10.
  const Unicycle dyn(unicycle_config());
  ContingencyConfig cfg;
  cfg.slow_scales = {0.5};
  ContingencyLibrary<Unicycle> lib(dyn, cfg, 5);
  const double x0[5] = {0.0, 0.0, 0.0, 1.0, 0.0};
  const double u_prev[2] = {1.0, 0.0};
  lib.generate(x0, u_prev);
  ASSERT_EQ(lib.size(), 5);
  EXPECT_NEAR(lib.secondary_cost(0), -0.3, 1e-12);
  EXPECT_NEAR(lib.secondary_cost(1), -0.169, 1e-12);
  EXPECT_NEAR(lib.secondary_cost(2), -0.10, 1e-12);
  EXPECT_NEAR(lib.braking_secondary_cost(), -0.10, 1e-12);
}

// The progress term: with the target 10 m ahead, hold (1 m in 1 s) gains w_progress * 1 m of
// J_sec over the paper's cost, the straight brake (0.4 m) w_progress * 0.4 m; with the target
// behind the robot the signs flip; a non-finite target or w_progress = 0 leaves J_sec as it is.
TEST(ContingencyLibrary, SecondaryCostCountsProgressTowardsTheTarget) {
  const Unicycle dyn(unicycle_config());
  ContingencyConfig cfg;
  cfg.slow_scales = {0.5};
  cfg.w_progress = 0.5;
  ContingencyLibrary<Unicycle> lib(dyn, cfg, 5);
  const double x0[5] = {0.0, 0.0, 0.0, 1.0, 0.0};
  const double u_prev[2] = {1.0, 0.0};
  lib.set_target(Vec2(10.0, 0.0));
  lib.generate(x0, u_prev);
  ASSERT_EQ(lib.size(), 5);
  EXPECT_NEAR(lib.secondary_cost(0), -0.3 - 0.5 * 1.0, 1e-12);
  EXPECT_NEAR(lib.secondary_cost(2), -0.10 - 0.5 * 0.4, 1e-12);
  lib.set_target(Vec2(-10.0, 0.0));
  lib.generate(x0, u_prev);
  EXPECT_NEAR(lib.secondary_cost(0), -0.3 + 0.5 * 1.0, 1e-12);
  lib.set_target(Vec2(std::nan(""), 0.0));
  lib.generate(x0, u_prev);
  EXPECT_NEAR(lib.secondary_cost(0), -0.3, 1e-12);
  // w_progress = 0: the paper's J_sec bit for bit, target or not.
  cfg.w_progress = 0.0;
  ContingencyLibrary<Unicycle> paper(dyn, cfg, 5), plain(dyn, cfg, 5);
  paper.set_target(Vec2(10.0, 0.0));
  paper.generate(x0, u_prev);
  plain.generate(x0, u_prev);
  for (int i = 0; i < paper.size(); ++i)
    EXPECT_EQ(paper.secondary_cost(i), plain.secondary_cost(i));
  EXPECT_NEAR(paper.secondary_cost(1), -0.169, 1e-12);
}

TEST(ContingencyPolicy, DefaultOffersOnlyHoldForAccelerationModels) {
  // DoubleIntegrator names no kVCmd / kOmegaCmd: the default policy cannot know what "slow" or
  // "turn" means for it, so only hold (and Z_br) exist.
  static_assert(!is_velocity_command_model_v<DoubleIntegrator>);
  static_assert(is_velocity_command_model_v<Unicycle>);
  const DoubleIntegrator dyn;
  ContingencyLibrary<DoubleIntegrator> lib(dyn, ContingencyConfig{}, 6);
  const double x0[4] = {0.0, 0.0, 1.0, 0.0};
  const double u_prev[2] = {0.0, 0.0};
  lib.generate(x0, u_prev);
  ASSERT_EQ(lib.size(), 1);
  EXPECT_EQ(lib.kind(0), ContingencyKind::kHold);
  expect_admissible(dyn, lib.candidate(0), "hold");
  // Z_br: stop_control decelerates at a_max = 1: v = 0.8, 0.6, ..., 0 at t = 5.
  EXPECT_NEAR(lib.braking().states(DoubleIntegrator::kVx, 5), 0.0, 1e-12);
  EXPECT_NEAR(lib.braking().states(DoubleIntegrator::kVx, 4), 0.2, 1e-12);
}

TEST(ContingencyPolicy, SpecializationForAccelerationModel) {
  // The HoloRobot policy above: hold, slow x3, straight brake; turning brakes absent.
  // Slow 0.5 from vx = 1: target 0.5, a = clamp((0.5 - vx) / dt) = -1 (limit) for two steps
  // (vx 0.8, 0.6), then -0.5 (vx 0.5) and 0 afterwards.
  const HoloRobot dyn;
  ContingencyLibrary<HoloRobot> lib(dyn, ContingencyConfig{}, 6);
  const double x0[4] = {0.0, 0.0, 1.0, 0.0};
  const double u_prev[2] = {0.0, 0.0};
  lib.generate(x0, u_prev);
  ASSERT_EQ(lib.size(), 5);
  EXPECT_EQ(lib.kind(4), ContingencyKind::kStraightBrake);
  const Rollout& slow = lib.candidate(2);
  EXPECT_DOUBLE_EQ(lib.request(2).scale, 0.5);
  EXPECT_NEAR(slow.states(HoloRobot::kVx, 1), 0.8, 1e-12);
  EXPECT_NEAR(slow.states(HoloRobot::kVx, 2), 0.6, 1e-12);
  EXPECT_NEAR(slow.states(HoloRobot::kVx, 3), 0.5, 1e-12);
  EXPECT_NEAR(slow.states(HoloRobot::kVx, 6), 0.5, 1e-12);
  for (int i = 0; i < lib.size(); ++i) expect_admissible(dyn, lib.candidate(i), "holo");
}

TEST(ContingencyKind, ToString) {
  EXPECT_STREQ(to_string(ContingencyKind::kHold), "hold");
  EXPECT_STREQ(to_string(ContingencyKind::kSlow), "slow");
  EXPECT_STREQ(to_string(ContingencyKind::kStraightBrake), "straight_brake");
  EXPECT_STREQ(to_string(ContingencyKind::kTurnLeftBrake), "turn_left_brake");
  EXPECT_STREQ(to_string(ContingencyKind::kTurnRightBrake), "turn_right_brake");
  EXPECT_STREQ(to_string(ContingencyKind::kBrake), "brake");
  EXPECT_STREQ(to_string(ContingencyKind::kNone), "none");
}

}  // namespace
}  // namespace contingency_library_test
}  // namespace coconav
