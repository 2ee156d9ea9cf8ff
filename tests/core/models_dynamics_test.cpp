// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <cmath>

#include "coconav/models/double_integrator.hpp"
#include "coconav/models/dynamics.hpp"
#include "coconav/models/rollout.hpp"
#include "coconav/models/unicycle.hpp"

namespace coconav {
namespace models_dynamics_test {
namespace {

// A model that forgets stop_control(): must not satisfy the contract.
struct NoStop {
  static constexpr int kStateSize = 2;
  static constexpr int kControlSize = 1;
  template <typename T>
  void step(const T* x, const T* u, T* xn) const {
    xn[0] = x[0] + u[0];
    xn[1] = x[1];
  }
  template <typename T>
  Eigen::Matrix<T, 2, 1> position(const T* x) const {
    return {x[0], x[1]};
  }
  double control_lower(int) const { return -1; }
  double control_upper(int) const { return 1; }
  double dt() const { return 0.1; }
};

// Same as NoStop but with stop_control(): satisfies it.
struct WithStop : NoStop {
  void stop_control(const double*, double* u) const { u[0] = 0; }
};

static_assert(is_dynamics_v<Unicycle>);
static_assert(is_dynamics_v<DoubleIntegrator>);
static_assert(is_dynamics_v<WithStop>);
static_assert(!is_dynamics_v<NoStop>);
static_assert(!is_dynamics_v<int>);
static_assert(has_applied_control_v<Unicycle>);
static_assert(has_applied_control_v<DoubleIntegrator>);
static_assert(!has_applied_control_v<WithStop>);
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
static_assert(DynamicsModel<Unicycle>);
static_assert(DynamicsModel<DoubleIntegrator>);
static_assert(!DynamicsModel<NoStop>);
#endif

TEST(DetailClamp, ReturnsOneOfItsArguments) {
  EXPECT_EQ(detail::clamp(2.0, -1.0, 1.0), 1.0);
  EXPECT_EQ(detail::clamp(-2.0, -1.0, 1.0), -1.0);
  EXPECT_EQ(detail::clamp(0.25, -1.0, 1.0), 0.25);
  EXPECT_EQ(detail::clamp(1.0, -1.0, 1.0), 1.0);  // boundary: x passes through
}

TEST(Unicycle, AccelerationLimitClampsTheVelocityChange) {
  const Unicycle uni;  // dt 0.2, a_max 1 -> |dv| <= 0.2 per step
  const double x[5] = {0, 0, 0, 0.5, 0};
  const double u[2] = {1.0, 0.0};
  double xn[5];
  uni.step(x, u, xn);
  // v' = 0.5 + clamp(1.0 - 0.5, -0.2, 0.2) = 0.7; x' = 0.7 * 0.2 * cos(0) = 0.14.
  EXPECT_NEAR(xn[Unicycle::kV], 0.7, 1e-15);
  EXPECT_NEAR(xn[Unicycle::kX], 0.14, 1e-15);
  EXPECT_NEAR(xn[Unicycle::kY], 0.0, 1e-15);
  EXPECT_NEAR(xn[Unicycle::kTheta], 0.0, 1e-15);
  // Deceleration: v = 0.5, v_cmd = 0 -> v' = 0.5 - 0.2 = 0.3.
  const double stop[2] = {0.0, 0.0};
  uni.step(x, stop, xn);
  EXPECT_NEAR(xn[Unicycle::kV], 0.3, 1e-15);
}

TEST(Unicycle, VelocityBoundsClampAfterTheAccelerationLimit) {
  const Unicycle uni;
  // v = 0.9, v_cmd = 2: 0.9 + 0.2 = 1.1 -> v_max 1.0. omega = 0.8, cmd 2 (alpha_max dt = 0.4):
  // 0.8 + 0.4 = 1.2 -> omega_max 1.0. Midpoint heading 0 + 1.0 * 0.2 / 2 = 0.1:
  // x' = 1.0 * 0.2 * cos(0.1) = 0.19900083305, y' = 0.2 sin(0.1) = 0.01996668333, theta' = 0.2.
  const double x[5] = {0, 0, 0, 0.9, 0.8};
  const double u[2] = {2.0, 2.0};
  double xn[5];
  uni.step(x, u, xn);
  EXPECT_NEAR(xn[Unicycle::kV], 1.0, 1e-15);
  EXPECT_NEAR(xn[Unicycle::kOmega], 1.0, 1e-15);
  EXPECT_NEAR(xn[Unicycle::kX], 0.19900083305, 1e-10);
  EXPECT_NEAR(xn[Unicycle::kY], 0.01996668333, 1e-10);
  EXPECT_NEAR(xn[Unicycle::kTheta], 0.2, 1e-15);
  // v = 0.1, v_cmd = -1: 0.1 - 0.2 = -0.1 -> v_min 0: the robot stops, never reverses.
  const double slow[5] = {0, 0, 0, 0.1, 0};
  const double back[2] = {-1.0, 0.0};
  uni.step(slow, back, xn);
  EXPECT_EQ(xn[Unicycle::kV], 0.0);
  EXPECT_EQ(xn[Unicycle::kX], 0.0);
}

TEST(Unicycle, MidpointIntegrationOfAnArc) {
  const Unicycle uni;
  // theta = pi/2, v = omega = 0.5 held: heading pi/2 + 0.5 * 0.2 / 2 = pi/2 + 0.05;
  // x' = 0.1 cos(pi/2 + 0.05) = -0.1 sin(0.05) = -0.0049979169; y' = 0.1 cos(0.05) = 0.0998750260.
  const double x[5] = {0, 0, M_PI / 2, 0.5, 0.5};
  const double u[2] = {0.5, 0.5};
  double xn[5];
  uni.step(x, u, xn);
  EXPECT_NEAR(xn[Unicycle::kX], -0.0049979169, 1e-9);
  EXPECT_NEAR(xn[Unicycle::kY], 0.0998750260, 1e-9);
  EXPECT_NEAR(xn[Unicycle::kTheta], M_PI / 2 + 0.1, 1e-15);
}

TEST(Unicycle, BoundsStopControlAndAppliedControl) {
  UnicycleConfig cfg;
  cfg.v_min_mps = -0.2;
  const Unicycle uni(cfg);
  EXPECT_EQ(uni.control_lower(Unicycle::kVCmd), -0.2);
  EXPECT_EQ(uni.control_upper(Unicycle::kVCmd), 1.0);
  EXPECT_EQ(uni.control_lower(Unicycle::kOmegaCmd), -1.0);
  EXPECT_EQ(uni.control_upper(Unicycle::kOmegaCmd), 1.0);
  EXPECT_EQ(uni.dt(), 0.2);
  double u[2] = {9, 9};
  const double x[5] = {0, 0, 0, 0.8, 0.3};
  uni.stop_control(x, u);
  EXPECT_EQ(u[0], 0.0);  // v_min < 0 <= v_max: rest is reachable
  EXPECT_EQ(u[1], 0.0);
  const double cmd[2] = {0.0, -1.0};
  double ua[2];
  uni.applied_control(x, cmd, ua);
  EXPECT_NEAR(ua[0], 0.6, 1e-15);   // 0.8 - 0.2
  EXPECT_NEAR(ua[1], -0.1, 1e-15);  // 0.3 - 0.4
}

TEST(Unicycle, RejectsInvalidConfigNamingTheField) {
  UnicycleConfig cfg;
  cfg.dt_s = 0.0;
  try {
    Unicycle uni(cfg);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "UnicycleConfig::dt_s");
  }
  cfg = UnicycleConfig{};
  cfg.v_max_mps = -1.0;
  try {
    cfg.validate();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "UnicycleConfig::v_max_mps");
  }
  cfg = UnicycleConfig{};
  cfg.alpha_max_radps2 = std::nan("");
  EXPECT_THROW(cfg.validate(), ConfigError);
}

TEST(DoubleIntegrator, StepClampsTheAccelerationToTheBox) {
  const DoubleIntegrator di;  // dt 0.2, a_max 1
  // a = (clamp(2) = 1, -0.3); p' = p + v dt + a dt^2/2 = (1 + 0.1 + 0.02, 2 - 0.1 - 0.006);
  // v' = v + a dt = (0.7, -0.56).
  const double x[4] = {1.0, 2.0, 0.5, -0.5};
  const double u[2] = {2.0, -0.3};
  double xn[4];
  di.step(x, u, xn);
  EXPECT_NEAR(xn[0], 1.12, 1e-15);
  EXPECT_NEAR(xn[1], 1.894, 1e-15);
  EXPECT_NEAR(xn[2], 0.7, 1e-15);
  EXPECT_NEAR(xn[3], -0.56, 1e-15);
  EXPECT_EQ(di.control_lower(1), -1.0);
  EXPECT_EQ(di.control_upper(0), 1.0);
}

TEST(DoubleIntegrator, StopControlIsMaximalDecelerationWithoutOvershoot) {
  const DoubleIntegrator di;
  // v = (0.1, -0.5): -v/dt = (-0.5, 2.5) -> clamp to the box: (-0.5, 1.0).
  const double x[4] = {0, 0, 0.1, -0.5};
  double u[2];
  di.stop_control(x, u);
  EXPECT_NEAR(u[0], -0.5, 1e-15);
  EXPECT_NEAR(u[1], 1.0, 1e-15);
  double xn[4];
  di.step(x, u, xn);
  EXPECT_NEAR(xn[2], 0.0, 1e-15);  // x axis at rest after one step
  EXPECT_NEAR(xn[3], -0.3, 1e-15);
  DoubleIntegratorConfig bad;
  bad.a_max_mps2 = 0.0;
  EXPECT_THROW(DoubleIntegrator{bad}, ConfigError);
}

TEST(Rollout, FillsStatesControlsAndPositions) {
  const Unicycle uni;
  Rollout z;
  z.resize(3, 5, 2);
  Eigen::MatrixXd u(2, 3);
  u.setZero();
  u.row(0).setConstant(1.0);
  const double x0[5] = {0, 0, 0, 0, 0};
  ASSERT_TRUE(rollout(uni, x0, u, z));
  // From rest at a_max = 1: v = 0.2, 0.4, 0.6; x = 0.04, 0.04 + 0.08, 0.12 + 0.12.
  EXPECT_NEAR(z.states(Unicycle::kV, 3), 0.6, 1e-15);
  EXPECT_NEAR(z.positions[1].x(), 0.04, 1e-15);
  EXPECT_NEAR(z.positions[2].x(), 0.12, 1e-15);
  EXPECT_NEAR(z.positions[3].x(), 0.24, 1e-15);
  EXPECT_EQ(z.controls(0, 2), 1.0);
  EXPECT_TRUE(z.all_finite());
  Eigen::MatrixXd wrong(2, 4);
  wrong.setZero();
  EXPECT_FALSE(rollout(uni, x0, wrong, z));
  Rollout other;
  other.resize(3, 4, 2);  // state size of the double integrator, not the unicycle
  EXPECT_FALSE(rollout(uni, x0, u, other));
}

}  // namespace
}  // namespace models_dynamics_test
}  // namespace coconav
