// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The dynamics contract: what a user-supplied robot model must provide so that the MPC, the
/// contingency library and the certifier can roll it out (paper Eq. "compact_dynamics",
/// x_{k+1} = f(x_k, u_k), p_k = P(x_k), u_k in U).
///
/// A model `D` is any copyable class with
///
/// ```cpp
/// struct D {
///   static constexpr int kStateSize;    // nx > 0
///   static constexpr int kControlSize;  // nu > 0
///   // One step of dt() seconds. T is double or ceres::Jet<double, N>: the body must only use
///   // arithmetic, comparisons and ADL math (using std::cos; cos(x)) so that Jets pass through.
///   // Any input/velocity limits of the robot are enforced HERE (clamping), so that every
///   // roll-out, optimised or not, is dynamically feasible.
///   template <typename T> void step(const T* x, const T* u, T* x_next) const;
///   template <typename T> Eigen::Matrix<T, 2, 1> position(const T* x) const;  // metres
///   double control_lower(int i) const;  // box U = [lower, upper], i in [0, nu)
///   double control_upper(int i) const;
///   // The command that brings the robot to rest as fast as the limits allow (braking roll-out
///   // Z_br); applied at every step of the braking roll-out.
///   void stop_control(const double* x, double* u) const;
///   double dt() const;  // seconds, > 0
/// };
/// ```
///
/// Optional: `template <typename T> void applied_control(const T* x, const T* u, T* u_applied)
/// const`, the command after the model's internal saturation (what step() actually applies). When
/// present (`has_applied_control_v<D>`), the MPC penalises u - u_applied so that commands beyond
/// the reachable set, whose derivative through the clamps is zero, are pulled back to it.
///
/// `is_dynamics_v<D>` (C++17) and the concept `DynamicsModel<D>` (C++20) check the signatures with
/// T = double. That step() also accepts Jets is checked by `check_dynamics_jacobian()` in
/// coconav/mpc/dynamics_check.hpp, which needs Ceres.

#include <Eigen/Core>
#include <type_traits>
#include <utility>

namespace coconav {
namespace detail {

template <class D, class = void>
struct IsDynamics : std::false_type {};

template <class D>
struct IsDynamics<D, std::void_t<decltype(D::kStateSize), decltype(D::kControlSize),
                                 decltype(std::declval<const D&>().template step<double>(
                                     std::declval<const double*>(), std::declval<const double*>(),
                                     std::declval<double*>())),
                                 decltype(std::declval<const D&>().template position<double>(
                                     std::declval<const double*>())),
                                 decltype(std::declval<const D&>().control_lower(0)),
                                 decltype(std::declval<const D&>().control_upper(0)),
                                 decltype(std::declval<const D&>().stop_control(
                                     std::declval<const double*>(), std::declval<double*>())),
                                 decltype(std::declval<const D&>().dt())>>
    : std::bool_constant<
          std::is_convertible_v<decltype(D::kStateSize), int> &&
          std::is_convertible_v<decltype(D::kControlSize), int> && (D::kStateSize > 0) &&
          (D::kControlSize > 0) &&
          std::is_convertible_v<decltype(std::declval<const D&>().template position<double>(
                                    std::declval<const double*>())),
                                Eigen::Matrix<double, 2, 1>> &&
          std::is_convertible_v<decltype(std::declval<const D&>().control_lower(0)), double> &&
          std::is_convertible_v<decltype(std::declval<const D&>().control_upper(0)), double> &&
          std::is_convertible_v<decltype(std::declval<const D&>().dt()), double>> {};

template <class D, class = void>
struct HasAppliedControl : std::false_type {};

template <class D>
struct HasAppliedControl<
    D, std::void_t<decltype(std::declval<const D&>().template applied_control<double>(
           std::declval<const double*>(), std::declval<const double*>(), std::declval<double*>()))>>
    : std::true_type {};

/// Clamp that returns one of its arguments (never a blend), so that with ceres::Jet the
/// derivative is exactly that of the selected argument. Boundary values pass `x` through, which
/// keeps the derivative with respect to `x` alive at the bound.
template <typename T>
T clamp(const T& x, const T& lo, const T& hi) {
  if (x < lo) return lo;
  if (hi < x) return hi;
  return x;
}

}  // namespace detail

/// True when `D` satisfies the dynamics contract (signatures checked with T = double).
template <class D>
inline constexpr bool is_dynamics_v = detail::IsDynamics<D>::value;

/// True when `D` provides the optional `applied_control()` (see the file comment).
template <class D>
inline constexpr bool has_applied_control_v = detail::HasAppliedControl<D>::value;

#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
/// C++20 form of the dynamics contract; equivalent to `is_dynamics_v<D>`.
template <class D>
concept DynamicsModel = requires(const D& d, const double* x, const double* u, double* out) {
  d.template step<double>(x, u, out);
  d.template position<double>(x);
  d.control_lower(0);
  d.control_upper(0);
  d.stop_control(x, out);
  d.dt();
  requires is_dynamics_v<D>;
};
#endif

}  // namespace coconav
