// SPDX-License-Identifier: MIT
#include "coconav/mpc/dynamics_check.hpp"

#include <gtest/gtest.h>

#include "coconav/models/double_integrator.hpp"
#include "coconav/models/unicycle.hpp"

namespace coconav {
namespace models_dynamics_check_test {
namespace {

TEST(DynamicsCheck, UnicycleJetJacobianMatchesFiniteDifferences) {
  const Unicycle uni;
  // Away from the clamps: |v_cmd - v| = 0.1 < 0.2, |omega_cmd - omega| = 0.2 < 0.4, inside bounds.
  const double x[5] = {1.0, -2.0, 0.7, 0.5, 0.3};
  const double u[2] = {0.6, 0.1};
  const DynamicsCheckResult r = check_dynamics_jacobian(uni, x, u);
  EXPECT_TRUE(r.finite);
  EXPECT_LT(r.max_abs_error, 1e-8);
  EXPECT_TRUE(r.ok(1e-7));
  // In saturation both agree too (derivative zero w.r.t. the command).
  const double u_sat[2] = {2.0, -2.0};
  EXPECT_TRUE(check_dynamics_jacobian(uni, x, u_sat).ok(1e-7));
}

TEST(DynamicsCheck, DoubleIntegratorJetJacobianMatchesFiniteDifferences) {
  const DoubleIntegrator di;
  const double x[4] = {0.3, 0.4, -0.2, 0.9};
  const double u[2] = {0.5, -0.7};
  const DynamicsCheckResult r = check_dynamics_jacobian(di, x, u);
  EXPECT_TRUE(r.ok(1e-7)) << r.max_rel_error;
}

// A model whose Jet path differs from its double path (a wrong derivative would be caught).
struct Inconsistent {
  static constexpr int kStateSize = 1;
  static constexpr int kControlSize = 1;
  template <typename T>
  void step(const T* x, const T* u, T* xn) const {
    if constexpr (std::is_same_v<T, double>)
      xn[0] = x[0] + 2.0 * u[0];
    else
      xn[0] = x[0] + u[0];
  }
  template <typename T>
  Eigen::Matrix<T, 2, 1> position(const T* x) const {
    return {x[0], T(0.0)};
  }
  double control_lower(int) const { return -1; }
  double control_upper(int) const { return 1; }
  void stop_control(const double*, double* u) const { u[0] = 0; }
  double dt() const { return 0.1; }
};

TEST(DynamicsCheck, DetectsAWrongJacobian) {
  const double x[1] = {0.0}, u[1] = {0.5};
  const DynamicsCheckResult r = check_dynamics_jacobian(Inconsistent{}, x, u);
  EXPECT_NEAR(r.max_abs_error, 1.0, 1e-6);  // d/du: Jet says 1, differences say 2
  EXPECT_FALSE(r.ok());
}

}  // namespace
}  // namespace models_dynamics_check_test
}  // namespace coconav
