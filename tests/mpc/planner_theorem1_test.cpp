// SPDX-License-Identifier: MIT
// Theorem 1 on the full composition: a randomized closed loop in which the unicycle is stepped
// by the same model the planner uses, among random walkers and ADVERSARIAL pedestrians that
// steer towards the robot and zig-zag (breaking their constant-velocity forecasts), with
// tracks vanishing (occlusion), appearing, and ids reused. At every step the pathwise
// inequality V_{k+1} <= e^{1,raw}_{k+1} + B_{k+1} + N_k must hold as the planner records it
// (the report of step k carries V_k, e_k, B_k; N_{k-1} comes from the previous report), and at
// the end of each episode the ledger's running averages obey the bound of Theorem 1.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"
#include "mpc/planner_test_support.hpp"

namespace coconav {
namespace planner_theorem1_test {
namespace {

using Theorem1Planner = CoCoNavPlanner<Unicycle>;

struct Ped {
  TrackId id = 0;
  Vec2 p = Vec2::Zero();
  Vec2 v = Vec2::Zero();
  bool adversarial = false;
  bool passing = false;  ///< an adversary that came within 1 m walks straight on
  int hidden_for = 0;    ///< steps the tracker still misses this pedestrian
};

/// V_k recomputed independently of the library: min clearance over the observed pedestrians.
bool reference_violation(const Vec2& robot, const std::vector<PedestrianObservation>& obs,
                         double robot_radius, double d_safe) {
  for (const PedestrianObservation& o : obs) {
    if ((robot - o.position).norm() - robot_radius - o.radius_m < d_safe) return true;
  }
  return false;
}

struct Totals {
  std::int64_t steps = 0, v = 0, e = 0, b = 0, n = 0, vanished = 0, reused = 0;
  std::int64_t v_on_certified =
      0;  ///< V_k = 1 after a certified step with B_k = 0: only e covers it
};

/// One episode of `steps` cycles; returns the totals and checks every step.
void run_episode(std::uint32_t seed, int steps, Totals* totals) {
  const Unicycle robot{UnicycleConfig{}};
  // Deterministic (no wall clock), with a CPI that settles quickly (fixed 5 cm step, small
  // integrator gain): the robot then drives certified most of the time, so that violations
  // happen after certified steps and the inequality has to be carried by e and B, not by N.
  const PlannerConfig config = testing::deterministic_config();
  Theorem1Planner planner(robot, ConstantVelocityPredictor{}, config);
  const double dt = robot.dt();
  const double rr = config.certifier.robot_radius_m;
  const double d_safe = config.certifier.d_safe_m;

  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const auto spawn = [&](Ped& q, TrackId id, bool adversarial) {
    q.id = id;
    q.adversarial = adversarial;
    q.p = Vec2(-7.0 + 14.0 * unit(rng), -7.0 + 14.0 * unit(rng));
    const double a = 2.0 * M_PI * unit(rng);
    q.v = (0.4 + 0.9 * unit(rng)) * Vec2(std::cos(a), std::sin(a));
    q.hidden_for = 0;
    q.passing = false;
  };
  std::vector<Ped> peds(7);
  TrackId next_id = 0;
  for (std::size_t j = 0; j < peds.size(); ++j) spawn(peds[j], next_id++, j < 2);
  std::vector<TrackId> retired;  // ids of pedestrians that left, for reuse

  Theorem1Planner::Input in;
  in.state << 0.0, -6.0, 1.5707963267948966, 0.0, 0.0;
  in.reference.goal = Vec2(0.0, 6.0);
  in.reference.desired_speed_mps = 0.8;
  std::vector<PedestrianObservation> observed;
  in.pedestrians = &observed;
  bool previous_n = false;

  for (int k = 0; k < steps; ++k) {
    observed.clear();
    for (const Ped& q : peds)
      if (q.hidden_for == 0) observed.push_back({q.id, q.p, 0.25});
    in.time_s = k * dt;
    const Theorem1Planner::Report& r = planner.step(in);

    ASSERT_FALSE(r.mode == Mode::kNominal && !r.selected.certified) << "k=" << k;
    ASSERT_TRUE(r.command.allFinite()) << "k=" << k;
    const Vec2 p = robot.position(in.state.data());
    EXPECT_EQ(r.violation, reference_violation(p, observed, rr, d_safe)) << "k=" << k;
    if (k > 0) {
      const int rhs =
          (r.miss_one_step ? 1 : 0) + (r.perception_exception ? 1 : 0) + (previous_n ? 1 : 0);
      ASSERT_LE(r.violation ? 1 : 0, rhs)
          << "pathwise inequality of Theorem 1 broken at k=" << k << " seed " << seed;
      totals->v += r.violation ? 1 : 0;
      totals->e += r.miss_one_step ? 1 : 0;
      totals->b += r.perception_exception ? 1 : 0;
      totals->n += previous_n ? 1 : 0;
      totals->v_on_certified += r.violation && !previous_n && !r.perception_exception ? 1 : 0;
      ++totals->steps;
    }
    previous_n = r.no_certified_action;

    // The robot follows the model the planner used, with the command it returned.
    Eigen::Matrix<double, 5, 1> next;
    robot.step(in.state.data(), r.command.data(), next.data());
    in.state = next;
    const Vec2 pr = robot.position(in.state.data());
    if ((pr - in.reference.goal).norm() < 0.5) in.reference.goal = -in.reference.goal;

    // Pedestrians: an adversary walks towards the robot at 0.6 m/s with a lateral zig-zag
    // that changes every step, and once within 1.6 m lunges at it at 2.5 m/s for one step (a
    // constant-velocity forecast is wrong by construction), then walks on straight through;
    // the others random-walk. Leaving the 16 m square retires a pedestrian; its replacement
    // gets a new id or, one time in three, a retired one (id reuse).
    for (Ped& q : peds) {
      if (q.adversarial && !q.passing) {
        Vec2 to = pr - q.p;
        const double dist = to.norm();
        to = dist > 1e-9 ? Vec2(to / dist) : Vec2(1.0, 0.0);
        if (dist < 1.6) {
          q.v = 2.5 * to;
          q.passing = true;
        } else {
          q.v = 0.6 * to + 0.5 * gauss(rng) * Vec2(-to.y(), to.x());
        }
      } else if (q.passing && q.v.norm() > 1.0) {
        q.v *= 1.0 / q.v.norm();  // after the lunge: straight on at 1 m/s
      } else if (!q.adversarial) {
        q.v += 0.3 * Vec2(gauss(rng), gauss(rng)) * dt;
      }
      q.p += q.v * dt;
      if (q.hidden_for > 0) {
        --q.hidden_for;
      } else if (unit(rng) < 0.02) {
        q.hidden_for = 1 + static_cast<int>(3.0 * unit(rng));  // occluded for 1-3 steps
        ++totals->vanished;
      }
      if (std::abs(q.p.x()) > 8.0 || std::abs(q.p.y()) > 8.0) {
        retired.push_back(q.id);
        TrackId id = next_id++;
        if (retired.size() > 1 && unit(rng) < 1.0 / 3.0) {
          id = retired.front();
          retired.erase(retired.begin());
          ++totals->reused;
        }
        spawn(q, id, q.adversarial);
      }
    }
  }

  const LedgerReport rep = planner.ledger().report();
  EXPECT_EQ(rep.steps, steps - 1);
  EXPECT_EQ(rep.pathwise_failures, 0);
  EXPECT_EQ(rep.nominal + rep.contingency + rep.braking, rep.steps);
  // Running averages: V <= e + B + N on average (from the pathwise inequality), and the bound
  // of Theorem 1, delta + r_T + mean(B + N), because Proposition 1 gives mean(e) <= delta + r_T
  // for CPI (the default calibrator).
  EXPECT_LE(rep.violation_rate, rep.pathwise_bound + 1e-12);
  EXPECT_LE(rep.miss_rate, config.calibrator.cpi.alpha + rep.r_T + 1e-12);
  EXPECT_LE(rep.violation_rate, rep.bound + 1e-12);
  EXPECT_TRUE(std::isfinite(rep.bound));
}

TEST(PlannerTheorem1, PathwiseInequalityWithAdversarialPedestrians) {
  Totals totals;
  for (std::uint32_t episode = 0; episode < 20; ++episode) {
    run_episode(9100u + episode, 300, &totals);
    if (::testing::Test::HasFatalFailure()) return;
  }
  // The scenario must exercise every term, or the test could not fail.
  EXPECT_GT(totals.v, 0) << "adversaries never reached the robot";
  EXPECT_GT(totals.e, 0);
  EXPECT_GT(totals.b, 0);
  EXPECT_GT(totals.n, 0);
  EXPECT_GT(totals.v_on_certified, 0) << "no violation was left to e alone";
  EXPECT_GT(totals.vanished, 0);
  EXPECT_GT(totals.reused, 0);
  std::printf(
      "steps %lld: V %lld (after a certified step, B = 0: %lld), e %lld, B %lld, N %lld "
      "(vanished %lld, reused ids %lld)\n",
      static_cast<long long>(totals.steps), static_cast<long long>(totals.v),
      static_cast<long long>(totals.v_on_certified), static_cast<long long>(totals.e),
      static_cast<long long>(totals.b), static_cast<long long>(totals.n),
      static_cast<long long>(totals.vanished), static_cast<long long>(totals.reused));
}

}  // namespace
}  // namespace planner_theorem1_test
}  // namespace coconav
