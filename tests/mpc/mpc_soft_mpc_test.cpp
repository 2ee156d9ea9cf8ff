// SPDX-License-Identifier: MIT
#include "coconav/mpc/soft_mpc.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "coconav/models/double_integrator.hpp"
#include "coconav/models/unicycle.hpp"
#include "mpc/mpc_test_scenarios.hpp"

namespace coconav {
namespace mpc_soft_mpc_test {
namespace {

constexpr int kH = 12;

/// Min over tau of d^tau = c(p_tau, y^tau) - q^tau for a single-track forecast.
double min_soft_margin(const Rollout& z, const Forecast& f, double q, double robot_radius) {
  double m = std::numeric_limits<double>::infinity();
  for (int tau = 1; tau <= z.horizon(); ++tau)
    m = std::min(m, clearance(z.positions[tau], f.at(0, tau), robot_radius, f.radius(0)) - q);
  return m;
}

template <class D>
void expect_every_term_matches_numerical_derivatives(const D& dyn, const double* x0, unsigned seed,
                                                     SoftMpcConfig cfg = SoftMpcConfig{}) {
  cfg.horizon = 8;
  SoftMpcObjective<D> obj(dyn, cfg);
  // Scene in which every term is active: a pedestrian, a disc and a wall near the path.
  Forecast f(cfg.horizon, 3);
  const int j = f.add(1, 0.3);
  // Walking towards the robot's position (closing speed 0.1 m/s at dt = 0.2 s).
  for (int tau = 1; tau <= cfg.horizon; ++tau) f.at(j, tau) = Vec2(0.6 - 0.02 * tau, 0.3);
  StaticObstacles obs;
  obs.discs.push_back({Vec2(0.8, -0.5), 0.2});
  obs.segments.push_back({Vec2(-1.0, 0.9), Vec2(3.0, 0.9)});
  std::vector<double> q(cfg.horizon, 0.05);
  q[3] = std::numeric_limits<double>::infinity();  // capped at q_cap_m, stays finite
  const MpcReference ref{Vec2(4.0, 1.0), 0.8};
  const double u_prev[2] = {0.3, 0.1};
  ASSERT_EQ(obj.set_problem(x0, ref, f, q.data(), obs, u_prev), MpcStatus::kConverged);

  std::mt19937 rng(seed);
  const int n = obj.num_parameters(), nr = obj.num_residuals();
  std::vector<double> u(n);
  for (int c = 0; c < n; ++c) {
    // 1.5x the box, so that the saturation term is active for some controls.
    std::uniform_real_distribution<double> box(1.5 * dyn.control_lower(c % 2),
                                               1.5 * dyn.control_upper(c % 2));
    u[c] = box(rng);
  }
  std::vector<double> r(nr), jac(static_cast<std::size_t>(nr) * n), rp(nr), rm(nr);
  ASSERT_TRUE(obj.evaluate(u.data(), r.data(), jac.data()));
  Eigen::MatrixXd numeric(nr, n);
  for (int c = 0; c < n; ++c) {
    std::vector<double> up = u, um = u;
    const double h = 1e-6;
    up[c] += h;
    um[c] -= h;
    ASSERT_TRUE(obj.evaluate(up.data(), rp.data(), nullptr));
    ASSERT_TRUE(obj.evaluate(um.data(), rm.data(), nullptr));
    for (int i = 0; i < nr; ++i) numeric(i, c) = (rp[i] - rm[i]) / (2 * h);
  }
  const Eigen::Map<Eigen::MatrixXd> analytic(jac.data(), nr, n);
  for (int t = 0; t < kNumMpcTerms; ++t) {
    const MpcTerm term = static_cast<MpcTerm>(t);
    const int off = obj.term_offset(term), rows = obj.term_rows(term);
    if (rows == 0) continue;
    const Eigen::MatrixXd a = analytic.middleRows(off, rows), b = numeric.middleRows(off, rows);
    const double scale = std::max(1.0, b.cwiseAbs().maxCoeff());
    EXPECT_LT((a - b).cwiseAbs().maxCoeff() / scale, 1e-5) << "term " << t;
    // The term must actually depend on U somewhere, or the check would be vacuous.
    EXPECT_GT(a.cwiseAbs().maxCoeff(), 1e-8) << "term " << t << " is flat in this scene";
  }
}

TEST(SoftMpcObjective, EveryTermMatchesNumericalDerivativesUnicycle) {
  const double x0[5] = {0.0, 0.0, 0.2, 0.5, 0.1};
  expect_every_term_matches_numerical_derivatives(Unicycle{}, x0, 11u);
}

TEST(SoftMpcObjective, EveryTermMatchesNumericalDerivativesDoubleIntegrator) {
  const double x0[4] = {0.0, 0.0, 0.5, 0.1};
  expect_every_term_matches_numerical_derivatives(DoubleIntegrator{}, x0, 12u);
}

TEST(SoftMpcObjective, EveryTermMatchesNumericalDerivativesWithTheShapedPenalty) {
  SoftMpcConfig cfg;
  cfg.radius_weight_scale_m = 0.3;
  cfg.closing_margin_s = 1.0;
  const double x0[5] = {0.0, 0.0, 0.2, 0.5, 0.1};
  expect_every_term_matches_numerical_derivatives(Unicycle{}, x0, 13u, cfg);
}

// Two pedestrians, H = 2, dt = 0.2 s. Pedestrian 1 walks straight at the robot at 0.5 m/s,
// pedestrian 2 walks away from it: only the first gets the closing margin 1 s x 0.5 m/s, and
// each step's rows are divided by (1 + q_tau / l).
TEST(SoftMpcObjective, ClosingMarginAndRadiusNormalisationShapeTheRows) {
  SoftMpcConfig cfg;
  cfg.horizon = 2;
  cfg.radius_weight_scale_m = 0.5;
  cfg.closing_margin_s = 1.0;
  const Unicycle uni;
  SoftMpcObjective<Unicycle> obj(uni, cfg), plain(uni, [] {
    SoftMpcConfig c;
    c.horizon = 2;
    return c;
  }());
  Forecast f(2, 2);
  const int a = f.add(1, 0.25), b = f.add(2, 0.25);
  f.at(a, 1) = Vec2(1.2, 0.0);
  f.at(a, 2) = Vec2(1.1, 0.0);  // towards the robot at 0.5 m/s
  f.at(b, 1) = Vec2(0.0, 1.3);
  f.at(b, 2) = Vec2(0.0, 1.4);  // away from it
  const double q[2] = {0.1, 0.4};
  const double x0[5] = {0, 0, 0, 0, 0};
  ASSERT_EQ(obj.set_problem(x0, MpcReference{}, f, q, StaticObstacles{}, nullptr),
            MpcStatus::kConverged);
  ASSERT_EQ(plain.set_problem(x0, MpcReference{}, f, q, StaticObstacles{}, nullptr),
            MpcStatus::kConverged);
  const double u[4] = {0.0, 0.0, 0.0, 0.0};  // the robot stays at the origin
  std::vector<double> r(obj.num_residuals()), r0(plain.num_residuals());
  ASSERT_TRUE(obj.evaluate(u, r.data(), nullptr));
  ASSERT_TRUE(plain.evaluate(u, r0.data(), nullptr));
  const double s = cfg.penalty_softness_m, m = cfg.margin_target_m(), w = cfg.weights.pedestrian;
  const auto psi = [&](double d, double margin) {
    const double sp = s * std::log1p(std::exp((margin - d) / s));
    return w * sp * sp;
  };
  for (int tau = 1; tau <= 2; ++tau) {
    const double qt = q[tau - 1];
    const double d_a = f.at(a, tau).norm() - 0.6 - qt, d_b = f.at(b, tau).norm() - 0.6 - qt;
    const double row = r[obj.term_offset(MpcTerm::kPedestrians) + tau - 1];
    const double row0 = r0[plain.term_offset(MpcTerm::kPedestrians) + tau - 1];
    const double scale = 1.0 / ((1.0 + qt / 0.5) * (1.0 + qt / 0.5));
    const double want = scale * (psi(d_a, m + 0.5) + psi(d_b, m));
    EXPECT_NEAR(row * row, want, 1e-9 * want) << tau;
    EXPECT_NEAR(row0 * row0, psi(d_a, m) + psi(d_b, m), 1e-9 * want) << tau;
  }
  // The worst violation counts the closing margin too: pedestrian 1 at tau = 2.
  double wp = 0, wo = 0;
  obj.worst_violations(&wp, &wo);
  EXPECT_NEAR(wp, m + 0.5 - (1.1 - 0.6 - 0.4), 1e-12);
}

// Forecast::scale: pedestrian j is penalised around a radius q^tau sigma_j (capped at q_cap_m);
// a scale that is not a positive finite number is rejected like a NaN forecast point.
TEST(SoftMpcObjective, PedestrianScaleMultipliesItsRadius) {
  SoftMpcConfig cfg;
  cfg.horizon = 2;
  cfg.q_cap_m = 1.0;
  const Unicycle uni;
  SoftMpcObjective<Unicycle> obj(uni, cfg);
  Forecast f(2, 2);
  const int a = f.add(1, 0.25), b = f.add(2, 0.25);
  f.at(a, 1) = Vec2(1.2, 0.0);
  f.at(a, 2) = Vec2(1.1, 0.0);
  f.at(b, 1) = Vec2(0.0, 1.3);
  f.at(b, 2) = Vec2(0.0, 1.4);
  f.set_scale(a, 2.0);
  const double q[2] = {0.1, 0.7};  // 2 * 0.7 = 1.4 is capped at q_cap_m = 1
  const double x0[5] = {0, 0, 0, 0, 0};
  ASSERT_EQ(obj.set_problem(x0, MpcReference{}, f, q, StaticObstacles{}, nullptr),
            MpcStatus::kConverged);
  const double u[4] = {0.0, 0.0, 0.0, 0.0};
  std::vector<double> r(obj.num_residuals());
  ASSERT_TRUE(obj.evaluate(u, r.data(), nullptr));
  const double s = cfg.penalty_softness_m, m = cfg.margin_target_m(), w = cfg.weights.pedestrian;
  const auto psi = [&](double d) {
    const double sp = s * std::log1p(std::exp((m - d) / s));
    return w * sp * sp;
  };
  const double qa[2] = {0.2, 1.0};
  for (int tau = 1; tau <= 2; ++tau) {
    const double d_a = f.at(a, tau).norm() - 0.6 - qa[tau - 1];
    const double d_b = f.at(b, tau).norm() - 0.6 - q[tau - 1];
    const double row = r[obj.term_offset(MpcTerm::kPedestrians) + tau - 1];
    const double want = psi(d_a) + psi(d_b);
    EXPECT_NEAR(row * row, want, 1e-9 * want) << tau;
  }
  for (const double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    f.set_scale(a, bad);
    EXPECT_EQ(obj.set_problem(x0, MpcReference{}, f, q, StaticObstacles{}, nullptr),
              MpcStatus::kNonFiniteInput)
        << bad;
  }
}

TEST(SoftMpcObjective, PenaltyRowSquaredIsTheSumOfPsi) {
  // Two pedestrians at the same tau: row^2 must equal psi(d_1) + psi(d_2) with
  // psi(d) = w (s softplus((m - d)/s))^2.
  SoftMpcConfig cfg;
  cfg.horizon = 1;
  const Unicycle uni;
  SoftMpcObjective<Unicycle> obj(uni, cfg);
  Forecast f(1, 2);
  f.at(f.add(1, 0.25), 1) = Vec2(1.0, 0.0);
  f.at(f.add(2, 0.25), 1) = Vec2(0.0, 1.2);
  const double q = 0.1;
  const double x0[5] = {0, 0, 0, 0, 0};
  ASSERT_EQ(obj.set_problem(x0, MpcReference{}, f, &q, StaticObstacles{}, nullptr),
            MpcStatus::kConverged);
  const double u[2] = {0.0, 0.0};  // robot stays at the origin
  std::vector<double> r(obj.num_residuals());
  ASSERT_TRUE(obj.evaluate(u, r.data(), nullptr));
  const double s = cfg.penalty_softness_m, m = cfg.margin_target_m(), w = cfg.weights.pedestrian;
  const auto psi = [&](double d) {
    const double sp = s * std::log1p(std::exp((m - d) / s));
    return w * sp * sp;
  };
  // d_1 = 1.0 - 0.6 - 0.1 = 0.3, d_2 = 1.2 - 0.6 - 0.1 = 0.5.
  const double row = r[obj.term_offset(MpcTerm::kPedestrians)];
  EXPECT_NEAR(row * row, psi(0.3) + psi(0.5), 1e-9 * (psi(0.3) + psi(0.5)));
}

SoftMpcConfig crossing_config(MpcBackend backend) {
  SoftMpcConfig cfg;
  cfg.horizon = kH;
  cfg.backend = backend;
  cfg.time_budget_s = std::numeric_limits<double>::infinity();  // deterministic in tests
  cfg.max_iterations = 50;
  return cfg;
}

void expect_steers_around_crossing_pedestrian(MpcBackend backend) {
  const Unicycle uni;
  const SoftMpcConfig cfg = crossing_config(backend);
  SoftMpc<Unicycle> mpc(uni, cfg);
  const Forecast f = testing::crossing_forecast(kH);
  const std::vector<double> q(kH, 0.1);
  const double x0[5] = {0, 0, 0, 0.8, 0};
  const MpcReference ref{Vec2(8.0, 0.0), 0.8};

  // Straight line at 0.8 m/s: p_tau = (0.16 tau, 0); at tau = 10 the pedestrian is at
  // (1.6, -0.2): c = 0.2 - 0.6 = -0.4 < 0, so d = c - q < 0.
  Rollout straight;
  straight.resize(kH, 5, 2);
  Eigen::MatrixXd u(2, kH);
  u.row(0).setConstant(0.8);
  u.row(1).setZero();
  ASSERT_TRUE(rollout(uni, x0, u, straight));
  EXPECT_LT(min_soft_margin(straight, f, 0.1, 0.35), 0.0);

  const MpcReport& rep = mpc.solve(x0, ref, f, q.data(), StaticObstacles{});
  ASSERT_TRUE(rep.usable) << to_string(rep.status);
  EXPECT_LT(rep.final_cost, rep.initial_cost);
  EXPECT_GE(min_soft_margin(mpc.rollout(), f, 0.1, 0.35), 0.0);
  EXPECT_LT(rep.worst_soft_violation_m, cfg.margin_target_m());
  EXPECT_EQ(rep.pedestrians_considered, 1);
  // The plan still makes progress towards the goal, with commands inside the box.
  EXPECT_GT(mpc.rollout().positions[kH].x(), 0.5);
  EXPECT_GE(mpc.rollout().controls.row(0).minCoeff(), 0.0);
  EXPECT_LE(mpc.rollout().controls.row(0).maxCoeff(), 1.0);
  EXPECT_LE(mpc.rollout().controls.row(1).cwiseAbs().maxCoeff(), 1.0);
  // rollout() is Rollout(x0, U*).
  Rollout again;
  again.resize(kH, 5, 2);
  ASSERT_TRUE(rollout(uni, x0, mpc.rollout().controls, again));
  EXPECT_EQ((again.states - mpc.rollout().states).cwiseAbs().maxCoeff(), 0.0);
}

TEST(SoftMpc, SteersAroundACrossingPedestrianTiny) {
  expect_steers_around_crossing_pedestrian(MpcBackend::kTiny);
}

TEST(SoftMpc, SteersAroundACrossingPedestrianProblem) {
  expect_steers_around_crossing_pedestrian(MpcBackend::kProblem);
}

TEST(SoftMpc, DoubleIntegratorAvoidsADiscOnTheWayToTheGoal) {
  const DoubleIntegrator di;
  SoftMpc<DoubleIntegrator> mpc(di, crossing_config(MpcBackend::kTiny));
  StaticObstacles obs;
  obs.discs.push_back({Vec2(1.0, 0.05), 0.3});
  const Forecast none(kH, 1);
  const std::vector<double> q(kH, 0.0);
  const double x0[4] = {0, 0, 0.8, 0};
  const MpcReport& rep = mpc.solve(x0, MpcReference{Vec2(5.0, 0.0), 0.8}, none, q.data(), obs);
  ASSERT_TRUE(rep.usable);
  double min_clear = 1e9;  // clearance to the disc: ||p - c|| - 0.3 - R_r
  for (const Vec2& p : mpc.rollout().positions)
    min_clear = std::min(min_clear, (p - obs.discs[0].center).norm() - 0.3 - 0.35);
  EXPECT_GE(min_clear, 0.0);
  EXPECT_GT(mpc.rollout().positions[kH].x(), 1.0);
}

TEST(SoftMpc, WarmStartReducesIterations) {
  const Unicycle uni;
  SoftMpcConfig cfg = crossing_config(MpcBackend::kTiny);
  cfg.max_iterations = 100;
  SoftMpc<Unicycle> mpc(uni, cfg);
  const Forecast f = testing::crossing_forecast(kH);
  const std::vector<double> q(kH, 0.1);
  const double x0[5] = {0, 0, 0, 0.8, 0};
  const MpcReference ref{Vec2(8.0, 0.0), 0.8};
  const int cold = mpc.solve(x0, ref, f, q.data(), StaticObstacles{}).iterations;
  const double cold_initial_cost = mpc.report().initial_cost;
  EXPECT_FALSE(mpc.report().warm_started);
  // Same problem again: the warm start is the shifted optimum; re-solve from it and from the
  // shifted state after executing u_0 (the receding-horizon case).
  Rollout z = mpc.rollout();
  Forecast f1(kH, 4);
  const int j = f1.add(7, 0.25);
  for (int tau = 1; tau <= kH; ++tau) f1.at(j, tau) = f.at(0, std::min(tau + 1, kH));
  const MpcReport& warm = mpc.solve(z.states.col(1).data(), ref, f1, q.data(), StaticObstacles{});
  EXPECT_TRUE(warm.warm_started);
  EXPECT_LT(warm.iterations, cold);
  EXPECT_LT(warm.initial_cost, cold_initial_cost);
  mpc.reset();
  EXPECT_FALSE(mpc.solve(x0, ref, f, q.data(), StaticObstacles{}).warm_started);
  RecordProperty("cold_iterations", cold);
}

TEST(SoftMpc, TimeBudgetStopsTheSolver) {
  const Unicycle uni;
  SoftMpcConfig cfg = crossing_config(MpcBackend::kTiny);
  cfg.time_budget_s = 1e-9;  // expires before the first trial point
  cfg.max_iterations = 50;
  cfg.function_tolerance = 0.0;
  cfg.gradient_tolerance = 0.0;
  cfg.parameter_tolerance = 0.0;
  SoftMpc<Unicycle> mpc(uni, cfg);
  const Forecast f = testing::crossing_forecast(kH);
  const std::vector<double> q(kH, 0.1);
  const double x0[5] = {0, 0, 0, 0.8, 0};
  const MpcReport& rep = mpc.solve(x0, MpcReference{Vec2(8, 0), 0.8}, f, q.data(), {});
  // The first trial point of a solve is always evaluated, whatever the budget (a budget shorter
  // than one iteration must not freeze the robot): the solver takes that first step, then sees
  // the spent budget at the next trial point and stops there, keeping the improved iterate.
  EXPECT_EQ(rep.status, MpcStatus::kTimeBudget);
  EXPECT_GE(rep.iterations, 1);
  EXPECT_LE(rep.iterations, 2);
  EXPECT_LT(rep.final_cost, rep.initial_cost);
  EXPECT_TRUE(rep.usable);  // a truncated result is still a candidate for the certifier
  std::printf("[ timing   ] budget-truncated solve: %d steps, %.1f us\n", rep.iterations,
              rep.solve_time_s * 1e6);

  SoftMpcConfig pcfg = cfg;
  pcfg.backend = MpcBackend::kProblem;
  pcfg.time_budget_s = 1e-6;
  SoftMpc<Unicycle> pmpc(uni, pcfg);
  const MpcReport& prep = pmpc.solve(x0, MpcReference{Vec2(8, 0), 0.8}, f, q.data(), {});
  EXPECT_TRUE(prep.status == MpcStatus::kTimeBudget || prep.status == MpcStatus::kConverged)
      << to_string(prep.status);
  std::printf("[ timing   ] kProblem with 1 us budget: %d steps, %.1f us\n", prep.iterations,
              prep.solve_time_s * 1e6);
}

TEST(SoftMpc, NonFiniteInputsAreRejectedWithoutSolving) {
  const Unicycle uni;
  SoftMpc<Unicycle> mpc(uni, crossing_config(MpcBackend::kTiny));
  Forecast f = testing::crossing_forecast(kH);
  std::vector<double> q(kH, 0.1);
  const MpcReference ref{Vec2(8, 0), 0.8};
  double x0[5] = {0, 0, 0, 0.8, 0};
  x0[2] = std::nan("");
  EXPECT_EQ(mpc.solve(x0, ref, f, q.data(), {}).status, MpcStatus::kNonFiniteInput);
  EXPECT_FALSE(mpc.report().usable);
  EXPECT_EQ(mpc.report().iterations, 0);
  x0[2] = 0.0;
  q[4] = std::nan("");
  EXPECT_EQ(mpc.solve(x0, ref, f, q.data(), {}).status, MpcStatus::kNonFiniteInput);
  q[4] = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(mpc.solve(x0, ref, f, q.data(), {}).status, MpcStatus::kNonFiniteInput);
  q[4] = 0.1;
  f.at(0, 3).x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(mpc.solve(x0, ref, f, q.data(), {}).status, MpcStatus::kNonFiniteInput);
  f = testing::crossing_forecast(kH);
  StaticObstacles obs;
  obs.discs.push_back({Vec2(std::nan(""), 0.0), 0.2});
  EXPECT_EQ(mpc.solve(x0, ref, f, q.data(), obs).status, MpcStatus::kNonFiniteInput);
  const double bad_prev[2] = {std::nan(""), 0.0};
  EXPECT_EQ(mpc.solve(x0, ref, f, q.data(), {}, bad_prev).status, MpcStatus::kNonFiniteInput);
  EXPECT_EQ(mpc.solve(x0, MpcReference{Vec2(std::nan(""), 0), 0.8}, f, q.data(), {}).status,
            MpcStatus::kNonFiniteInput);
  const Forecast short_forecast = testing::crossing_forecast(kH - 1);
  EXPECT_EQ(mpc.solve(x0, ref, short_forecast, q.data(), {}).status, MpcStatus::kInvalidInput);
  // After all that, a good input solves again.
  EXPECT_TRUE(mpc.solve(x0, ref, f, q.data(), {}).usable);
}

// q_eff^tau = 0.3 tau; growth cap 0.5 m/s at dt = 0.2 s, i.e. 0.1 m per step.
TEST(SoftMpc, GrowthCapStartsAfterTheExemptSteps) {
  const Unicycle uni;
  std::vector<double> q(kH);
  for (int tau = 1; tau <= kH; ++tau) q[static_cast<std::size_t>(tau - 1)] = 0.3 * tau;
  const Forecast f = testing::crossing_forecast(kH);
  const double x0[5] = {0, 0, 0, 0.8, 0};
  SoftMpcConfig from_start = crossing_config(MpcBackend::kTiny);
  from_start.q_cap_rate_mps = 0.5;
  SoftMpcConfig exempt = from_start;
  exempt.q_cap_exempt_steps = 3;
  SoftMpc<Unicycle> a(uni, from_start), b(uni, exempt);
  a.solve(x0, MpcReference{Vec2(8, 0), 0.8}, f, q.data(), {});
  b.solve(x0, MpcReference{Vec2(8, 0), 0.8}, f, q.data(), {});
  for (int tau = 1; tau <= kH; ++tau) {
    EXPECT_NEAR(a.penalty_radius(tau), std::min(0.3 * tau, 0.1 * tau), 1e-12) << tau;
    const double want = tau <= 3 ? 0.3 * tau : 0.9 + 0.1 * (tau - 3);
    EXPECT_NEAR(b.penalty_radius(tau), std::min(want, from_start.q_cap_m), 1e-12) << tau;
  }
  EXPECT_TRUE(std::isnan(b.penalty_radius(0)));
  EXPECT_TRUE(std::isnan(b.penalty_radius(kH + 1)));
  SoftMpcConfig bad = from_start;
  bad.q_cap_exempt_steps = -1;
  try {
    bad.validate();
    ADD_FAILURE() << "negative exempt steps accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "SoftMpcConfig::q_cap_exempt_steps");
  }
}

TEST(SoftMpc, InfiniteThresholdKeepsThePenaltyFinite) {
  const Unicycle uni;
  SoftMpc<Unicycle> mpc(uni, crossing_config(MpcBackend::kTiny));
  const Forecast f = testing::crossing_forecast(kH);
  std::vector<double> q(kH, std::numeric_limits<double>::infinity());
  const double x0[5] = {0, 0, 0, 0.8, 0};
  const MpcReport& rep = mpc.solve(x0, MpcReference{Vec2(8, 0), 0.8}, f, q.data(), {});
  ASSERT_TRUE(rep.usable) << to_string(rep.status);
  EXPECT_TRUE(std::isfinite(rep.final_cost));
  // q is capped at q_cap_m = 5 m: the violation is about 5 m + margin - c, large but finite.
  EXPECT_GT(rep.worst_soft_violation_m, 4.0);
  EXPECT_TRUE(std::isfinite(rep.worst_soft_violation_m));
}

TEST(SoftMpc, ForcedFailureIsReportedAndClears) {
  const Unicycle uni;
  SoftMpc<Unicycle> mpc(uni, crossing_config(MpcBackend::kTiny));
  const Forecast f = testing::crossing_forecast(kH);
  const std::vector<double> q(kH, 0.1);
  const double x0[5] = {0, 0, 0, 0.8, 0};
  const MpcReference ref{Vec2(8, 0), 0.8};
  ASSERT_TRUE(mpc.solve(x0, ref, f, q.data(), {}).usable);
  mpc.force_failure_for_testing(true);
  EXPECT_EQ(mpc.solve(x0, ref, f, q.data(), {}).status, MpcStatus::kFailed);
  EXPECT_FALSE(mpc.report().usable);
  mpc.force_failure_for_testing(false);
  const MpcReport& rep = mpc.solve(x0, ref, f, q.data(), {});
  EXPECT_TRUE(rep.usable);
  EXPECT_FALSE(rep.warm_started);  // a failure discards the warm start
}

TEST(SoftMpc, QuasiHardWeightsReduceTheViolation) {
  // A pedestrian standing on the straight path close ahead, with a large threshold: the soft
  // MPC trades some violation for progress; very large penalty weights trade less.
  const Unicycle uni;
  SoftMpc<Unicycle> mpc(uni, crossing_config(MpcBackend::kTiny));
  Forecast f(kH, 1);
  const int j = f.add(1, 0.25);
  for (int tau = 1; tau <= kH; ++tau) f.at(j, tau) = Vec2(1.2, 0.0);
  const std::vector<double> q(kH, 0.6);
  const double x0[5] = {0, 0, 0, 0.8, 0};
  const MpcReference ref{Vec2(8, 0), 0.8};
  MpcWeights soft;
  soft.pedestrian = 1.0;
  mpc.set_weights(soft);
  const double v_soft = mpc.solve(x0, ref, f, q.data(), {}).worst_soft_violation_m;
  MpcWeights hard = soft;
  hard.pedestrian = 1e6;
  mpc.set_weights(hard);
  EXPECT_EQ(mpc.weights().pedestrian, 1e6);
  mpc.reset();
  const double v_hard = mpc.solve(x0, ref, f, q.data(), {}).worst_soft_violation_m;
  EXPECT_LT(v_hard, v_soft);
  MpcWeights bad;
  bad.speed = -1.0;
  try {
    mpc.set_weights(bad);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "MpcWeights::speed");
  }
}

TEST(SoftMpc, KeepsTheNearestPedestriansBeyondTheCap) {
  SoftMpcConfig cfg = crossing_config(MpcBackend::kTiny);
  cfg.max_pedestrians = 2;
  const Unicycle uni;
  SoftMpcObjective<Unicycle> obj(uni, cfg);
  Forecast f(kH, 4);
  const double xs[4] = {5.0, 1.0, 9.0, 2.0};  // nearest two: x = 1 and x = 2
  for (int i = 0; i < 4; ++i) {
    const int j = f.add(i, 0.25);
    for (int tau = 1; tau <= kH; ++tau) f.at(j, tau) = Vec2(xs[i], 0.0);
  }
  const std::vector<double> q(kH, 0.0);
  const double x0[5] = {0, 0, 0, 0, 0};
  ASSERT_EQ(obj.set_problem(x0, MpcReference{}, f, q.data(), {}, nullptr), MpcStatus::kConverged);
  EXPECT_EQ(obj.pedestrians_considered(), 2);
  EXPECT_EQ(obj.pedestrians_ignored(), 2);
  // The robot stays at the origin: worst violation = margin - (1 - 0.6) = 0.2 - 0.4 < 0 -> 0,
  // so move the margin target up to see which pedestrians were kept: with margin 1.0 the
  // violation is 1.0 - 0.4 = 0.6, from the pedestrian at x = 1.
  cfg.margin_buffer_m = 0.9;
  SoftMpcObjective<Unicycle> obj2(uni, cfg);
  ASSERT_EQ(obj2.set_problem(x0, MpcReference{}, f, q.data(), {}, nullptr), MpcStatus::kConverged);
  const std::vector<double> u(obj2.num_parameters(), 0.0);
  std::vector<double> r(obj2.num_residuals());
  ASSERT_TRUE(obj2.evaluate(u.data(), r.data(), nullptr));
  double wp = 0, wo = 0;
  obj2.worst_violations(&wp, &wo);
  EXPECT_NEAR(wp, 0.6, 1e-12);
  EXPECT_EQ(wo, 0.0);
}

// Warm start straight ahead at 0.8 m/s, then a row of three walkers 3 m ahead walking at the
// robot at 1.2 m/s. Returns the final cost of the second solve and whether it started from the
// lattice.
std::pair<double, bool> head_on_row_cost(int lattice_levels, Rollout* z = nullptr) {
  const Unicycle uni;
  SoftMpcConfig cfg = crossing_config(MpcBackend::kTiny);
  cfg.lattice_levels = lattice_levels;
  cfg.lattice_split_steps = 4;
  SoftMpc<Unicycle> mpc(uni, cfg);
  const MpcReference ref{Vec2(8.0, 0.0), 0.8};
  const std::vector<double> q(kH, 0.1);
  const double x0[5] = {0, 0, 0, 0.8, 0};
  EXPECT_TRUE(mpc.solve(x0, ref, Forecast(kH, 1), q.data(), StaticObstacles{}).usable);
  // In an empty scene the warm start is the optimum: no lattice sequence (speeds 0, 0.5 and
  // 1 m/s) beats cruising at the reference speed.
  const MpcReport& free = mpc.solve(x0, ref, Forecast(kH, 1), q.data(), StaticObstacles{});
  EXPECT_TRUE(free.warm_started);
  EXPECT_FALSE(free.lattice_selected);
  Forecast f(kH, 4);
  for (int w = 0; w < 3; ++w) {
    const int j = f.add(w + 1, 0.25);
    for (int tau = 1; tau <= kH; ++tau)
      f.at(j, tau) = Vec2(3.0 - 1.2 * 0.2 * tau, 0.1 + 0.55 * (w - 1));
  }
  const double x1[5] = {0.16, 0, 0, 0.8, 0};
  const MpcReport& rep = mpc.solve(x1, ref, f, q.data(), StaticObstacles{});
  EXPECT_TRUE(rep.usable) << to_string(rep.status);
  EXPECT_EQ(rep.warm_started, !rep.lattice_selected);
  if (z != nullptr) *z = mpc.rollout();
  return {rep.final_cost, rep.lattice_selected};
}

TEST(SoftMpc, LatticeOfInitialGuessesLeavesALocalMinimum) {
  const auto [warm_only, warm_selected] = head_on_row_cost(0);
  EXPECT_FALSE(warm_selected);
  Rollout z;
  const auto [lattice, selected] = head_on_row_cost(3, &z);
  EXPECT_TRUE(selected);
  // Measured: 1441 from the warm start, 774 from the lattice (from the warm start the plan
  // slows and drives on into the row; from the lattice it turns out of the row's path).
  EXPECT_LT(lattice, 0.8 * warm_only);
  // The result is still a roll-out of commands inside the box.
  const Unicycle uni;
  EXPECT_GE(z.controls.row(0).minCoeff(), 0.0);
  EXPECT_LE(z.controls.row(0).maxCoeff(), 1.0);
  EXPECT_LE(z.controls.row(1).cwiseAbs().maxCoeff(), 1.0);
  Rollout again;
  again.resize(kH, 5, 2);
  ASSERT_TRUE(rollout(uni, z.states.col(0).data(), z.controls, again));
  EXPECT_EQ((again.states - z.states).cwiseAbs().maxCoeff(), 0.0);
}

TEST(SoftMpc, LatticeSizeIsCheckedAtConstruction) {
  SoftMpcConfig cfg = crossing_config(MpcBackend::kTiny);
  cfg.lattice_levels = 9;
  cfg.lattice_split_steps = 0;  // 81 constant sequences
  EXPECT_NO_THROW(SoftMpc<Unicycle>(Unicycle{}, cfg));
  cfg.lattice_split_steps = 4;  // 9^4 = 6561 two-phase sequences
  try {
    SoftMpc<Unicycle> mpc(Unicycle{}, cfg);
    ADD_FAILURE() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "SoftMpcConfig::lattice_levels");
  }
  cfg.lattice_split_steps = kH;  // one phase again: a split at or past the horizon
  EXPECT_NO_THROW(SoftMpc<Unicycle>(Unicycle{}, cfg));
}

TEST(SoftMpcConfig, ValidateNamesTheField) {
  const auto field_of = [](const SoftMpcConfig& c) {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("none");
  };
  SoftMpcConfig c;
  EXPECT_EQ(field_of(c), "none");
  c.horizon = 0;
  EXPECT_EQ(field_of(c), "SoftMpcConfig::horizon");
  c = SoftMpcConfig{};
  c.horizon = 40;  // too long for kTiny, fine for kProblem
  EXPECT_EQ(field_of(c), "SoftMpcConfig::horizon");
  c.backend = MpcBackend::kProblem;
  EXPECT_EQ(field_of(c), "none");
  c = SoftMpcConfig{};
  c.penalty_softness_m = 0.0;
  EXPECT_EQ(field_of(c), "SoftMpcConfig::penalty_softness_m");
  c = SoftMpcConfig{};
  c.q_cap_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(c), "SoftMpcConfig::q_cap_m");
  c = SoftMpcConfig{};
  c.radius_weight_scale_m = 0.0;
  EXPECT_EQ(field_of(c), "SoftMpcConfig::radius_weight_scale_m");
  c.radius_weight_scale_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(c), "none");
  c.closing_margin_s = -0.1;
  EXPECT_EQ(field_of(c), "SoftMpcConfig::closing_margin_s");
  c.closing_margin_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(c), "SoftMpcConfig::closing_margin_s");
  c = SoftMpcConfig{};
  c.weights.pedestrian = std::nan("");
  EXPECT_EQ(field_of(c), "MpcWeights::pedestrian");
  c = SoftMpcConfig{};
  c.lattice_levels = 1;
  EXPECT_EQ(field_of(c), "SoftMpcConfig::lattice_levels");
  c.lattice_levels = 10;
  EXPECT_EQ(field_of(c), "SoftMpcConfig::lattice_levels");
  c.lattice_levels = 3;
  c.lattice_split_steps = -1;
  EXPECT_EQ(field_of(c), "SoftMpcConfig::lattice_split_steps");
  c = SoftMpcConfig{};
  c.time_budget_s = 0.0;
  EXPECT_EQ(field_of(c), "SoftMpcConfig::time_budget_s");
  EXPECT_THROW(SoftMpc<Unicycle>(Unicycle{}, c), ConfigError);
  EXPECT_STREQ(to_string(MpcStatus::kTimeBudget), "time_budget");
}

}  // namespace
}  // namespace mpc_soft_mpc_test
}  // namespace coconav
